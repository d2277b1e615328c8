// The fast verification tier (label verification): every analytic case passes its physical
// checks with its own integrator, a set of steppers shows its declared order on smooth cases,
// and the energy budget closes at the declared order. Each assertion fails when a sign, a law or
// a stepper is broken (the closing note of issue 5 lists the breakages tried).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string_view>
#include <utility>

#include "verification/analytic_cases.hpp"
#include "verification/audits.hpp"

namespace qusi::verification {
namespace {

class AnalyticCaseTest : public ::testing::TestWithParam<const AnalyticCase*> {};

TEST_P(AnalyticCaseTest, PassesItsPhysicalChecks) {
  const AnalyticCase& c = *GetParam();
  RunSettings s;
  const CaseRun r = run_analytic(c, s);
  ASSERT_FALSE(r.failed) << r.failure;
  ASSERT_FALSE(r.checks.empty());
  for (const Check& k : r.checks) {
    EXPECT_TRUE(k.pass) << c.name << ": " << k.name << " = " << k.value << " (limit " << k.limit
                        << "; " << k.reason << ")";
  }
}

// Every case in the table, with no list to keep in step.
std::vector<const AnalyticCase*> all_cases() {
  std::vector<const AnalyticCase*> out;
  for (const AnalyticCase& c : analytic_cases()) out.push_back(&c);
  return out;
}

INSTANTIATE_TEST_SUITE_P(Cases, AnalyticCaseTest, ::testing::ValuesIn(all_cases()),
                         [](const auto& param_info) {
                           std::string n(param_info.param->name);
                           for (char& ch : n) {
                             if (ch == '-') ch = '_';
                           }
                           return n;
                         });

// Issue 11, a day of spinning free drift at 70 N (verify-drift-spin-day): with the exact
// torque-free drift every split stepper keeps the floe on its great circle and its speed; with
// the gyroscopic term among the kicks (gyroscopic = "explicit", the text's literal eq 44-46) its
// checks fail: the bug this case catches. lie-rk4 is printed for comparison.
TEST(SpinningDriftDay, ExactDriftKeepsTheGreatCircleAndTheExplicitKickDoesNot) {
  const AnalyticCase* c = find_analytic_case("verify-drift-spin-day");
  ASSERT_NE(c, nullptr);
  const auto run = [&](const char* integrator, const integrators::StepperOptions& options) {
    RunSettings s;
    s.integrator = integrator;
    s.options = options;
    const CaseRun r = run_analytic(*c, s);
    EXPECT_FALSE(r.failed) << r.failure;
    EXPECT_EQ(r.checks.size(), 2u);
    std::printf("%-17s %-9s off great circle %.3e m, max |v/v0 - 1| %.3e, error %.3e m\n",
                integrator, options.empty() ? "" : options.begin()->second.c_str(),
                r.checks.at(0).value, r.checks.at(1).value, r.error);
    return r;
  };
  for (const char* name : {"text-euler", "symplectic-euler", "lie-verlet"}) {
    const CaseRun exact = run(name, {{"gyroscopic", "exact"}});
    for (const Check& k : exact.checks) {
      EXPECT_TRUE(k.pass) << name << ": " << k.name << " = " << k.value << " (limit " << k.limit
                          << "; " << k.reason << ")";
    }
    // Every explicit variant gains speed (2.6 % a day, lie-verlet's half kicks 1.3 %); the
    // one-sided Euler kicks also leave the great circle by ~52 m, lie-verlet's symmetric kicks by
    // only ~0.2 m.
    const CaseRun expl = run(name, {{"gyroscopic", "explicit"}});
    EXPECT_FALSE(expl.checks.at(1).pass)
        << name << " explicit: speed change " << expl.checks.at(1).value;
    if (std::string_view(name) != "lie-verlet") {
      EXPECT_FALSE(expl.checks.at(0).pass)
          << name << " explicit: off great circle " << expl.checks.at(0).value << " m";
    }
  }
  run("lie-rk4", {});
}

// Declared order on a position-only oscillator (the bond) and on a velocity-dependent one
// (Coriolis), for every fixed-step stepper family.
TEST(ConvergenceTier, SteppersShowTheirDeclaredOrder) {
  AuditOptions o;
  o.cases = {"verify-bond-oscillation", "verify-inertial-75n"};
  o.integrators = {"text-euler", "forward-euler", "symplectic-euler", "ab2",
                   "ab3",        "rk4-project",   "lie-heun",         "lie-rk3",
                   "lie-rk4",    "lie-verlet",    "odeint-rk4",       "odeint-velocity-verlet",
                   "arkode-erk"};
  const auto rows = convergence_audit(o);
  ASSERT_EQ(rows.size(), o.cases.size() * o.integrators.size());
  for (const ConvergenceRow& r : rows) {
    ASSERT_FALSE(std::isnan(r.observed_order))
        << r.case_name << " " << r.integrator << ": errors at the floor, order not measured";
    EXPECT_TRUE(r.pass) << r.case_name << " " << r.integrator << ": observed order "
                        << r.observed_order << ", declared " << r.declared_order;
  }
}

// The adaptive rows (no step cap, rtol 1e-2 .. 1e-10, every tolerance scaled with rtol) of both
// Dormand-Prince 5(4) implementations on the undamped and the damped bond oscillation. On
// verify-bond-damped arkode-erk-adaptive also takes 1.5x the RHS evaluations and reaches a 10x
// smaller error from rtol 1e-5 to 1e-7: a slope of 1 predicts 100x, and h ∝ rtol^(1/5) 2.5x the
// evaluations. With its energy floor fixed at atol_energy_J = 1 J, the bond-loss channel
// (5e4 J, tolerance rtol·5e4 J + 1 J: 1.5 J at 1e-5, 1.005 J at 1e-7) held the step there:
// 266 and 317 evaluations (1.19x), errors 6.4e-5 and 1.2e-5 m (5.2x), slope 0.55.
TEST(ConvergenceTier, AdaptiveErrorFollowsTheTolerance) {
  AuditOptions o;
  o.cases = {"verify-bond-oscillation", "verify-bond-damped"};
  o.integrators = {"arkode-erk-adaptive", "odeint-dopri5"};
  const auto rows = convergence_audit(o);
  ASSERT_EQ(rows.size(), o.cases.size() * o.integrators.size());
  for (const ConvergenceRow& r : rows) {
    SCOPED_TRACE(r.case_name + " " + r.integrator);
    ASSERT_EQ(r.kind, "tolerance");
    EXPECT_TRUE(r.tested) << r.reason;
    EXPECT_TRUE(r.pass) << "slope " << r.observed_order << " against rtol, band [" << r.limit
                        << ", " << r.limit_high << "]";
    if (r.case_name != "verify-bond-damped" || r.integrator != "arkode-erk-adaptive") continue;
    const auto level = [&](double rtol) {
      const auto it = std::find_if(r.tolerances.begin(), r.tolerances.end(),
                                   [&](double t) { return std::abs(t / rtol - 1.0) < 1e-9; });
      EXPECT_NE(it, r.tolerances.end()) << "no level at rtol " << rtol;
      return static_cast<std::size_t>(it - r.tolerances.begin());
    };
    const std::size_t a = level(1e-5), b = level(1e-7);
    ASSERT_LT(std::max(a, b), r.errors.size());
    EXPECT_GE(r.errors[a], 10.0 * r.errors[b])
        << "errors " << r.errors[a] << " and " << r.errors[b] << " m at rtol 1e-5 and 1e-7";
    EXPECT_GE(static_cast<double>(r.rhs_evaluations[b]),
              1.5 * static_cast<double>(r.rhs_evaluations[a]))
        << r.rhs_evaluations[a] << " and " << r.rhs_evaluations[b]
        << " RHS evaluations at rtol 1e-5 and 1e-7";
  }
}

// Energy drift (conservative) and budget closure (dissipative) fall at the declared order; each
// row below has levels in its asymptotic range, so the order is actually tested.
TEST(EnergyTier, EnergyErrorFallsAtTheDeclaredOrder) {
  const std::pair<const char*, const char*> pairs[] = {
      {"verify-bond-damped", "text-euler"},
      {"verify-bond-damped", "lie-verlet"},
      {"verify-bond-scissor", "lie-rk4"},
      {"verify-bond-scissor", "lie-verlet"},
      {"verify-drag-terminal-coriolis", "text-euler"},
      {"verify-drag-terminal-coriolis", "lie-rk4"}};
  for (const auto& [name, integrator] : pairs) {
    AuditOptions o;
    o.cases = {name};
    o.integrators = {integrator};
    const auto rows = energy_audit(o);
    ASSERT_GE(rows.size(), 1u);
    const EnergyRow& r = rows.front();
    ASSERT_NE(r.kind, "boundedness");
    EXPECT_TRUE(r.tested) << name << " " << integrator << ": " << r.reason;
    EXPECT_GE(r.fitted.size(), 2u) << name << " " << integrator << ": " << r.reason;
    EXPECT_TRUE(r.pass) << name << " " << integrator << ": " << r.reason;
  }
}

// A stepper unstable on an undamped oscillation at every dt (forward Euler, |1 + i ω dt| > 1)
// passes only because its declared growth predicts each level's drift; the boundedness rows
// tell the symplectic lie-verlet (bounded) from lie-rk4 (secular, drift ∝ time).
TEST(EnergyTier, BlowUpsArePredictedAndBoundednessIsClassified) {
  AuditOptions o;
  o.cases = {"verify-bond-oscillation"};
  o.integrators = {"forward-euler", "lie-verlet", "lie-rk4"};
  const auto rows = energy_audit(o);
  ASSERT_EQ(rows.size(), 6u);  // a drift and a boundedness row per stepper
  for (const EnergyRow& r : rows) {
    ASSERT_TRUE(r.tested) << r.integrator << " " << r.kind << ": " << r.reason;
    EXPECT_TRUE(r.pass) << r.integrator << " " << r.kind << ": " << r.reason;
    if (r.integrator == "forward-euler" && r.kind == "drift") {
      for (std::size_t k = 0; k < r.values.size(); ++k) {
        EXPECT_EQ(r.level_status[k], "unstable (as predicted)")
            << "level " << k << ": " << r.values[k] << " against " << r.predicted[k];
      }
    }
    if (r.kind != "boundedness") continue;
    ASSERT_EQ(r.checkpoint_drift.size(), 3u);
    if (r.integrator == "lie-verlet") {
      EXPECT_EQ(r.classification, "bounded") << r.reason;
    } else if (r.integrator == "lie-rk4") {
      // Linear growth: the drift after 200 periods is four times that after 50 (±10 %).
      EXPECT_EQ(r.classification, "secular") << r.reason;
      EXPECT_NEAR(r.checkpoint_drift[2] / r.checkpoint_drift[0], 4.0, 0.4) << r.reason;
    } else {
      EXPECT_EQ(r.classification, "unstable") << r.reason;
    }
  }
}

// The order-8 Fehlberg table is order-tested (not passed at the floor), with observed order at
// least 7.3, and an adaptive stepper's error scales with rtol over four decades with no step cap.
TEST(ConvergenceTier, HighOrderAndAdaptiveRowsAreTested) {
  AuditOptions o;
  o.cases = {"verify-drift-spin-rigid"};
  o.integrators = {"arkode-erk:ARKODE_FEHLBERG_13_7_8", "odeint-dopri5"};
  const auto rows = convergence_audit(o);
  ASSERT_EQ(rows.size(), 2u);
  for (const ConvergenceRow& r : rows) {
    ASSERT_TRUE(r.tested) << r.integrator << ": " << r.reason;
    EXPECT_TRUE(r.pass) << r.integrator << ": observed " << r.observed_order << "; " << r.reason;
    if (r.adaptive) {
      EXPECT_EQ(r.kind, "tolerance");
      EXPECT_GE(r.fitted.size(), 5u);
      EXPECT_EQ(r.dts.front(), r.horizon_s) << "an adaptive row runs without a step cap";
    } else {
      EXPECT_EQ(r.kind, "order");
      EXPECT_GE(r.observed_order, 7.3);
      EXPECT_GE(r.fitted.size(), 3u);
    }
  }
}

}  // namespace
}  // namespace qusi::verification
