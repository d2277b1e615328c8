// Dense frictional packs (issue 11): the shipped cases in cases/dense/, shortened, with the default
// stepper and with lie-rk4, each held to a budget bound and to physical checks. The bug these
// catch: with the eq 21-23 friction relaxation time equal to the step (tau = dt), every floe of a
// pack with several sticking contacts chatters, and the booked friction loss grows to many times
// the energy put in (the floe field's residual was 0.94 of the largest budget term over 10 min;
// over the 10 min run here too, against the 1 % bound). Each test prints its row of the table in
// docs/verification.md "Dense packs".
#include <gtest/gtest.h>

#include <cstdio>
#include <optional>
#include <string>

#include "app/runner.hpp"
#include "cases/case_library.hpp"

namespace qusi {
namespace {

struct PackRun {
  app::RunSummary s;
  double bonds_failed_fraction = 0.0;
};

PackRun run_pack(const std::string& name, double t_end_s, const std::string& integrator,
                 std::optional<double> cap_time_s = std::nullopt) {
  std::optional<cases::CaseConfig> config = cases::find_case(name);
  EXPECT_TRUE(config.has_value()) << name << " is not a shipped case";
  if (!config) return {};
  if (cap_time_s) config->params.collision.cap_time_s = *cap_time_s;
  app::RunOptions opt;
  opt.write_output = false;
  opt.t_end_s = t_end_s;
  opt.integrator = integrator;
  PackRun r;
  r.s = app::run_case(*config, opt);
  if (r.s.bonds_initial > 0) {
    r.bonds_failed_fraction =
        static_cast<double>(r.s.bonds_initial - r.s.bonds_final) / r.s.bonds_initial;
  }
  std::printf("| %s | %s | %.0f s | %.3g | %.3g J | %.3g | %.3g %% | %.3g %% | %.3g s |\n",
              name.c_str(), integrator.c_str(), t_end_s, r.s.residual_fraction, r.s.final.kinetic_J,
              r.bonds_failed_fraction, 100.0 * r.s.mean_overlap_fraction,
              100.0 * r.s.max_overlap_fraction, r.s.live_dt_limit_s);
  return r;
}

// What every dense-pack run must show: a closed budget, no warning from the run's checks (no
// overlap beyond 5 % of an element, no step beyond the live stiffness or friction-relaxation
// limits), and dissipation that never exceeds what was put in plus the energy held at the start
// (all these packs start at rest, with no stored energy).
void expect_sound(const PackRun& r, double residual_bound) {
  EXPECT_LE(r.s.residual_fraction, residual_bound);
  EXPECT_TRUE(r.s.warnings.empty()) << r.s.warnings.front();
  EXPECT_LE(r.s.final.losses_J(), r.s.final.inputs_J() + r.s.initial.total_J());
  EXPECT_GT(r.s.final.losses_J(), 0.0);
}

// The floe field pushed into the wall, 10 min: with the default stepper the residual must be below
// 1 % (measured 0.67 %: the text scheme's first-order energy error, largest in the first minutes
// while the wind accelerates the floes from rest, 1.6 % at 5 min, 0.07 % after two days); lie-rk4
// at the same dt below 1e-4 (measured 1.9e-5; friction is smooth in the relative velocity, so
// RK4 keeps its order). Physical: the friction channel carries real loss, the wall holds (the
// floes next to it overlap it by less than 5 %, checked by the run's overlap check).
TEST(DensePack, FloesIntoWallCloseTheBudget) {
  const PackRun te = run_pack("dense-floes-wall", 600.0, "text-euler");
  expect_sound(te, 0.01);
  const PackRun rk = run_pack("dense-floes-wall", 600.0, "lie-rk4");
  expect_sound(rk, 1e-4);
  // Friction does most of the dissipating in this pack (no bond viscosity, no normal damping;
  // the ocean drag is small at these speeds), in both runs alike.
  const double friction_te = te.s.final.channels_J[static_cast<int>(model::Channel::friction_loss)];
  const double friction_rk = rk.s.final.channels_J[static_cast<int>(model::Channel::friction_loss)];
  EXPECT_GT(friction_te, 0.5 * te.s.final.losses_J());
  // The two steppers solve the same ODE: their friction losses agree to the text scheme's first
  // order (measured 2 %; the bug above gave a factor of 27).
  EXPECT_NEAR(friction_te / friction_rk, 1.0, 0.1);
}

// The implicit-explicit ARKODE stepper (dissipation implicit) on the same field, 30 s: with
// tau = dt its Newton iteration failed on the friction at t = 13-16 s (ARK_CONV_FAILURE, with
// either friction law); with the default tau = 4 dt the implicit friction is a well-conditioned
// dashpot and the run closes its budget to rounding of the Newton tolerance (measured 1e-7).
TEST(DensePack, FloesIntoWallRunUnderImex) {
  const PackRun r = run_pack("dense-floes-wall", 30.0, "arkode-imex");
  EXPECT_EQ(r.s.t_end_s, 30.0);
  expect_sound(r, 1e-5);
}

// The same field with the text's literal relaxation time tau = dt: the run's own check must see
// the chatter (friction relaxation beyond the explicit limit) and the budget must fail, which is
// what the bound above guards against.
TEST(DensePack, FloesIntoWallWithTauEqualToTheStepAreFlagged) {
  const PackRun r = run_pack("dense-floes-wall", 600.0, "text-euler", 0.25);
  EXPECT_GT(r.s.residual_fraction, 0.1);
  ASSERT_FALSE(r.s.warnings.empty());
  EXPECT_NE(r.s.warnings.front().find("relaxing at 1/tau"), std::string::npos);
}

// A weakly bonded sheet failing against the wall, 10 min: bonds fail (in compression, shear and
// tension), failed pairs become collisions that weaken (eq 32-36), and the budget still closes
// below 1 % with the default stepper at the admitted dt (measured 4e-4) and below 1e-4 with
// lie-rk4 (measured 4e-8).
TEST(DensePack, SheetFailingAgainstWallClosesTheBudget) {
  const PackRun te = run_pack("dense-sheet-wall", 600.0, "text-euler");
  expect_sound(te, 0.01);
  EXPECT_GT(te.bonds_failed_fraction, 0.05);
  EXPECT_GT(te.s.final.damage_loss_J, 0.0);
  const PackRun rk = run_pack("dense-sheet-wall", 600.0, "lie-rk4");
  expect_sound(rk, 1e-4);
  EXPECT_GT(rk.bonds_failed_fraction, 0.05);
}

// The bonded sheet compressed by a column of control elements against the coast, 5 min (the
// whole case): the inputs are the control traction's work, the losses its damping, and failed
// bonds. Default stepper below 1 % (measured 0.39 %), lie-rk4 below 1e-4 (measured 9e-7).
TEST(DensePack, SheetPushedByControlElementsClosesTheBudget) {
  const PackRun te = run_pack("dense-sheet-control", 300.0, "text-euler");
  expect_sound(te, 0.01);
  EXPECT_GT(te.bonds_failed_fraction, 0.05);
  const PackRun rk = run_pack("dense-sheet-control", 300.0, "lie-rk4");
  expect_sound(rk, 1e-4);
  EXPECT_GT(rk.bonds_failed_fraction, 0.05);
}

// A pack sheared between a coast row and a moving row, 10 min: the only input is the moving
// wall's work, and friction takes it up.
TEST(DensePack, ShearedPackClosesTheBudget) {
  const PackRun te = run_pack("dense-shear-pack", 600.0, "text-euler");
  expect_sound(te, 0.01);
  EXPECT_GT(te.s.final.channels_J[static_cast<int>(model::Channel::prescribed_work)], 0.0);
  const PackRun rk = run_pack("dense-shear-pack", 600.0, "lie-rk4");
  expect_sound(rk, 1e-4);
}

}  // namespace
}  // namespace qusi
