// Error types that cross the library boundary. The library never prints; it throws these and the
// app maps them to exit codes (app/exit_codes.hpp).
#pragma once

#include <stdexcept>
#include <string>

namespace qusi {

/// Bad user input: a file, key, field or value that cannot be accepted. The message names the
/// file, the line or element, the key or field, and what is allowed.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// A run that cannot continue for physical or numerical reasons (NaN, an element leaving the
/// sphere, a fully contained element). The last good frame has been saved when this is thrown
/// from the driver.
class RunFault : public std::runtime_error {
 public:
  explicit RunFault(const std::string& what) : std::runtime_error(what) {}
};

/// The storage refused a write: a full disk, a quota or a file-size limit. Not the user's input,
/// so it ends a run like a fault (exit code 3), naming the file and the system's reason.
class StorageError : public RunFault {
 public:
  explicit StorageError(const std::string& what) : RunFault(what) {}
};

}  // namespace qusi
