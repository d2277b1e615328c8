// The fast verification tier (label verification): every analytic case passes its physical
// checks with its own integrator, a set of steppers shows its declared order on smooth cases,
// and the energy budget closes at the declared order. Each assertion fails when a sign, a law or
// a stepper is broken (the closing note of issue 5 lists the breakages tried).
#include <gtest/gtest.h>

#include <cmath>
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

// Energy drift (conservative) and budget closure (dissipative) fall at the declared order; each
// pair below is in its asymptotic range, so the order is actually tested.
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
    ASSERT_EQ(rows.size(), 1u);
    EXPECT_TRUE(rows[0].tested) << name << " " << integrator << ": " << rows[0].note;
    EXPECT_TRUE(rows[0].pass) << name << " " << integrator << ": " << rows[0].note;
  }
}

}  // namespace
}  // namespace qusi::verification
