// Explicit steppers written here: forward and symplectic Euler, Adams-Bashforth 2/3, explicit
// Runge-Kutta from a Butcher tableau in two flavours, and a Lie-group velocity Verlet.
//
// Quaternions. "Project" steppers integrate q in R⁴ (q̇ = ½ q ∘ Ω is linear in q) and let
// after_step renormalise: |q| drifts by the truncation error each step. "Lie" steppers move q only
// through the exponential map (core/geom/quaternion.hpp, move_element / exp_map), so |q| = 1 to
// rounding without any projection. The Lie RK steppers are Runge-Kutta-Munthe-Kaas (RKMK): each
// step works in the chart q = q_n ∘ exp(θ) around the step's start, where θ̇ = J_r⁻¹(θ) Ω is an
// ODE in R³, integrates (θ, Ω, channels) with the tableau from θ = 0, and maps back. With the
// exact J_r⁻¹ the tableau's order is kept.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "integrators/drift.hpp"
#include "integrators/stepper.hpp"

namespace qusi::integrators {

/// y_{n+1} = y_n + h f(y_n); q projected by after_step.
class ForwardEuler final : public Stepper {
 public:
  std::string_view name() const noexcept override { return "forward-euler"; }
  const StepperTraits& traits() const noexcept override;
  StepResult step(Dynamics& dynamics, Vector& y, double t, double dt) override;

 private:
  Vector f_;
};

/// Ω (and the channels) first with the forces at (q_n, Ω_n), then q_{n+1} = q_n ∘ exp(h Ω_{n+1});
/// with the exact gyroscopic step (drift.hpp) the kick leaves out −Ω × JΩ and the drift is the
/// exact torque-free flow of (q, Ω). Its velocities lag half a step: synchronise() is the half
/// kick that maps a post-step state to Störmer-Verlet's whole-step state (as text-euler's).
class SymplecticEuler final : public Stepper {
 public:
  explicit SymplecticEuler(GyroscopicStep gyroscopic = GyroscopicStep::exact)
      : gyroscopic_(gyroscopic) {}
  std::string_view name() const noexcept override { return "symplectic-euler"; }
  const StepperTraits& traits() const noexcept override;
  StepResult step(Dynamics& dynamics, Vector& y, double t, double dt) override;
  int synchronise(Dynamics& dynamics, Vector& y, double t, double dt) const override {
    return half_kick(dynamics, gyroscopic_, y, t, dt);
  }
  StepperOptions options() const override {
    return {{"gyroscopic", std::string(gyroscopic_step_name(gyroscopic_))}};
  }

 private:
  Vector f_;
  GyroscopicStep gyroscopic_;
};

/// Adams-Bashforth of order 2 or 3 on the whole state (q projected by after_step). Start-up and
/// restart after a topology change or a real change of step length (more than the rounding of
/// t: the shortened last step, a new dt) use the explicit Runge-Kutta method of the same order
/// (Heun, Kutta's third-order), so the order holds from the first step.
class AdamsBashforth final : public Stepper {
 public:
  explicit AdamsBashforth(int order);
  std::string_view name() const noexcept override { return name_; }
  const StepperTraits& traits() const noexcept override { return traits_; }
  StepResult step(Dynamics& dynamics, Vector& y, double t, double dt) override;
  void reset() override { history_.clear(); }
  std::vector<double> save_state() const override;
  void restore_state(std::span<const double> state) override;
  bool restored_state_fits(Eigen::Index state_size) const override;

 private:
  int order_;
  std::string name_;
  StepperTraits traits_;
  std::vector<Vector> history_;  ///< f at the previous steps, newest last
  double h_ = 0.0;               ///< step length at the start of the history
  Vector f_, tmp_;
};

/// An explicit Butcher tableau (lower-triangular a, weights b, nodes c).
struct ButcherTableau {
  std::string name;
  int order = 0;
  std::vector<std::vector<double>> a;
  std::vector<double> b, c;
};

/// The tableaus built in: "heun" (2), "kutta3" (3), "rk4" (classical, 4).
const ButcherTableau& builtin_tableau(std::string_view name);

class ExplicitRungeKutta final : public Stepper {
 public:
  enum class Mode { project, lie };
  ExplicitRungeKutta(ButcherTableau tableau, Mode mode, std::string name);
  std::string_view name() const noexcept override { return name_; }
  const StepperTraits& traits() const noexcept override { return traits_; }
  StepResult step(Dynamics& dynamics, Vector& y, double t, double dt) override;

 private:
  StepResult step_project(Dynamics& dynamics, Vector& y, double t, double h);
  StepResult step_lie(Dynamics& dynamics, Vector& y, double t, double h);
  ButcherTableau tab_;
  Mode mode_;
  std::string name_;
  StepperTraits traits_;
  std::vector<Vector> k_;
  Vector stage_;
};

/// Störmer-Verlet on the Lie group (kick-drift-kick): Ω_{n+½} = Ω_n + h/2 Ω̇(q_n, Ω_n),
/// q_{n+1} = q_n ∘ exp(h Ω_{n+½}), Ω_{n+1} = Ω_{n+½} + h/2 Ω̇(q_{n+1}, Ω_{n+½}). Second order and
/// symplectic for position-dependent forces; velocity-dependent terms (drag, damping) enter
/// explicitly at the half step, which keeps it explicit but makes those terms first order. The
/// gyroscopic term is carried by the drift, the exact torque-free flow (drift.hpp, default), or
/// with gyroscopic = "explicit" enters the kicks like drag (first order). Two evaluations per
/// step: the last one is not reused as the next step's first, because after_step may change the
/// right-hand side (damage) without a topology change. Kick-drift-kick ends each step with the
/// velocities (and the channels, kicked with the powers at both ends) at t_{n+1}: already
/// synchronised, so it keeps the default synchronise().
class LieVerlet final : public Stepper {
 public:
  explicit LieVerlet(GyroscopicStep gyroscopic = GyroscopicStep::exact) : gyroscopic_(gyroscopic) {}
  std::string_view name() const noexcept override { return "lie-verlet"; }
  const StepperTraits& traits() const noexcept override;
  StepResult step(Dynamics& dynamics, Vector& y, double t, double dt) override;
  StepperOptions options() const override {
    return {{"gyroscopic", std::string(gyroscopic_step_name(gyroscopic_))}};
  }

 private:
  Vector f_;
  GyroscopicStep gyroscopic_;
};

}  // namespace qusi::integrators
