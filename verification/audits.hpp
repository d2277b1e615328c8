// The convergence and energy audits (issue 5). Each loops over the analytic cases and the
// registered steppers (the tables, not a list of names), so a new case or stepper is audited with
// no other edit.
//
// Convergence: each case at dt, dt/2, dt/4, dt/8 (adaptive steppers: rtol 1e-4 .. 1e-10 with dt
// as the largest step), error against the exact reference, observed order from the finest pair
// of errors above the round-off floor. A row fails when a smooth case shows an order below the
// declared one minus 0.2 (DESIGN.md: measure, do not assume).
// Energy: conservative cases over at least 50 periods of their slowest oscillation, relative
// drift of the total energy; dissipative cases, closure of the energy budget; both at dt, dt/2,
// dt/4, order-tested where the values are in the asymptotic range.
// Both report the RHS evaluations per step of every run; a multistep stepper that declares its
// counts (StepperTraits::steady_rhs_per_step, startup_extra_rhs) fails a row whose runs spend
// more than one start-up at the first step, after each topology change and at the cut last step.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace qusi::verification {

struct ConvergenceRow {
  std::string case_name, integrator, options;
  int declared_order = 0;
  double observed_order = 0.0;  ///< NaN when not measurable (every error at the floor)
  std::vector<double> dts, errors, tolerances;
  std::vector<double> rhs_per_step;  ///< RHS evaluations per accepted step, at each level
  std::string error_unit;
  bool smooth = true;
  bool adaptive = false;
  bool pass = true;
  std::string note;
};

struct AuditOptions {
  bool quick = false;
  std::vector<std::string> cases;        ///< empty: all
  std::vector<std::string> integrators;  ///< empty: all (and every ARKODE ERK table)
};

std::vector<ConvergenceRow> convergence_audit(const AuditOptions& options);

struct EnergyRow {
  std::string case_name, integrator;
  bool conservative = true;
  double periods = 0.0;  ///< run length in periods of the case's slowest oscillation (0: none)
  double dt_s = 0.0, t_end_s = 0.0;
  double value = 0.0;  ///< max relative drift (conservative) or relative budget residual
  double limit = 0.0;
  std::vector<double> rhs_per_step;  ///< RHS evaluations per accepted step, at each level
  bool tested = false;  ///< in the asymptotic range of a smooth case: the order was tested
  bool pass = true;
  std::string note;
};

std::vector<EnergyRow> energy_audit(const AuditOptions& options);

/// Write DIR/convergence.json and DIR/convergence.md; returns true when every row passes.
bool write_convergence(const std::vector<ConvergenceRow>& rows, const std::filesystem::path& dir);
/// Write DIR/energy.json and DIR/energy.md; returns true when every row passes.
bool write_energy(const std::vector<EnergyRow>& rows, const std::filesystem::path& dir);

}  // namespace qusi::verification
