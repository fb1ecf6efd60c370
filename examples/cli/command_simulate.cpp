#include "commands.hpp"

namespace imujoint::cli {
void addSimulateCommand(CLI::App&) {}  // issue 3
}  // namespace imujoint::cli
