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

enum class Oscillation : std::uint8_t { none, elastic, inertial };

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
  /// The oscillation whose rate 2π/period_s sets the stability of a step: an elastic one (a
  /// position force: the bond modes) or an inertial one (the velocity rotated by Coriolis).
  /// The energy audit predicts a blow-up from a stepper's declared growth on that kind.
  Oscillation oscillation = Oscillation::none;
  /// Bits of integrators::ExactFlow: the class of flow the case is, if a stepper may integrate
  /// it exactly (a stepper declaring the bit is then held to the floor at every step length).
  std::uint32_t exact_flow = 0;
  /// Non-smooth cases: the order every stepper of at least that order must reach, and why.
  int nonsmooth_order = 0;
  std::string_view nonsmooth_reason = {};
  /// The convergence audit measures errors against the model's own solution at a fine step
  /// (lie-rk4 at dt/128) instead of the closed-form reference, which leaves out part of the
  /// model: the O((d/R)²) sphere-to-plane terms of a collision (3e-7 m/s in the head-on swap),
  /// friction-stop's normal bounce and creep, the rigid polygon's drag against the point mass
  /// (1e-6 m in drag-terminal). The case's checks still hold the run to the
  /// closed form.
  bool model_reference = false;
  /// The fine step of that reference run, as a fraction of the case's dt: 1/128 for the
  /// non-smooth cases (eight times below the finest level, at order 2), 1/2 for drag-terminal
  /// with the order-8 Fehlberg table (its error there is below 1e-9 m over 240 steps; lie-rk4
  /// fine enough, at dt/16, accumulates 2e-7 m of rounding over its 1920 steps).
  double model_reference_dt_fraction = 1.0 / 128.0;
  /// The error floor against that solution (0: error_floor): rounding alone, without the closed
  /// form's own limit.
  double model_error_floor = 0.0;
  /// The reference run's stepper ("": lie-rk4) and its ERK table (arkode-erk only).
  std::string_view model_reference_integrator = {};
  std::string_view model_reference_table = {};
  /// The convergence audit's run length as a multiple of the case's: cases whose error grows
  /// with time (a phase error) against a floor that does not, so that high orders get a window
  /// between the pre-asymptotic range and the floor.
  double convergence_length_factor = 1.0;
  /// Non-empty: the ERK-table sweep of the convergence audit leaves the case out, for this
  /// reason (the product's steppers are still audited on it).
  std::string_view table_exclusion = {};
  /// Non-empty: the case is left out of that audit, for this reason (docs/verification.md).
  std::string_view convergence_exclusion = {};
  std::string_view energy_exclusion = {};
  /// Conservative with position forces only and smooth: a separable Hamiltonian system in
  /// (q, Ω), on which a symplectic stepper must keep the energy error bounded.
  bool hamiltonian() const noexcept { return conservative && position_forces_only && smooth; }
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
  /// Times (s, ascending) at which to record the running maximum of the energy drift.
  std::vector<double> drift_checkpoints_s;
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
  /// max |E − E0| / E0 up to each of RunSettings::drift_checkpoints_s (conservative cases).
  std::vector<double> drift_at_checkpoints;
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
