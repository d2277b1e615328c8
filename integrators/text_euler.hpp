// The model text's own scheme (eq 44-46): Ω first, with forward-Euler forces and an
// Adams-Bashforth-2 Coriolis term, then q with the new Ω by an Euler step, then renormalise.
// Updating Ω before q makes it a symplectic-Euler scheme; the Coriolis AB2 start-up is forward
// Euler, and after a topology change the Coriolis history restarts the same way.
// With the rigid formulation and gyroscopic = "exact" (default) the gyroscopic term leaves the
// Euler forces and the q update becomes the exact torque-free flow of (q, Ω) (drift.hpp);
// "explicit" is eq 44-46 literally, with −Ω × JΩ among the forward-Euler forces.
// After a step the state holds (q^{n+1}, Ω^n): Ω^n, kicked at q^n and used to drift to q^{n+1},
// is the velocity of the half step n + ½, and synchronise() moves it to t_{n+1}.
#pragma once

#include "integrators/drift.hpp"
#include "integrators/stepper.hpp"

namespace qusi::integrators {

class TextEuler final : public Stepper {
 public:
  explicit TextEuler(GyroscopicStep gyroscopic = GyroscopicStep::exact) : gyroscopic_(gyroscopic) {}
  std::string_view name() const noexcept override { return "text-euler"; }
  const StepperTraits& traits() const noexcept override;
  StepResult step(Dynamics& dynamics, Vector& y, double t, double dt) override;
  int synchronise(Dynamics& dynamics, Vector& y, double t, double dt) const override;
  void reset() override { has_history_ = false; }
  std::vector<double> save_state() const override;
  void restore_state(std::span<const double> state) override;
  bool restored_state_fits(Eigen::Index state_size) const override;
  StepperOptions options() const override {
    return {{"gyroscopic", std::string(gyroscopic_step_name(gyroscopic_))}};
  }

 private:
  /// f_main_ is free between steps, so synchronise (const) evaluates its half kick into it.
  mutable Vector f_main_;
  Vector f_coriolis_, f_coriolis_prev_;
  bool has_history_ = false;
  GyroscopicStep gyroscopic_;
};

}  // namespace qusi::integrators
