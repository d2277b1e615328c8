// The model text's own scheme (eq 44-46): Ω first, with forward-Euler forces and an
// Adams-Bashforth-2 Coriolis term, then q with the new Ω by an Euler step, then renormalise.
// Updating Ω before q makes it a symplectic-Euler scheme; the Coriolis AB2 start-up is forward
// Euler, and after a topology change the Coriolis history restarts the same way.
#pragma once

#include "integrators/stepper.hpp"

namespace qusi::integrators {

class TextEuler final : public Stepper {
 public:
  std::string_view name() const noexcept override { return "text-euler"; }
  const StepperTraits& traits() const noexcept override;
  StepResult step(Dynamics& dynamics, Vector& y, double t, double dt) override;
  void reset() override { has_history_ = false; }
  std::vector<double> save_state() const override;
  void restore_state(std::span<const double> state) override;
  bool restored_state_fits(Eigen::Index state_size) const override;

 private:
  Vector f_main_, f_coriolis_, f_coriolis_prev_;
  bool has_history_ = false;
};

}  // namespace qusi::integrators
