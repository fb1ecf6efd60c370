#pragma once
/// \file
/// Umbrella of metrics/: error measures against a reference (the BROAD inclination metric).
#include "imujoint/metrics/inclination.hpp"
