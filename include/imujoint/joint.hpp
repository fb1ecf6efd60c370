#pragma once
/// \file
/// Umbrella of joint/: segment angles and the IMU knee angle (eqs. 1-3), the reference knee angle (eqs. 8-10), the crank angle (eq. 16).
#include "imujoint/joint/crank_angle.hpp"
#include "imujoint/joint/reference_angle.hpp"
#include "imujoint/joint/segment_angles.hpp"
