#pragma once
/// \file
/// Umbrella of calibration/: stationary windows (Nc, Ns) and motion start (paper §2.2, §3.4).
#include "imujoint/calibration/windows.hpp"
