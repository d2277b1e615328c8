// The stepper interface (DESIGN.md "The dynamics seam"). A stepper advances the ODE state by one
// accepted step through Dynamics::rhs only; the driver then calls Dynamics::after_step and, when
// the topology changed, Stepper::reset so that multistep history never spans a discontinuity.
// Steppers declare their traits; tests and audits hold them to the claims (STYLE.md).
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/model/dynamics.hpp"

namespace qusi::integrators {

using model::Dynamics;
using model::Vector;

/// Free-form stepper options from a case file or the CLI (e.g. rtol, atol, table, gyroscopic), as
/// strings; each stepper parses the keys it knows and refuses any other.
using StepperOptions = std::map<std::string, std::string>;

/// Flows a stepper integrates exactly (to rounding), as bits of StepperTraits::exact_flows. The
/// convergence audit holds a stepper that declares one to the round-off floor at every step length
/// on the cases of that flow, instead of fitting an order there.
enum ExactFlow : std::uint32_t {
  /// Ω constant (no torque, the paper's eq 37 without the gyroscopic term): the drift moves q by
  /// the exponential map of Ω dt, which is exact for constant body rates.
  kConstantBodyRates = 1u << 0,
  /// The torque-free rigid body (the gyroscopic group alone): the drift is its exact flow.
  kFreeRigidBody = 1u << 1,
};

struct StepperTraits {
  int order = 1;                       ///< classical order of convergence (global error ~ dt^order)
  bool multistep = false;              ///< keeps history across steps (needs a start-up and resets)
  bool adaptive = false;               ///< chooses its own step below the requested one
  bool symplectic = false;             ///< symplectic for a separable Hamiltonian in (q, Ω)
  bool keeps_unit_quaternion = false;  ///< |q| = 1 without after_step renormalisation
  /// Order when every acceleration depends on position only (no drag, damping, Coriolis or
  /// gyroscopic terms): higher than `order` for Verlet-type schemes, 0 meaning "same as order".
  int conservative_order = 0;
  /// Multistep only: RHS evaluations of a step in steady stepping (0: not declared), and the
  /// evaluations one start-up (first step, after a topology change or a real change of dt)
  /// costs beyond that. The multistep tests and the energy audit hold the stepper to both.
  int steady_rhs_per_step = 0;
  int startup_extra_rhs = 0;
  /// Leapfrog type: after a step the velocity block (Ω and the energy channels) belongs to the
  /// half step before the positions, and Stepper::synchronise maps the state to whole steps
  /// for energy output (docs/integrators.md "Synchronised energy").
  bool staggered_velocity = false;
  std::uint32_t exact_flows = 0;  ///< bits of ExactFlow
  /// Growth per step of the energy of an undamped oscillation, |R(i y)|² with y = ω dt (R the
  /// step's amplification, integrators/stability.hpp), for the kinds on which the stepper is
  /// unstable at every dt: an elastic oscillation (position forces: the bond modes) and an
  /// inertial one (Coriolis rotating the velocity, which some kicks take explicitly). Null where
  /// the stepper is stable below a step limit. The energy audit accepts a blow-up only where
  /// these predict it.
  double (*elastic_energy_growth)(double y) = nullptr;
  double (*inertial_energy_growth)(double y) = nullptr;
  /// Order of the energy error at the synchronised state (Stepper::synchronise) when every
  /// acceleration depends on position only, where it exceeds the trajectory's order: the
  /// half-kicked state of kick-then-drift is Störmer–Verlet's, whose energy error is O(dt²).
  /// 0: the order of the trajectory. The energy audit holds the stepper to it.
  int conservative_energy_order = 0;
  int energy_order_for(bool position_forces_only) const noexcept {
    return position_forces_only && conservative_energy_order > 0 ? conservative_energy_order
                                                                 : order_for(position_forces_only);
  }
  int order_for(bool position_forces_only) const noexcept {
    return position_forces_only && conservative_order > 0 ? conservative_order : order;
  }
};

struct StepResult {
  double dt_taken_s = 0.0;  ///< the accepted step (≤ requested for adaptive steppers)
  int rhs_evaluations = 0;
};

class Stepper {
 public:
  virtual ~Stepper() = default;
  virtual std::string_view name() const noexcept = 0;
  virtual const StepperTraits& traits() const noexcept = 0;
  /// Advance y from t by one step of at most dt (exactly dt unless adaptive).
  virtual StepResult step(Dynamics& dynamics, Vector& y, double t, double dt) = 0;
  /// Map y, a state of the run at time t (after a step, or the initial state), to the state whose
  /// velocity block belongs to time t as its positions do; dt is the run's step (the lag is half
  /// of it, and a cut last step keeps the lag: docs/integrators.md). Returns the RHS evaluations
  /// spent. For energy output only: the caller passes a copy, the run goes on from the state as
  /// stepped. A pure function of (y, t, dt) and the stepper's options (no history is read or
  /// written), so sampling energy never changes a run or its restart. Steppers without
  /// traits().staggered_velocity leave y unchanged at no cost.
  virtual int synchronise(Dynamics& /*dynamics*/, Vector& /*y*/, double /*t*/,
                          double /*dt*/) const {
    return 0;
  }
  /// Forget multistep history (start-up again on the next step).
  virtual void reset() {}
  /// Internal state needed for a bitwise restart (history, step-size proposal), and its restore.
  /// restore_state throws std::invalid_argument for anything save_state could not have written.
  virtual std::vector<double> save_state() const { return {}; }
  virtual void restore_state(std::span<const double> /*state*/) {}
  /// Whether the restored state belongs to an ODE of this size (history vectors of that length).
  virtual bool restored_state_fits(Eigen::Index /*state_size*/) const { return true; }
  /// Options in force whose defaults the run records in /params (time.integrator_options.KEY),
  /// e.g. gyroscopic = exact; a stepper with nothing to record returns none.
  virtual StepperOptions options() const { return {}; }
};

}  // namespace qusi::integrators
