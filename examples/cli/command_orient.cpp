#include "commands.hpp"

namespace imujoint::cli {
void addOrientCommand(CLI::App&) {}  // issue 4
}  // namespace imujoint::cli
