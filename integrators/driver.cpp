#include "integrators/driver.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "core/model/errors.hpp"

namespace qusi::integrators {

RunResult integrate(Stepper& stepper, Dynamics& dynamics, Vector& y, double t0, double t_end,
                    double dt, StepObserver* observer, std::int64_t step0, double origin_t) {
  RunResult result;
  result.steps = step0;
  result.t_s = t0;
  const bool adaptive = stepper.traits().adaptive;
  // A step shorter than this fraction of dt is rounding, not time left to integrate.
  constexpr double kTimeSlack = 1e-9;
  Vector last_good = y;
  double t = t0;
  while (t_end - t > kTimeSlack * dt) {
    // Fixed steps land on origin_t + n dt exactly; the last one is cut to reach t_end.
    double t_next = adaptive ? t_end : origin_t + static_cast<double>(result.steps + 1) * dt;
    if (t_next > t_end || t_end - t_next < kTimeSlack * dt) t_next = t_end;
    const double h = adaptive ? std::min(dt, t_end - t) : t_next - t;
    const StepResult sr = stepper.step(dynamics, y, t, h);
    result.rhs_evaluations += sr.rhs_evaluations;
    double t_new = adaptive ? t + sr.dt_taken_s : t_next;
    // An adaptive step that reaches t_end ends there exactly: t + (t_end − t) need not round back
    // to t_end (63.9 − 27.73 + 27.73 = 63.900000000000006), and what is left is rounding by the
    // loop's own measure.
    if (adaptive && t_end - t_new <= kTimeSlack * dt) t_new = t_end;
    const auto fail = [&](const std::string& what) {
      y = last_good;
      std::ostringstream msg;
      msg << what << " at step " << result.steps + 1 << " (t = " << t_new << " s)";
      throw RunFault(msg.str());
    };
    // NaNs are caught before the discrete part sees them; the unit-quaternion test runs after
    // after_step has projected q for the steppers that need it.
    if (!y.allFinite()) fail(dynamics.state_fault(y).value_or("a non-finite state"));
    model::StepReport report;
    try {
      report =
          dynamics.after_step(t_new, y, sr.dt_taken_s, !stepper.traits().keeps_unit_quaternion);
    } catch (const RunFault&) {
      // after_step throws only once its work is done, so the step's state is whole: keep it.
      ++result.steps;
      result.t_s = t_new;
      if (observer) observer->on_fault_step(result.steps, t_new, y);
      throw;
    }
    if (auto fault = dynamics.state_fault(y)) fail(*fault);
    if (report.topology_changed) stepper.reset();
    t = t_new;
    ++result.steps;
    result.t_s = t;
    last_good = y;
    if (observer && !observer->on_step(result.steps, t, y, report)) {
      result.stopped_by_observer = true;
      break;
    }
  }
  return result;
}

}  // namespace qusi::integrators
