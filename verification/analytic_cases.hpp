// Analytic verification cases (issue 5): each is a case file in cases/verification/ plus, here,
// an exact or closed-form reference and the physical checks its result must pass. The registry is
// a table: the convergence and energy audits and the CI verification tests loop over it.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cases/case_config.hpp"
#include "core/model/world.hpp"
#include "core/model/world_dynamics.hpp"
#include "integrators/registry.hpp"

namespace qusi::verification {

/// One physical assertion on a run: value compared with a limit, with the reason for the limit.
struct Check {
  std::string name;
  double value = 0.0;
  double limit = 0.0;
  bool pass = false;
  std::string reason;  ///< why the limit is what it is
};

/// Samples recorded at every step of a run: time and the case's probe values.
struct Trace {
  std::vector<double> t;
  std::vector<std::vector<double>> values;
};

struct AnalyticCase {
  std::string_view name;  ///< the case file's [case] name
  std::string_view summary;
  bool smooth;                ///< the exact solution is smooth: the order test applies
  bool position_forces_only;  ///< every acceleration depends on position only
  bool conservative;          ///< no forcing, no dissipation: the energy is an invariant
  /// The reference is closed-form and cheap at any t: the error is then the largest deviation
  /// over every step of the run (a sup norm, which does not alternate with the phase at which
  /// the run happens to end); otherwise the error at the end of the run.
  bool sup_norm;
  std::string_view error_unit;  ///< unit of the error measure
  /// Round-off floor of the error measure (its unit): below it, errors say nothing about the
  /// integrator. Set per case from what limits it (see the table in analytic_cases.cpp).
  double error_floor;
  /// Part of the floor that grows with the number of steps (rounding of absolute positions on a
  /// sphere of radius R accumulates step by step), in the error's unit per step; the floor of a
  /// run of n steps is max(error_floor, floor_per_step · n).
  double floor_per_step;
  /// Floor of the relative energy drift or budget residual: rounding of the energy sums, and for
  /// cases with contacts the O((d/R)²) tangent-plane mapping of Sect. 4.3.
  double energy_floor;
  /// Period of the case's slowest oscillation (s), for energy audits over many periods; 0 for
  /// cases without one (the audit then uses the case's own length).
  double (*period_s)(const cases::CaseConfig& config);
  /// Observable at the end of the run (same units as the reference).
  std::vector<double> (*measure)(const model::World& world, double t, const model::Vector& y);
  /// Its exact value at time t from the initial state.
  std::vector<double> (*reference)(const cases::CaseConfig& config, const model::World& world,
                                   const model::Vector& y0, double t);
  /// Values recorded at every step, for the checks.
  std::vector<double> (*probe)(const model::World& world, double t, const model::Vector& y);
  /// Physical checks on a run at the case's own dt.
  std::vector<Check> (*checks)(const cases::CaseConfig& config, const model::World& world,
                               const Trace& trace);
};

std::span<const AnalyticCase> analytic_cases() noexcept;
const AnalyticCase* find_analytic_case(std::string_view name) noexcept;

struct RunSettings {
  std::string integrator;
  integrators::StepperOptions options;
  double dt_s = 0.0;     ///< 0: the case's own
  double t_end_s = 0.0;  ///< 0: the case's own
  bool record_trace = true;
  bool record_energy = true;
  /// Expected values already computed for this (case, t_end), e.g. by an audit that runs the
  /// case many times; empty: compute them (the point-mass references cost ~0.1 s).
  std::vector<double> expected;
  /// false: skip the observable and its reference (energy audits need neither).
  bool compute_error = true;
};

struct CaseRun {
  std::string case_name, integrator;
  double dt_s = 0.0, t_end_s = 0.0;
  std::vector<double> observed, expected;
  double error = 0.0;  ///< max |observed − expected|, in the case's error unit
  std::vector<Check> checks;
  /// Energies at the stepper's synchronised state (Stepper::synchronise: Ω at the time of q for
  /// the leapfrog-type steppers, the state itself for the others), at t = 0 and at the end.
  model::EnergySnapshot energy0, energy1;
  double max_rel_energy_drift = 0.0;  ///< max |E(t) − E0| / E0 (conservative cases), synchronised
  /// The same of the state as stepped (Ω half a step behind q for the leapfrog-type steppers).
  double max_rel_energy_drift_raw = 0.0;
  double max_abs_residual_J = 0.0;  ///< max |budget residual|, synchronised
  double budget_scale_J = 0.0;      ///< the largest budget term, for relative closure
  std::int64_t steps = 0, rhs_evaluations = 0;
  std::int64_t topology_changes = 0;  ///< accepted steps after which the topology changed
  double wall_s = 0.0;
  bool failed = false;  ///< the run stopped on a fault
  std::string failure;
  bool checks_pass() const;
};

/// Load the case (embedded case library), run it with the settings, measure and check.
CaseRun run_analytic(const AnalyticCase& c, const RunSettings& settings);

/// The case's exact observable at t_end (0: the case's own end time).
std::vector<double> expected_values(const AnalyticCase& c, double t_end_s = 0.0);

/// The case's configuration from the embedded case library.
cases::CaseConfig analytic_config(const AnalyticCase& c);

}  // namespace qusi::verification
