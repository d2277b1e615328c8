// The idealised cases of Part II (issue 6): each is a case file in cases/idealised/ plus, here, a
// probe recorded at every step (the series Part II plots: stress, strain, bond, kinetic and total
// energy, durability, contact force, the energy budget), checks of what the physics requires
// against closed forms computed from the case's own parameters (never from the model's output),
// and a few named scalar metrics for the regression baseline (reports/baseline/summary.json).
// The registry is a table: `qusi suite` and the CI verification test loop over it, so a new case
// is one case file and one row.
//
// A run is driven by a CaseRunner that calls a StepHook at t = 0 and after every accepted step:
// the suite passes one that runs app::run_case (HDF5 output); run_without_output is the plain
// loop the tests use. Both see the same dynamics, so the checks are the same.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cases/case_config.hpp"
#include "core/model/world.hpp"
#include "core/model/world_dynamics.hpp"
#include "verification/analytic_cases.hpp"

namespace qusi::verification {

/// A named scalar of a run, compared with the committed baseline: a regression is a move of more
/// than `tolerance` (absolute, in the metric's unit) from the blessed value.
struct Metric {
  std::string name;  ///< "CASE/quantity_unit", stable: baselines are keyed on it
  double value = 0.0;
  double tolerance = 0.0;
  std::string reason;  ///< why the tolerance is what it is
};

/// Columns recorded at every step: "t_s", the energy budget, then per watched pair "P-Q.field".
struct Series {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  /// Index of a column; throws std::out_of_range naming it when absent.
  std::size_t index(std::string_view column) const;
  std::vector<double> column(std::string_view column) const;
};

struct PairId {
  int i, j;  ///< i < j, as the contact rows name them
};

/// Everything a case's evaluation sees of its run(s).
struct IdealisedRecord {
  cases::CaseConfig config;
  Series series;       ///< the probe at t = 0 and after every accepted step
  Series twin_series;  ///< the same probe on the twin configuration (empty without a twin)
  std::vector<model::FailureEvent> events;
  std::vector<model::FailureEvent> twin_events;
};

struct IdealisedCase {
  std::string_view name;     ///< the case file's [case] name
  std::string_view section;  ///< "II-2.2.1" (Part II) or "3.4" (Part I)
  std::string_view summary;
  std::span<const PairId> pairs;  ///< the contacts whose series are recorded
  /// The configuration the run is compared with (e.g. the other bond normal), run without
  /// output; nullptr: none.
  cases::CaseConfig (*twin)(const cases::CaseConfig& config);
  std::string_view twin_label;  ///< what the twin is, for plots
  /// Checks (value, limit, reason) and metrics of a finished run.
  void (*evaluate)(const IdealisedRecord& record, std::vector<Check>& checks,
                   std::vector<Metric>& metrics);
};

std::span<const IdealisedCase> idealised_cases() noexcept;
const IdealisedCase* find_idealised_case(std::string_view name) noexcept;
/// The case's configuration from the embedded case library (InputError when it has none).
cases::CaseConfig idealised_config(const IdealisedCase& c);

/// Called with the dynamics at t = 0 and after every accepted step.
using StepHook =
    std::function<void(model::WorldDynamics& dynamics, double t, const model::Vector& y)>;
/// Runs a configuration to its end time, calling the hook; throws RunFault or InputError.
using CaseRunner = std::function<void(const cases::CaseConfig& config, const StepHook& hook)>;

/// The plain loop: world, the case's stepper and dt (refused above the stiffness limit 1/ω_max
/// unless the case forces it, as `qusi run` does), integrate, no output.
void run_without_output(const cases::CaseConfig& config, const StepHook& hook);

struct IdealisedRun {
  std::string case_name;
  IdealisedRecord record;
  std::vector<Check> checks;
  std::vector<Metric> metrics;
  std::int64_t steps = 0;
  double wall_s = 0.0;
  bool failed = false;  ///< the run (or its twin) stopped on a fault or bad input
  std::string failure;
  bool checks_pass() const;
};

/// Run a case (its twin always with run_without_output), record the probe, evaluate.
IdealisedRun run_idealised(const IdealisedCase& c, const CaseRunner& runner = run_without_output);

/// Checks that compare cases of one family (e.g. a slower failure rate fails later); runs not
/// given are skipped, so any subset can be checked.
std::vector<Check> cross_case_checks(std::span<const IdealisedRun> runs);

}  // namespace qusi::verification
