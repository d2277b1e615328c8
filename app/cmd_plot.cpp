// qusi plot RUN.h5 --out DIR [--times T1,T2,...] [--color FIELD] [--animate gif|mp4|none]
// [--fps F] [--max-frames N] [--dpi D]: snapshots and an animation of a run file, drawn by the
// Python package (python/qusi, docs/python.md). This runs `/usr/bin/python3 -m qusi plot ...`
// with PYTHONPATH set to the source tree's python/ directory (QUSI_PYTHON_DIR, overridden by the
// environment variable of that name), passes the arguments through unchanged and returns its
// exit code. The Python side checks every value (allowed colour names live there only) and
// writes nothing on bad input (exit code 2).
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/exit_codes.hpp"

#ifndef QUSI_PYTHON_DIR
#error "QUSI_PYTHON_DIR must name the source tree's python/ directory (app/CMakeLists.txt)"
#endif

namespace qusi::app {
namespace {

constexpr const char* kPython = "/usr/bin/python3";  // Debian's, with h5py and matplotlib

struct PlotOptions {
  std::vector<std::string> args;  ///< everything after `plot`, passed through
};

std::string python_dir() {
  const char* env = std::getenv("QUSI_PYTHON_DIR");
  return (env != nullptr && *env != '\0') ? std::string(env) : std::string(QUSI_PYTHON_DIR);
}

int run_plot(const PlotOptions& opt) {
  std::string path = python_dir();
  const char* old = std::getenv("PYTHONPATH");
  if (old != nullptr && *old != '\0') path += std::string(":") + old;
  std::vector<std::string> argv_s = {kPython, "-m", "qusi", "plot"};
  argv_s.insert(argv_s.end(), opt.args.begin(), opt.args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::cout.flush();
  std::cerr.flush();
  const pid_t pid = fork();
  if (pid < 0) {
    std::cerr << "qusi: internal error: cannot start " << kPython << ": " << std::strerror(errno)
              << "\n";
    return kInternalError;
  }
  if (pid == 0) {
    setenv("PYTHONPATH", path.c_str(), 1);
    execv(kPython, argv.data());
    std::cerr << "qusi: internal error: cannot run " << kPython << ": " << std::strerror(errno)
              << "\n";
    _exit(kInternalError);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return kInternalError;
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  std::cerr << "qusi: internal error: " << kPython << " -m qusi plot ended by signal "
            << WTERMSIG(status) << "\n";
  return kInternalError;
}

}  // namespace

void register_plot(CLI::App& app, Commands& commands) {
  auto opt = std::make_shared<PlotOptions>();
  CLI::App* sub = app.add_subcommand(
      "plot",
      "Snapshots (DIR/snapshot-<t>s.png) and an animation (DIR/animation.gif or .mp4) of a run "
      "file, drawn by the Python package (docs/python.md): qusi plot RUN.h5 --out DIR [options]; "
      "`qusi plot --help` lists the options, colour fields and defaults");
  // Every argument goes to Python unparsed: one definition of the options and their checks.
  sub->prefix_command();
  sub->set_help_flag();
  sub->footer(kExitCodeHelp);
  sub->callback([&commands, opt, sub] {
    opt->args = sub->remaining();
    commands.action = [opt] { return run_plot(*opt); };
  });
}

}  // namespace qusi::app
