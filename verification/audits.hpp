// The convergence and energy audits (issues 5 and 12). Each loops over the analytic cases and
// the registered steppers (the tables, not a list of names), so a new case or stepper is audited
// with no other edit. Every row says whether it tested what it claims (`tested`) and how
// (`kind`, `reason`); `pass` is true only for a tested row within its margin. The rules, their
// margins and why they are that big are in docs/verification.md "Audits".
//
// Convergence, fixed step: each stepper's own dt range, found by coarsening the case's dt while
// the error grows at the declared order, so that at least three levels stand 20 floors clear of
// the round-off floor; levels a factor min(2, 16^(1/p)) apart; the order is the least-squares
// slope over the finest three clear levels. Rows whose stepper declares the case's flow exact
// (StepperTraits::exact_flows) are held to the floor at every level instead. Non-smooth cases
// declare the order they limit a stepper to, and why. Adaptive steppers run without a step cap,
// rtol over eight decades; the slope of log(error) against log(rtol) must be near 1.
// Energy: conservative cases over at least 50 periods, relative drift of the total energy;
// dissipative cases, the budget residual; five levels, every one classified (order-tested, at
// the floor, pre-asymptotic, or a blow-up, which passes only where the stepper's declared growth
// on the case's kind of oscillation predicts it). Hamiltonian cases add a boundedness row per
// stepper: the drift after 50, 100 and 200 periods, bounded or secular; symplectic steppers
// must be bounded.
// Both report the RHS evaluations per step of every run; a multistep stepper that declares its
// counts fails a row whose runs spend more than one start-up at the first step, after each
// topology change and at the cut last step.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace qusi::verification {

struct ConvergenceRow {
  std::string case_name, integrator, options;
  int declared_order = 0;  ///< the stepper's order on this case
  int expected_order = 0;  ///< the order the row must reach (non-smooth: min(declared, case's))
  /// Fitted slope of log(error): against log(dt), or against log(rtol) for an adaptive row; NaN
  /// when fewer than three levels stand clear of the floor.
  double observed_order = 0.0;
  double limit = 0.0;       ///< the slope the row must reach (adaptive: the lower end of its band)
  double limit_high = 0.0;  ///< adaptive rows: the upper end of the slope band
  std::vector<double> dts, errors, tolerances, floors;
  std::vector<double> rhs_per_step;           ///< RHS evaluations per accepted step, per level
  std::vector<std::int64_t> rhs_evaluations;  ///< RHS evaluations of each level's run
  std::vector<int> fitted;                    ///< the levels the slope was fitted over
  double horizon_s = 0.0;                     ///< the runs' length (an order row may lengthen it)
  /// "closed form" (the case's exact reference) or "model" (the model's own solution at a fine
  /// step: AnalyticCase::model_reference, or an order row whose closed form floors out).
  std::string reference;
  std::string error_unit;
  bool smooth = true;
  bool adaptive = false;
  std::string kind;  ///< "order", "exact", "non-smooth", "tolerance"
  bool tested = false;
  bool pass = false;
  std::string reason;  ///< what the row tested and against what, or why it could not
  std::string note;    ///< failures: the run that failed, the multistep count that is off
};

struct AuditOptions {
  bool quick = false;
  std::vector<std::string> cases;        ///< empty: all
  std::vector<std::string> integrators;  ///< empty: all (and every ARKODE ERK table)
};

std::vector<ConvergenceRow> convergence_audit(const AuditOptions& options);

struct EnergyRow {
  std::string case_name, integrator;
  std::string kind;  ///< "drift", "budget" or "boundedness"
  bool conservative = true;
  double periods = 0.0;  ///< run length in periods of the case's slowest oscillation (0: none)
  double dt_s = 0.0, t_end_s = 0.0;
  int declared_order = 0;
  std::vector<double> dts, values;  ///< per level: max relative drift, or relative residual
  /// Per level: the energy growth the stepper's declared stability predicts, |R|^(2N) − 1
  /// (NaN where it declares none for the case's oscillation).
  std::vector<double> predicted;
  std::vector<std::string> level_status;  ///< tested, floor, pre-asymptotic, unstable, blew up
  std::vector<int> fitted;                ///< the levels the order was fitted over
  double value = 0.0;                     ///< the value at the coarsest level
  double observed_order = 0.0;            ///< fitted over the tested levels (NaN: not fitted)
  double limit = 0.0;                     ///< the order the row must reach
  /// Boundedness rows: drift after 50, 100 and 200 periods and the classification.
  std::vector<double> checkpoint_periods, checkpoint_drift;
  std::string classification;        ///< "bounded", "secular", "unstable"
  std::vector<double> rhs_per_step;  ///< RHS evaluations per accepted step, at each level
  bool tested = false;
  bool pass = false;
  std::string reason;
  std::string note;
};

std::vector<EnergyRow> energy_audit(const AuditOptions& options);

/// Write DIR/convergence.{json,md} and DIR/work_precision.json; true when every row passes.
bool write_convergence(const std::vector<ConvergenceRow>& rows, const std::filesystem::path& dir);
/// Write DIR/energy.json and DIR/energy.md; returns true when every row passes.
bool write_energy(const std::vector<EnergyRow>& rows, const std::filesystem::path& dir);

}  // namespace qusi::verification
