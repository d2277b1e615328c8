// The time loop: step, check the state, run the discrete part, reset multistep history after a
// topology change, report to an observer. Output, progress and restart live in the observer.
#pragma once

#include <cstdint>

#include "integrators/stepper.hpp"

namespace qusi::integrators {

class StepObserver {
 public:
  virtual ~StepObserver() = default;
  /// Called after every accepted step (after after_step). Return false to stop the run.
  virtual bool on_step(std::int64_t step, double t, const Vector& y,
                       const model::StepReport& report) = 0;
  /// Called when after_step finds a fault at the end of its work (containment): the step was
  /// taken, and y (and the contacts) are its state at `t`, step `step`, which the run keeps and
  /// a stop frame saves; then qusi::RunFault propagates. on_step is not called for it.
  virtual void on_fault_step(std::int64_t /*step*/, double /*t*/, const Vector& /*y*/) {}
};

struct RunResult {
  std::int64_t steps = 0;  ///< total accepted steps, counting from step0
  double t_s = 0.0;
  std::int64_t rhs_evaluations = 0;
  bool stopped_by_observer = false;
};

/// Integrate from (t0, y) to t_end with steps of dt (the last one shortened to land on t_end;
/// adaptive steppers take what they accept, at most dt and never beyond t_end, and the run ends
/// on t_end exactly; dt = t_end leaves their step to the tolerance). Fixed-step times are t0 + n
/// dt, not accumulated sums, so a restart at step n reproduces them bit for bit. A state fault
/// (NaN, an element off the sphere) throws qusi::RunFault naming the element and step; y then
/// holds the last good state. A fault that after_step finds once its discrete part is done
/// (containment) counts the step: y holds that step's state, the observer hears of it through
/// on_fault_step, and the RunFault propagates.
RunResult integrate(Stepper& stepper, Dynamics& dynamics, Vector& y, double t0, double t_end,
                    double dt, StepObserver* observer = nullptr, std::int64_t step0 = 0,
                    double origin_t = 0.0);

}  // namespace qusi::integrators
