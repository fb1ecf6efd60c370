#pragma once
/// \file
/// Umbrella of calibration/: stationary windows (Nc, Ns) and motion start (paper §2.2, §3.4), and the
/// accelerometer's offset and scale from still poses.
#include "imujoint/calibration/accelerometer_calibration.hpp"
#include "imujoint/calibration/windows.hpp"
