// Dense frictional packs (issue 11): every row of verification/dense_packs.cpp (the shipped cases
// in cases/dense/, shortened, with the default stepper and with lie-rk4) must pass its checks, as
// in `qusi suite`. The bug these catch: with the eq 21-23 friction relaxation time equal to the
// step (tau = dt), every floe of a pack with several sticking contacts chatters, and the booked
// friction loss grows to many times the energy put in (the floe field's residual was 0.94 of the
// largest budget term over 10 min, against the 1 % bound). Each run prints its row of the table
// in docs/verification.md "Dense packs".
#include <gtest/gtest.h>

#include <cctype>
#include <cstdio>
#include <optional>
#include <string>

#include "app/dense_pack_run.hpp"

namespace qusi {
namespace {

using verification::DensePackRow;

app::DensePackRun run_and_print(const DensePackRow& row,
                                std::optional<double> cap_time_s = std::nullopt) {
  const app::DensePackRun r = app::run_dense_pack(row, cap_time_s);
  const verification::DensePackFigures& f = r.figures;
  std::printf("| %s | %s | %.0f s | %.3g | %.3g J | %.3g | %.3g %% | %.3g %% | %.3g s |\n",
              std::string(row.case_name).c_str(), std::string(row.integrator).c_str(), row.t_end_s,
              f.residual_fraction, f.kinetic_J, f.bonds_failed_fraction,
              100.0 * f.mean_overlap_fraction, 100.0 * f.max_overlap_fraction, f.live_dt_limit_s);
  return r;
}

class DensePackRowTest : public ::testing::TestWithParam<const DensePackRow*> {};

TEST_P(DensePackRowTest, PassesItsChecks) {
  const DensePackRow& row = *GetParam();
  const app::DensePackRun r = run_and_print(row);
  for (const verification::Check& k : verification::dense_pack_checks(row, r.figures)) {
    EXPECT_TRUE(k.pass) << verification::dense_pack_label(row) << ": " << k.name << " = " << k.value
                        << " (limit " << k.limit << "; " << k.reason << ")";
  }
}

std::vector<const DensePackRow*> rows() {
  std::vector<const DensePackRow*> out;
  for (const DensePackRow& r : verification::dense_pack_rows()) out.push_back(&r);
  return out;
}

INSTANTIATE_TEST_SUITE_P(Rows, DensePackRowTest, ::testing::ValuesIn(rows()),
                         [](const ::testing::TestParamInfo<const DensePackRow*>& p) {
                           std::string n = verification::dense_pack_label(*p.param);
                           for (char& c : n) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return n;
                         });

// The floe field with the text's literal relaxation time tau = dt: the run's own check must see
// the chatter (friction relaxation beyond the explicit limit) and the budget check must fail,
// which is what the rows above guard against.
TEST(DensePack, FloesIntoWallWithTauEqualToTheStepFailTheBudgetAndAreFlagged) {
  const DensePackRow& row = verification::dense_pack_rows().front();
  ASSERT_EQ(row.case_name, "dense-floes-wall");
  ASSERT_EQ(row.integrator, "text-euler");
  const app::DensePackRun r = run_and_print(row, 0.25);
  EXPECT_GT(r.figures.residual_fraction, 0.1);
  ASSERT_FALSE(r.figures.warnings.empty());
  EXPECT_NE(r.figures.warnings.front().find("relaxing at 1/tau"), std::string::npos);
  bool budget_failed = false;
  for (const verification::Check& k : verification::dense_pack_checks(row, r.figures)) {
    if (k.name.rfind("energy budget", 0) == 0) budget_failed = !k.pass;
  }
  EXPECT_TRUE(budget_failed);
}

// The implicit-explicit ARKODE stepper (dissipation implicit) on the floe field, 30 s: with
// tau = dt its Newton iteration failed on the friction at t = 13-16 s (ARK_CONV_FAILURE, with
// either friction law); with the default tau = 4 dt the implicit friction is a well-conditioned
// dashpot and the budget closes to the Newton tolerance's level (measured 1.5e-7).
TEST(DensePack, FloesIntoWallRunUnderImex) {
  const DensePackRow row{"dense-floes-wall",
                         "arkode-imex",
                         30.0,
                         1e-5,
                         "arkode-imex: Newton tolerance 1e-10 relative; measured 1.5e-7",
                         verification::DensePhysics::friction_dominates};
  const app::DensePackRun r = run_and_print(row);
  EXPECT_EQ(r.summary.t_end_s, 30.0);
  for (const verification::Check& k : verification::dense_pack_checks(row, r.figures)) {
    EXPECT_TRUE(k.pass) << k.name << " = " << k.value << " (limit " << k.limit << ")";
  }
}

}  // namespace
}  // namespace qusi
