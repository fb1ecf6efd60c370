#pragma once
/// \file
/// Umbrella header: every public part of imujoint (core, parts, io, sim).
#include "imujoint/core/error.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/calibration.hpp"
#include "imujoint/sora_rotation.hpp"
#include "imujoint/error_state_kalman.hpp"
#include "imujoint/gravity_tracker.hpp"
#include "imujoint/detrend.hpp"
#include "imujoint/joint_angle.hpp"
#include "imujoint/core/angles.hpp"
