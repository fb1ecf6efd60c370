#pragma once
/// \file
/// Umbrella of alignment/: the misalignment between an IMU and its optical
/// rigid body (eqs. 11-15), time synchronisation and LCSS alignment (paper §6).
#include "imujoint/alignment/held_states.hpp"
#include "imujoint/alignment/misalignment_search.hpp"
#include "imujoint/alignment/optical_compensation.hpp"
