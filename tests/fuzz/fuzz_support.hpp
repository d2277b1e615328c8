// Shared pieces of the libFuzzer harnesses (docs/fuzzing.md). A reader may refuse its input with
// qusi::InputError, the documented outcome for bad input (it becomes exit status 2 in the
// program); any other exception is a bug and aborts, so that libFuzzer records the input as a
// crash, as it does for sanitizer reports, hangs and out-of-memory.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>

#include "core/model/errors.hpp"

namespace qusi::fuzz {

/// Runs f; returns true if it finished, false if it refused the input with InputError. Any other
/// exception prints its message and aborts.
template <class F>
bool accepts(F&& f) {
  try {
    f();
    return true;
  } catch (const InputError&) {
    return false;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qusi fuzz: unexpected exception (not qusi::InputError): %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "qusi fuzz: unexpected non-standard exception\n");
    std::abort();
  }
}

/// An invariant of accepted input; a violation is a bug.
inline void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "qusi fuzz: invariant violated: %s\n", what);
    std::abort();
  }
}

/// A scratch folder of this process (harnesses may run as parallel jobs), created on first use
/// and kept for the process's lifetime; libFuzzer ends the process with exit(), and the folder
/// is removed then.
inline const std::filesystem::path& scratch_dir() {
  struct Dir {
    std::filesystem::path path;
    Dir()
        : path(std::filesystem::temp_directory_path() /
               ("qusi_fuzz_" + std::to_string(::getpid()))) {
      std::filesystem::create_directories(path);
    }
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir dir;
  return dir.path;
}

}  // namespace qusi::fuzz
