// imujoint: joint angles from two body-worn IMUs (see docs/architecture.md, docs/cli.md).
// Exit status: 0 done, 1 bad input or a failed computation (one line on stderr,
// "imujoint: ..."), 2 bad command line (unknown subcommand or option, bad value).
#include <exception>
#include <iostream>
#include <string>

#include <imujoint/io/csv_text.hpp>

#include "commands.hpp"

namespace {

constexpr int kUsageError = 2;

/// Every message starts with "imujoint: " and has its control bytes escaped.
std::string message(const std::string& what) {
  const std::string prefix = "imujoint: ";
  return imujoint::io::csvtext::printable(what.rfind(prefix, 0) == 0 ? what : prefix + what);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"imujoint: joint angles (the cycling knee first) from two body-worn IMUs"};
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return message(e.what()) + "\nRun with --help for more information.\n";
  });
  app.require_subcommand(1);
  imujoint::cli::addSimulateCommand(app);
  imujoint::cli::addOrientCommand(app);
  imujoint::cli::addKneeCommand(app);
  imujoint::cli::addAlignCommand(app);
  // CLI11 reports an unknown first word as "A subcommand is required": say what it is.
  const CLI::App& top = app;
  std::string names;
  bool known = false;
  for (const CLI::App* sub : top.get_subcommands([](const CLI::App*) { return true; })) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
    known = known || (argc > 1 && sub->check_name(argv[1]));
  }
  if (argc > 1 && argv[1][0] != '-' && !known) {
    std::cerr << message(std::string("unknown subcommand '") + argv[1] + "'; expected one of " + names) << '\n'
              << "Run with --help for more information.\n";
    return kUsageError;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kUsageError;
  } catch (const std::exception& e) {
    std::cerr << message(e.what()) << '\n';
    return 1;
  }
  return 0;
}
