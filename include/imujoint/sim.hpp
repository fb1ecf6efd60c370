#pragma once
/// \file
/// Umbrella header of the session simulator (not part of imujoint.hpp: the core
/// umbrella stays free of file output). See docs/simulator.md.
#include "imujoint/sim/leg_kinematics.hpp"
#include "imujoint/sim/random.hpp"
#include "imujoint/sim/session_simulator.hpp"
#include "imujoint/sim/session_writer.hpp"
