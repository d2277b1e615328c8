// Running the built `qusi` program from a test: exit code, stdout and stderr. QUSI_BINARY is set
// by tests/CMakeLists.txt for the unit-test target.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#ifndef QUSI_BINARY
#error "QUSI_BINARY must be defined by tests/CMakeLists.txt"
#endif

namespace qusi::testing {

struct CliRun {
  int code = -1;
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Run `qusi ARGS` (ARGS already shell-quoted where needed) in the current folder.
inline CliRun run_qusi(const std::string& args) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("qusi_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  const std::filesystem::path out = d / "stdout.txt", err = d / "stderr.txt";
  const std::string cmd = std::string("'") + QUSI_BINARY + "' " + args + " >'" + out.string() +
                          "' 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace qusi::testing
