// The dense-pack cases (issue 11, cases/dense/, docs/verification.md "Dense packs"): many-element
// runs held to the energy budget and to their own physics. Each row runs a shipped case, shortened,
// with one stepper; the suite (`qusi suite`, full tier) and the `verification` ctest tier
// (tests/verification/test_dense_packs.cpp) both run the rows through the runner that `qusi run`
// uses and judge them with dense_pack_checks.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "verification/analytic_cases.hpp"

namespace qusi::verification {

/// What a row must show besides the budget and the run checks.
enum class DensePhysics {
  friction_dominates,  ///< friction carries most of the losses (separate floes)
  bonds_fail,          ///< at least 5 % of the bonds fail, and damage is booked
  wall_does_work,      ///< the prescribed (moving) elements put work in
};

struct DensePackRow {
  std::string_view case_name;  ///< a shipped case (qusi list cases)
  std::string_view integrator;
  double t_end_s;
  double residual_limit;  ///< budget residual / largest budget term
  std::string_view residual_why;
  DensePhysics physics;
};

/// The rows: every dense case with the default stepper and with lie-rk4 at the same dt.
std::span<const DensePackRow> dense_pack_rows() noexcept;

/// What a run of a row measured (app::RunSummary reduced to what the checks need).
struct DensePackFigures {
  double residual_fraction = 0.0;
  double kinetic_J = 0.0;
  double inputs_J = 0.0;
  double losses_J = 0.0;
  double initial_total_J = 0.0;
  double friction_loss_J = 0.0;
  double damage_loss_J = 0.0;
  double prescribed_work_J = 0.0;
  double bonds_failed_fraction = 0.0;
  double mean_overlap_fraction = 0.0;
  double max_overlap_fraction = 0.0;
  double live_dt_limit_s = 0.0;
  std::vector<std::string> warnings;  ///< from the run checks (docs/cli.md "Run checks")
};

/// The checks of one row: budget below its limit, no run-check warning, losses never above the
/// inputs plus the initial energy, and the row's physics.
std::vector<Check> dense_pack_checks(const DensePackRow& row, const DensePackFigures& f);

/// "name/integrator", the row's label in reports and test names.
std::string dense_pack_label(const DensePackRow& row);

}  // namespace qusi::verification
