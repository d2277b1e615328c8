// Running a case: build the world, check dt, pick the stepper, integrate with HDF5 output, the
// energy budget and a progress bar, restart from a saved frame. `qusi run` and the suite use it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cases/case_config.hpp"
#include "core/model/world_dynamics.hpp"
#include "integrators/stepper.hpp"

namespace qusi::app {

/// Called with the dynamics at the start of a run and after every accepted step.
using StepHook = std::function<void(model::WorldDynamics&, double t, const model::Vector& y)>;

struct RunOptions {
  std::optional<std::string> integrator;        ///< overrides time.integrator
  std::optional<double> dt_s;                   ///< overrides time.dt_s
  std::optional<double> t_end_s;                ///< overrides time.t_end_s
  std::optional<std::filesystem::path> output;  ///< overrides output.file
  bool overwrite = false;                       ///< replace an existing output file
  bool force_dt = false;                        ///< accept a dt above the stiffness limit
  /// Continue the run saved in this file (the output continues in it) from restart_frame
  /// (−1: its last frame).
  std::optional<std::filesystem::path> restart;
  std::int64_t restart_frame = -1;
  bool progress = false;     ///< progress bar (steps/s, ETA) on stderr
  bool write_output = true;  ///< false: run without an HDF5 file (tests, audits)
  /// Called with the dynamics at the start and after every accepted step, once that step's
  /// output is written (the suite records its probes through it).
  StepHook on_step;
  /// Brute-force contact check (core/model/contact_check.hpp, O(N²)) at the start and after every
  /// accepted step, before on_step: a pair that overlaps with neither a bond nor a collision
  /// candidate stops the run with a RunFault naming the pair, the time and the overlap.
  bool check_contacts = false;
  /// Turn the run checks' warnings (budget, live stiffness, friction relaxation, overlap) into a
  /// failure: a dt the live contacts make unstable stops the run at once (its state saved in a
  /// stop frame); the others fail it at the end. OR-ed with the case's checks.strict.
  bool strict = false;
  std::optional<double> budget_tolerance;  ///< overrides checks.budget_tolerance
};

struct RunSummary {
  std::string integrator;
  std::filesystem::path output;
  std::int64_t steps = 0;
  double t_end_s = 0.0;
  double wall_s = 0.0;
  std::int64_t rhs_evaluations = 0;
  std::int64_t frames = 0;
  model::EnergySnapshot initial, final;
  double max_abs_residual_J = 0.0;  ///< largest |budget residual| over the energy rows
  double dt_limit_s = 0.0;          ///< the stiffness limit 1/ω_max
  int bonds_initial = 0, bonds_final = 0;
  bool interrupted = false;  ///< stopped by SIGINT; the output holds the state at the stop
  /// max_abs_residual_J over the largest budget term (|E(0)|, |E(t_end)|, inputs, losses).
  double residual_fraction = 0.0;
  double live_dt_limit_s = std::numeric_limits<double>::infinity();  ///< smallest 1/ω_live seen
  double max_overlap_fraction = 0.0;   ///< largest collision overlap / smaller element area seen
  double max_overlap_t_s = 0.0;        ///< when
  double mean_overlap_fraction = 0.0;  ///< mean over the touching pairs at the last step
  int max_overlap_i = -1, max_overlap_j = -1;
  /// What the run checks found, one sentence each with what to try; empty when all passed.
  std::vector<std::string> warnings;
  /// Strict mode: a check failed (the run ended or stopped; exit code 4). stop_reason is set when
  /// the run was stopped before t_end by a check.
  bool checks_failed = false;
  std::string stop_reason;
  /// Named scalar results of the case's diagnostics, in a fixed order; empty when the case has
  /// none ([diagnostics.arch]: ArchSummary::scalars, cases/arch_diagnostics.hpp). The ensembles
  /// write every entry into their summary (docs/ensembles.md).
  std::vector<std::pair<std::string, double>> diagnostics;
};

/// What `qusi run` prints after a run (steps, wall time, output, bonds, energy budget,
/// contacts), without the warnings; the ensembles write the same into each member's log.
std::string run_summary_text(const std::string& case_name, const RunSummary& s);

/// The scale the budget residual is measured against: the largest of |E(0)|, |E(t_end)|, the
/// inputs and the losses at the end.
double largest_budget_term_J(const RunSummary& s);

/// The dt limit used by the check: 1/ω_max, half the stability limit 2/ω_max of the text's
/// (symplectic-Euler) scheme, where ω_max² is the largest k/m of any bond or candidate contact.
double stiffness_dt_limit(const model::World& world);

/// Refuse (qusi::InputError) a fixed step dt above stiffness_dt_limit(world) unless force_dt:
/// the check `qusi run` makes before it writes anything. An adaptive stepper's dt is only a cap
/// on the steps it chooses itself, so it is exempt. `source` names the case in the message.
void check_step_length(const std::string& source, double dt, const model::World& world,
                       const integrators::Stepper& stepper, bool force_dt);

/// An energy row's energies (docs/output-format.md "Synchronised energy rows"): at the stepper's
/// synchronised state (Stepper::synchronise: Ω moved to the time of q for the leapfrog-type
/// steppers, the state itself for the others), and the total of y as stepped. dt is the run's
/// step (its half is the lag synchronise removes; a cut last step leaves the lag as it was). y
/// is not changed: the synchronised state is a copy. What `qusi run` writes in every energy row,
/// and what the Python bindings' Simulation.energy() returns.
struct RowEnergies {
  model::EnergySnapshot sync;
  double total_raw_J = 0.0;
};
RowEnergies row_energies(model::WorldDynamics& dyn, const integrators::Stepper& stepper, double t,
                         const model::Vector& y, double dt);

/// Run a case. Bad input (including a dt above the limit without force_dt) throws InputError
/// before any file is written; a fault during the run (NaN, an element off the sphere,
/// containment) saves the last good frame and throws RunFault.
RunSummary run_case(const cases::CaseConfig& config, const RunOptions& options);

}  // namespace qusi::app
