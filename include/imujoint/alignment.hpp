#pragma once
/// \file
/// Umbrella of alignment/: the misalignment between an IMU and its optical
/// rigid body (eqs. 11-15), time synchronisation by cross-correlation and LCSS
/// alignment (paper §6).
#include "imujoint/alignment/cross_correlation.hpp"
#include "imujoint/alignment/held_states.hpp"
#include "imujoint/alignment/lcss_aligner.hpp"
#include "imujoint/alignment/misalignment_search.hpp"
#include "imujoint/alignment/optical_compensation.hpp"
