#pragma once
/// \file
/// Umbrella header: the core and every part. The file readers/writers and the
/// session simulator have their own umbrellas, imujoint/io.hpp and imujoint/sim.hpp.
#include "imujoint/core/angles.hpp"
#include "imujoint/core/error.hpp"
#include "imujoint/core/types.hpp"
#include "imujoint/core/window_statistics.hpp"
#include "imujoint/calibration.hpp"
#include "imujoint/detrend.hpp"
#include "imujoint/error_state_kalman.hpp"
#include "imujoint/gravity_tracker.hpp"
#include "imujoint/joint_angle.hpp"
#include "imujoint/sora_rotation.hpp"
