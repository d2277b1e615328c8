// The exit codes of `qusi`, written down once (also in docs/cli.md and `qusi --help`).
#pragma once

namespace qusi::app {

enum ExitCode : int {
  kOk = 0,             ///< success
  kInternalError = 1,  ///< a bug or an unexpected failure inside qusi
  kBadInput = 2,       ///< bad command line, case file or element file; nothing was written
  kRunFault = 3,       ///< a run stopped on a physical/numerical fault; last good frame saved
  kChecksFailed = 4,   ///< a suite, audit or regression comparison ran and some check failed,
                       ///< or an ensemble ran and some member failed
};

inline constexpr const char* kExitCodeHelp =
    "Exit codes: 0 ok; 1 internal error; 2 bad input (nothing written); 3 run stopped by a fault "
    "(NaN, element off the sphere; last good frame saved); 4 checks failed (suite, audit, "
    "regression compare; an ensemble member failed).";

}  // namespace qusi::app
