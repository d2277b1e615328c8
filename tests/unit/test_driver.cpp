// The time loop (integrators/driver.hpp) with adaptive steppers: where a run ends. The
// steppers' own behaviour is tested with them (test_arkode.cpp, test_multistep.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "integrators/driver.hpp"

namespace qusi::integrators {
namespace {

// Nothing moves: the driver's time bookkeeping is under test, not the dynamics.
class Still final : public Dynamics {
 public:
  model::StateLayout layout() const override { return {0, 1}; }
  void rhs(double, const Vector&, Vector& dydt, std::uint32_t) override { dydt.setZero(1); }
  model::StepReport after_step(double, Vector&, double, bool) override { return {}; }
  std::optional<std::string> state_fault(const Vector&) const override { return std::nullopt; }
};

// An adaptive stepper taking the steps of a script, each capped at the driver's dt, and
// reporting the step taken as t_reached − t with t_reached = t + h, as ARKODE and odeint do.
class Scripted final : public Stepper {
 public:
  explicit Scripted(std::vector<double> h_s) : h_s_(std::move(h_s)) {}
  std::string_view name() const noexcept override { return "scripted"; }
  const StepperTraits& traits() const noexcept override {
    static const StepperTraits t{1, false, true, false, false};
    return t;
  }
  StepResult step(Dynamics&, Vector&, double t, double dt) override {
    const double h = std::min(h_s_[std::min(next_++, h_s_.size() - 1)], dt);
    const double t_reached = t + h;
    return {t_reached - t, 0};
  }

 private:
  std::vector<double> h_s_;
  std::size_t next_ = 0;
};

class TimeRecorder final : public StepObserver {
 public:
  bool on_step(std::int64_t, double t, const Vector&, const model::StepReport&) override {
    times.push_back(t);
    return true;
  }
  std::vector<double> times;
};

// A first step t1 < t_end/2 and then the rest: t1 + (t_end − t1) rounds away from t_end in
// these cases (63.900000000000006 for 63.9, 71.69999999999999 for 71.7, ...), one ulp off,
// which the driver used to report as the end time. With no cap (dt = t_end, as the audits run
// adaptive rows) and with a cap that does not bind.
TEST(AdaptiveDriver, LastStepLandsExactlyOnTEnd) {
  struct Case {
    double t_end_s, first_step_s;
  };
  for (const Case& c : {Case{63.9, 27.73}, Case{71.7, 7.57}, Case{89.8, 16.96}, Case{56.4, 17.49},
                        Case{19.2, 2.67}}) {
    for (double dt : {c.t_end_s, 0.9 * c.t_end_s}) {
      SCOPED_TRACE("t_end " + std::to_string(c.t_end_s) + " s, dt " + std::to_string(dt) + " s");
      Scripted stepper({c.first_step_s, 1e9});
      Still dyn;
      Vector y = Vector::Zero(1);
      TimeRecorder rec;
      const RunResult run = integrate(stepper, dyn, y, 0.0, c.t_end_s, dt, &rec);
      ASSERT_EQ(rec.times.size(), 2u);
      EXPECT_EQ(run.steps, 2);
      EXPECT_EQ(rec.times.front(), c.first_step_s);
      EXPECT_EQ(rec.times.back(), c.t_end_s) << "off by " << rec.times.back() - c.t_end_s << " s";
      EXPECT_EQ(run.t_s, c.t_end_s) << "off by " << run.t_s - c.t_end_s << " s";
    }
  }
}

}  // namespace
}  // namespace qusi::integrators
