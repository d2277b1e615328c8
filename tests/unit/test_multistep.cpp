// Multistep history (issue 12): AB2/AB3 restart only after a topology change or a real change of
// the step length, never because the driver's fixed steps h_n = fl(t0 + (n+1) dt) − fl(t0 + n dt)
// differ by the rounding of t. Every multistep stepper that declares its evaluation counts
// (StepperTraits::steady_rhs_per_step, startup_extra_rhs) is held to them over long runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "integrators/driver.hpp"
#include "integrators/registry.hpp"
#include "verification/analytic_cases.hpp"

namespace qusi::integrators {
namespace {

// A linear oscillator in two auxiliary channels (no bodies): as cheap as an RHS can be, so that
// 3e4 steps take milliseconds. It counts its evaluations and reports a topology change after
// the accepted steps listed in `changes`.
class Oscillator final : public Dynamics {
 public:
  std::set<std::int64_t> changes;
  std::int64_t rhs_calls = 0, steps = 0;
  model::StateLayout layout() const override { return {0, 2}; }
  // The force is elastic: steppers that split groups (text-euler) see it once.
  void rhs(double, const Vector& y, Vector& dydt, std::uint32_t groups) override {
    ++rhs_calls;
    dydt.resize(2);
    if (groups & model::kElastic) {
      dydt << y[1], -y[0];
    } else {
      dydt.setZero();
    }
  }
  model::StepReport after_step(double, Vector&, double, bool) override {
    model::StepReport r;
    r.topology_changed = changes.count(++steps) != 0;
    return r;
  }
  std::optional<std::string> state_fault(const Vector&) const override { return std::nullopt; }
};

Vector start() {
  Vector y(2);
  y << 1.0, 0.0;
  return y;
}

// The steppers that declare their multistep evaluation counts (ab2, ab3, text-euler).
std::vector<std::string> declared_multistep() {
  std::vector<std::string> out;
  for (const StepperInfo& s : steppers()) {
    const StepperTraits t = s.make({})->traits();
    if (t.multistep && t.steady_rhs_per_step > 0) out.emplace_back(s.name);
  }
  return out;
}

TEST(Multistep, AbStepsAreDeclared) {
  const std::vector<std::string> names = declared_multistep();
  EXPECT_NE(std::find(names.begin(), names.end(), "ab2"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "ab3"), names.end());
}

// 3e4 steps of 0.1 s: t/dt reaches 3e4, well past the ~4,500 where a 1e-12 relative test on
// consecutive steps starts to fire on rounding. Exactly one start-up, then the steady count.
TEST(Multistep, SteadySteppingCostsTheDeclaredEvaluationsOverALongRun) {
  for (const std::string& name : declared_multistep()) {
    SCOPED_TRACE(name);
    const auto stepper = make_stepper(name);
    const StepperTraits t = stepper->traits();
    Oscillator dyn;
    Vector y = start();
    const RunResult r = integrate(*stepper, dyn, y, 0.0, 3000.0, 0.1);
    ASSERT_EQ(r.steps, 30000);
    EXPECT_EQ(r.rhs_evaluations, dyn.rhs_calls);
    EXPECT_EQ(r.rhs_evaluations, t.steady_rhs_per_step * r.steps + t.startup_extra_rhs);
  }
}

// The same with a time origin far from zero (t/dt ~ 1e6 from the first step), where step lengths
// differ from dt by rounding from the first step on. (Beyond t/dt ~ 4.5e6 the driver's end-of-run
// slack, 1e-9 dt, is below an ulp of t: a separate matter.)
TEST(Multistep, RoundingOfALargeTimeOriginIsNotAChangeOfStep) {
  for (const std::string& name : declared_multistep()) {
    SCOPED_TRACE(name);
    const auto stepper = make_stepper(name);
    const StepperTraits t = stepper->traits();
    Oscillator dyn;
    Vector y = start();
    const double t0 = 1e5 + 0.1;  // not a multiple of dt in binary: every t_n is rounded
    const RunResult r = integrate(*stepper, dyn, y, t0, t0 + 2000.0, 0.1, nullptr, 0, t0);
    ASSERT_EQ(r.steps, 20000);
    EXPECT_EQ(r.rhs_evaluations, t.steady_rhs_per_step * r.steps + t.startup_extra_rhs);
  }
}

// A topology change restarts the history: exactly one more start-up per change.
TEST(Multistep, EachTopologyChangeCostsExactlyOneStartUp) {
  for (const std::string& name : declared_multistep()) {
    SCOPED_TRACE(name);
    const auto stepper = make_stepper(name);
    const StepperTraits t = stepper->traits();
    Oscillator dyn;
    dyn.changes = {7000, 15000};
    Vector y = start();
    const RunResult r = integrate(*stepper, dyn, y, 0.0, 2000.0, 0.1);
    ASSERT_EQ(r.steps, 20000);
    EXPECT_EQ(r.rhs_evaluations, t.steady_rhs_per_step * r.steps + 3 * t.startup_extra_rhs);
  }
}

// Adams-Bashforth on its own: a step off by a few ulp of t continues the history (one
// evaluation); a genuinely different step (shortened, or lengthened by 1e-9 relative, a new dt)
// starts up again with Runge-Kutta (order stages).
TEST(Multistep, AdamsBashforthRestartsOnlyOnARealChangeOfStep) {
  for (const char* name : {"ab2", "ab3"}) {
    SCOPED_TRACE(name);
    const double dt = 0.2;
    const auto fresh = [&](Oscillator& dyn, Vector& y, double& t) {
      auto s = make_stepper(name);
      y = start();
      t = 1e4 * dt;  // t/dt = 1e4, past the old 1e-12 threshold
      for (int k = 0; k < 3; ++k, t += dt) s->step(dyn, y, t, dt);
      return s;
    };
    const int order = make_stepper(name)->traits().order;
    Oscillator dyn;
    Vector y;
    double t = 0.0;
    {
      auto s = fresh(dyn, y, t);
      EXPECT_EQ(s->step(dyn, y, t, std::nextafter(dt, 1.0)).rhs_evaluations, 1);
      EXPECT_EQ(
          s->step(dyn, y, t, dt - 4.0 * std::numeric_limits<double>::epsilon() * t).rhs_evaluations,
          1);
    }
    for (const double h : {0.5 * dt, dt * (1.0 + 1e-9), 2.0 * dt}) {
      auto s = fresh(dyn, y, t);
      EXPECT_EQ(s->step(dyn, y, t, h).rhs_evaluations, order) << "h = " << h;
    }
  }
}

// A restart that continues with a new dt starts up again; with the same dt it does not, and it
// continues bit for bit.
TEST(Multistep, RestoredHistoryContinuesOrRestartsOnANewDt) {
  for (const char* name : {"ab2", "ab3"}) {
    SCOPED_TRACE(name);
    const double dt = 0.1;
    Oscillator dyn;
    auto a = make_stepper(name);
    Vector y = start();
    const RunResult r = integrate(*a, dyn, y, 0.0, 1000.0, dt);
    const std::vector<double> saved = a->save_state();
    auto b = make_stepper(name);
    b->restore_state(saved);
    Vector ya = y, yb = y;
    const double t = static_cast<double>(r.steps) * dt;
    EXPECT_EQ(a->step(dyn, ya, t, dt).rhs_evaluations, 1);
    EXPECT_EQ(b->step(dyn, yb, t, dt).rhs_evaluations, 1);
    EXPECT_EQ(ya, yb);
    auto c = make_stepper(name);
    c->restore_state(saved);
    EXPECT_EQ(c->step(dyn, yb, t, 0.5 * dt).rhs_evaluations, a->traits().order);
  }
}

// The case from issue 12: bond-oscillation at dt 0.2 s for 1,788 s (8,940 steps) cost 10,468
// evaluations with AB2 when rounding restarted the history; now one start-up only.
TEST(Multistep, BondOscillationCostsOneEvaluationPerStep) {
  const verification::AnalyticCase* c = verification::find_analytic_case("verify-bond-oscillation");
  ASSERT_NE(c, nullptr);
  for (const char* name : {"ab2", "ab3"}) {
    SCOPED_TRACE(name);
    verification::RunSettings rs;
    rs.integrator = name;
    rs.dt_s = 0.2;
    rs.t_end_s = 1788.0;
    rs.record_trace = false;
    rs.record_energy = false;
    rs.compute_error = false;
    const verification::CaseRun run = verification::run_analytic(*c, rs);
    ASSERT_FALSE(run.failed) << run.failure;
    const StepperTraits t = make_stepper(name)->traits();
    EXPECT_EQ(run.steps, 8940);
    EXPECT_EQ(run.rhs_evaluations, run.steps + t.startup_extra_rhs);
  }
}

}  // namespace
}  // namespace qusi::integrators
