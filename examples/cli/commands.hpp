#pragma once
// The subcommands of the `imujoint` command. Each adds itself to the app;
// it only parses arguments, calls the library and writes files.
#include <filesystem>

#include <CLI/CLI.hpp>

namespace imujoint::cli {

void addSimulateCommand(CLI::App& app);  // command_simulate.cpp (simulate, demo)
void addOrientCommand(CLI::App& app);    // command_orient.cpp
void addKneeCommand(CLI::App& app);      // command_knee.cpp
void addAlignCommand(CLI::App& app);     // command_align.cpp

/// `imujoint knee --session session --out out` (command_knee.cpp), for the demo.
void runKneeOnSession(const std::filesystem::path& session, const std::filesystem::path& out, bool quiet);

}  // namespace imujoint::cli
