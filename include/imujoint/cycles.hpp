#pragma once
/// \file
/// Umbrella of cycles/: peaks and valleys with MATLAB findpeaks prominence
/// semantics, and the per-cycle statistics of the paper's Tables 1 and 2.
#include "imujoint/cycles/cycle_segmenter.hpp"
#include "imujoint/cycles/find_peaks.hpp"
