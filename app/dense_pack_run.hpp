// Running a dense-pack row (verification/dense_packs.hpp) through the runner that `qusi run` uses;
// the suite and tests/verification/test_dense_packs.cpp share it.
#pragma once

#include <optional>

#include "app/runner.hpp"
#include "verification/dense_packs.hpp"

namespace qusi::app {

struct DensePackRun {
  RunSummary summary;
  verification::DensePackFigures figures;
};

/// Run the row's shipped case to the row's t_end with the row's stepper, without output.
/// cap_time_s overrides collision.cap_time_s (the tests use it to show what τ = dt does).
DensePackRun run_dense_pack(const verification::DensePackRow& row,
                            std::optional<double> cap_time_s = std::nullopt);

}  // namespace qusi::app
