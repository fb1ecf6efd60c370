#pragma once
/// \file
/// Umbrella header: the core and every part, folder by folder. The file
/// readers/writers, the session simulator and the pipeline have their own
/// umbrellas (imujoint/io.hpp, imujoint/sim.hpp, imujoint/pipeline.hpp): they
/// sit above the parts and pull in more than a part needs.
#include "imujoint/core.hpp"
#include "imujoint/orientation.hpp"
#include "imujoint/calibration.hpp"
#include "imujoint/signal.hpp"
#include "imujoint/joint.hpp"
#include "imujoint/metrics.hpp"
