#pragma once
/// \file
/// Umbrella of core/: types, errors, input checks, the SO(3) kernel, window statistics (Eigen only).
#include "imujoint/core/types.hpp"
#include "imujoint/core/error.hpp"
#include "imujoint/core/checks.hpp"
#include "imujoint/core/angles.hpp"
#include "imujoint/core/rotation.hpp"
#include "imujoint/core/window_statistics.hpp"
