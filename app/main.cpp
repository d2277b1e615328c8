// qusi: the command-line program. Parses arguments, dispatches to one subcommand, maps errors to
// exit codes (app/exit_codes.hpp). Each subcommand lives in its own cmd_*.cpp.
#include <CLI/CLI.hpp>
#include <csignal>
#include <exception>
#include <iostream>

#include "app/commands.hpp"
#include "app/exit_codes.hpp"
#include "core/model/errors.hpp"
#include "core/model/version.hpp"

int main(int argc, char** argv) {
  using namespace qusi::app;
  // A file-size limit (ulimit -f) is then a write that fails with EFBIG, which every writer
  // reports like a full disk (exit code 3, nothing half-written), instead of SIGXFSZ killing
  // the process at an arbitrary point of a write.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"qusi: the QuSI-DEM sea-ice discrete element testbed", "qusi"};
  app.footer(kExitCodeHelp);
  app.require_subcommand(0, 1);
  bool show_version = false;
  app.add_flag("--version", show_version, "Print the code version and exit");

  Commands commands;
  register_commands(app, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kOk : kBadInput;
  }
  if (show_version) {
    std::cout << "qusi " << qusi::code_version() << " (" << qusi::compiler_id() << ")\n";
    return kOk;
  }
  if (app.get_subcommands().empty()) {
    std::cout << app.help();
    return kOk;
  }
  try {
    return commands.run();
  } catch (const qusi::InputError& e) {
    std::cerr << "qusi: error: " << e.what() << "\n";
    return kBadInput;
  } catch (const qusi::RunFault& e) {
    std::cerr << "qusi: run stopped: " << e.what() << "\n";
    return kRunFault;
  } catch (const std::exception& e) {
    std::cerr << "qusi: internal error: " << e.what() << "\n";
    return kInternalError;
  }
}
