#pragma once
/// \file
/// Umbrella of orientation/: SORA rotations (eqs. 5-7), gravity tracking (eq. 4), the orientation filters and the ErrorStateKalman façade.
#include "imujoint/orientation/sora_rotation.hpp"
#include "imujoint/orientation/gravity_tracker.hpp"
#include "imujoint/orientation/orientation_batch.hpp"
#include "imujoint/orientation/sora_integrator.hpp"
#include "imujoint/orientation/imufilter_eskf.hpp"
#include "imujoint/orientation/robust_eskf_params.hpp"
#include "imujoint/orientation/robust_eskf.hpp"
#include "imujoint/orientation/offline_smoother.hpp"
#include "imujoint/orientation/error_state_kalman.hpp"
