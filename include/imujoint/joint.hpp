#pragma once
/// \file
/// Umbrella of joint/: segment angles and the IMU knee angle (eqs. 1-3), the reference knee angle (eqs. 8-10).
#include "imujoint/joint/segment_angles.hpp"
#include "imujoint/joint/reference_angle.hpp"
