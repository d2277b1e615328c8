// The shipped control-driven sheet (cases/dense/sheet-control.toml, issue 11) closes its energy
// budget: the control elements' traction work and damping loss are booked. A missing channel leaves
// a residual of the order of the largest budget term whatever dt (before the control channels: 15.5
// times it with text-euler, 22.8 times with arkode-erk-adaptive); with both booked only the
// scheme's error and the failures' step quantisation remain, and they shrink with dt.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "app/runner.hpp"
#include "cases/case_library.hpp"

namespace qusi {
namespace {

double largest_term(const app::RunSummary& s) {
  return std::max({std::abs(s.initial.total_J()), std::abs(s.final.total_J()),
                   std::abs(s.final.inputs_J()), s.final.losses_J()});
}

TEST(ControlBudget, SheetControlClosesAndShrinksWithDt) {
  const cases::CaseConfig config = *cases::find_case("dense-sheet-control");
  double residual[2];
  for (int k = 0; k < 2; ++k) {
    app::RunOptions opt;
    opt.write_output = false;
    opt.dt_s = config.time.dt_s / (k + 1);
    const app::RunSummary s = app::run_case(config, opt);
    EXPECT_LT(s.bonds_final, s.bonds_initial) << "bonds must fail, so that damage is booked too";
    EXPECT_GT(s.final.channels_J[static_cast<int>(model::Channel::control_traction_work)], 0.0);
    EXPECT_GT(s.final.channels_J[static_cast<int>(model::Channel::control_damping_loss)], 0.0);
    residual[k] = s.max_abs_residual_J / largest_term(s);
  }
  // text-euler at dt = 0.25 s measured 4.1e-3 of the largest term (dt/2: 4.8e-4); 1e-2 leaves
  // room for platform rounding of the failure times and is a thousandfold below a missing channel.
  EXPECT_LT(residual[0], 1e-2);
  EXPECT_LT(residual[1], 0.5 * residual[0]);
}

}  // namespace
}  // namespace qusi
