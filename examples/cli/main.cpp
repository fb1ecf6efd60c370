// imujoint: joint angles from two body-worn IMUs (see docs/architecture.md).
#include <exception>
#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"imujoint: joint angles (the cycling knee first) from two body-worn IMUs"};
  app.require_subcommand(1);
  imujoint::cli::addSimulateCommand(app);
  imujoint::cli::addOrientCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return 1;
  }
  return 0;
}
