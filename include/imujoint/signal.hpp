#pragma once
/// \file
/// Umbrella of signal/: detrending (paper §2.2) and the sample rate from timestamps.
#include "imujoint/signal/detrend.hpp"
#include "imujoint/signal/sample_rate.hpp"
