#include "integrators/explicit.hpp"
#include "integrators/stability.hpp"

#include <algorithm>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/geom/quaternion.hpp"
#include "core/model/errors.hpp"
#include "integrators/drift.hpp"

namespace qusi::integrators {

namespace {

using geom::Quat;
using geom::Vec3;

Quat quat_at(const Vector& y, int k) {
  Quat q;
  q.coeffs() = y.segment<4>(4 * k);
  return q;
}

// The velocity block: Ω of every body followed by the energy channels.
Eigen::Index velocity_offset(const model::StateLayout& l) {
  return l.omega_offset();
}
Eigen::Index velocity_size(const model::StateLayout& l) {
  return l.size() - l.omega_offset();
}

}  // namespace

// ---- forward Euler ----------------------------------------------------------------------------

const StepperTraits& ForwardEuler::traits() const noexcept {
  // Unstable on every undamped oscillation, |1 + i ω dt| > 1.
  static const StepperTraits t{.order = 1,
                               .elastic_energy_growth = &stability::forward_euler,
                               .inertial_energy_growth = &stability::forward_euler};
  return t;
}

StepResult ForwardEuler::step(Dynamics& dynamics, Vector& y, double t, double dt) {
  dynamics.rhs(t, y, f_);
  y += dt * f_;
  return {dt, 1};
}

// ---- symplectic Euler -------------------------------------------------------------------------

const StepperTraits& SymplecticEuler::traits() const noexcept {
  // Kick then drift, as text-euler: the post-step Ω belongs to the half step (synchronise).
  // Symplectic and stable below ω dt = 2 on an elastic oscillation; the kick takes Coriolis at
  // the old velocity, a forward-Euler rotation. With the exact gyroscopic drift (the default),
  // the drift is exact for constant body rates and for the free rigid body.
  static const StepperTraits t{.order = 1,
                               .symplectic = true,
                               .keeps_unit_quaternion = true,
                               .staggered_velocity = true,
                               .exact_flows = kConstantBodyRates | kFreeRigidBody,
                               .inertial_energy_growth = &stability::forward_euler,
                               .conservative_energy_order = 2};
  static const StepperTraits t_explicit = explicit_gyroscopic_traits(t);
  if (gyroscopic_ != GyroscopicStep::exact) return t_explicit;
  return t;
}

StepResult SymplecticEuler::step(Dynamics& dynamics, Vector& y, double t, double dt) {
  const model::StateLayout l = dynamics.layout();
  dynamics.rhs(t, y, f_,
               kick_groups(dynamics, gyroscopic_, model::kAllGroups & ~model::kKinematics));
  y.segment(velocity_offset(l), velocity_size(l)) +=
      dt * f_.segment(velocity_offset(l), velocity_size(l));
  drift(dynamics, gyroscopic_, y, dt, geom::Retraction::exponential);
  return {dt, 1};
}

// ---- Adams-Bashforth --------------------------------------------------------------------------

AdamsBashforth::AdamsBashforth(int order) : order_(order) {
  if (order != 2 && order != 3) throw std::invalid_argument("Adams-Bashforth: order 2 or 3");
  name_ = order == 2 ? "ab2" : "ab3";
  // Start-up: order - 1 Runge-Kutta steps of `order` stages each, so (order - 1)^2 evaluations
  // beyond one per step (Heun: 1; Kutta's third-order: 2 x 2).
  traits_ = {order, true, false, false, false, 0, 1, (order - 1) * (order - 1)};
  // AB2's stability region touches the imaginary axis only at 0 (AB3's holds |ω dt| < 0.72).
  if (order == 2) {
    traits_.elastic_energy_growth = &stability::adams_bashforth2;
    traits_.inertial_energy_growth = &stability::adams_bashforth2;
  }
}

StepResult AdamsBashforth::step(Dynamics& dynamics, Vector& y, double t, double dt) {
  // A changed step length (the shortened last step, a new dt) invalidates the equal-spacing
  // history. A step that differs from the history's only by the rounding of t does not: the
  // driver's fixed steps are h_n = fl(t0 + (n+1) dt) - fl(t0 + n dt), each time rounded to half
  // an ulp (plus half an ulp for the product), so h_n = dt within ~2.5 ulp(t) and two such steps
  // within ~5 ulp(t); past t/dt ~ 4500 that exceeds any fixed relative tolerance of 1e-12. The
  // slack is 8 eps (|t| + |dt|) >= 8 ulp(t + dt). Using the equal-spacing coefficients on steps
  // that differ by a relative e = slack/dt changes the increment by ~(e/2) h (f_n - f_{n-1}) =
  // O(e h^2 f'), far below the rounding of the state itself (e <= 16 eps t/dt). h_ stays the
  // step length at the start of the history, so rounding differences cannot accumulate into a
  // real change.
  const double rounding_slack =
      8.0 * std::numeric_limits<double>::epsilon() * (std::abs(t) + std::abs(dt));
  if (!history_.empty() && std::abs(dt - h_) > rounding_slack) history_.clear();
  if (history_.empty()) h_ = dt;
  dynamics.rhs(t, y, f_);
  int evals = 1;
  if (static_cast<int>(history_.size()) < order_ - 1) {
    // Start-up with the Runge-Kutta method of the same order.
    const ButcherTableau& tab = builtin_tableau(order_ == 2 ? "heun" : "kutta3");
    std::vector<Vector> k(tab.b.size());
    k[0] = f_;
    for (std::size_t s = 1; s < tab.b.size(); ++s) {
      tmp_ = y;
      for (std::size_t j = 0; j < s; ++j) {
        if (tab.a[s][j] != 0.0) tmp_ += dt * tab.a[s][j] * k[j];
      }
      dynamics.rhs(t + tab.c[s] * dt, tmp_, k[s]);
      ++evals;
    }
    history_.push_back(f_);
    for (std::size_t s = 0; s < tab.b.size(); ++s) y += dt * tab.b[s] * k[s];
    return {dt, evals};
  }
  if (order_ == 2) {
    y += dt * (1.5 * f_ - 0.5 * history_[0]);
    history_[0] = f_;
  } else {
    y += dt * ((23.0 / 12.0) * f_ - (16.0 / 12.0) * history_[1] + (5.0 / 12.0) * history_[0]);
    history_[0] = std::move(history_[1]);
    history_[1] = f_;
  }
  return {dt, evals};
}

std::vector<double> AdamsBashforth::save_state() const {
  std::vector<double> s{static_cast<double>(history_.size()), h_};
  for (const Vector& f : history_) s.insert(s.end(), f.data(), f.data() + f.size());
  return s;
}

void AdamsBashforth::restore_state(std::span<const double> s) {
  if (s.size() < 2) throw std::invalid_argument(name_ + ": restart state too short");
  // [count, h, count vectors of equal length]: at most the two past derivatives AB3 keeps.
  if (!(s[0] == 0.0 || s[0] == 1.0 || s[0] == 2.0) || !std::isfinite(s[1]) || s[1] < 0.0) {
    throw std::invalid_argument(name_ + ": restart state starts with " + std::to_string(s[0]) +
                                ", " + std::to_string(s[1]) +
                                "; allowed: a history count 0 to 2 and a finite step >= 0");
  }
  const auto n = static_cast<std::size_t>(s[0]);
  if (n == 0 ? s.size() != 2 : (s.size() - 2) % n != 0 || s.size() == 2) {
    throw std::invalid_argument(name_ + ": restart state of " + std::to_string(s.size()) +
                                " values does not hold " + std::to_string(n) +
                                " history vectors of equal length");
  }
  h_ = s[1];
  history_.clear();
  if (n == 0) return;
  const std::size_t len = (s.size() - 2) / n;
  for (std::size_t k = 0; k < n; ++k) {
    history_.push_back(
        Eigen::Map<const Vector>(s.data() + 2 + k * len, static_cast<Eigen::Index>(len)));
  }
}

bool AdamsBashforth::restored_state_fits(Eigen::Index state_size) const {
  return std::all_of(history_.begin(), history_.end(),
                     [&](const Vector& f) { return f.size() == state_size; });
}

// ---- Butcher tableaus and explicit RK ---------------------------------------------------------

const ButcherTableau& builtin_tableau(std::string_view name) {
  static const ButcherTableau heun{"heun", 2, {{}, {1.0}}, {0.5, 0.5}, {0.0, 1.0}};
  static const ButcherTableau kutta3{
      "kutta3", 3, {{}, {0.5}, {-1.0, 2.0}}, {1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0}, {0.0, 0.5, 1.0}};
  static const ButcherTableau rk4{"rk4",
                                  4,
                                  {{}, {0.5}, {0.0, 0.5}, {0.0, 0.0, 1.0}},
                                  {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0},
                                  {0.0, 0.5, 0.5, 1.0}};
  if (name == "heun") return heun;
  if (name == "kutta3") return kutta3;
  if (name == "rk4") return rk4;
  throw InputError("unknown built-in Butcher tableau '" + std::string(name) +
                   "' (allowed: heun, kutta3, rk4)");
}

ExplicitRungeKutta::ExplicitRungeKutta(ButcherTableau tableau, Mode mode, std::string name)
    : tab_(std::move(tableau)), mode_(mode), name_(std::move(name)) {
  traits_ = {tab_.order, false, false, false, mode == Mode::lie};
  // RKMK moves q by the exponential of the chart coordinate, exact for constant body rates.
  if (mode == Mode::lie) traits_.exact_flows = kConstantBodyRates;
  // Two-stage second order (Heun): |R(i y)|² = 1 + y⁴/4 > 1 for every y.
  if (tab_.order == 2 && tab_.b.size() == 2) {
    traits_.elastic_energy_growth = &stability::heun;
    traits_.inertial_energy_growth = &stability::heun;
  }
}

StepResult ExplicitRungeKutta::step(Dynamics& dynamics, Vector& y, double t, double dt) {
  return mode_ == Mode::project ? step_project(dynamics, y, t, dt) : step_lie(dynamics, y, t, dt);
}

StepResult ExplicitRungeKutta::step_project(Dynamics& dynamics, Vector& y, double t, double h) {
  const std::size_t s = tab_.b.size();
  k_.resize(s);
  for (std::size_t i = 0; i < s; ++i) {
    stage_ = y;
    for (std::size_t j = 0; j < i; ++j) {
      if (tab_.a[i][j] != 0.0) stage_ += h * tab_.a[i][j] * k_[j];
    }
    dynamics.rhs(t + tab_.c[i] * h, stage_, k_[i]);
  }
  for (std::size_t i = 0; i < s; ++i) y += h * tab_.b[i] * k_[i];
  return {h, static_cast<int>(s)};
}

StepResult ExplicitRungeKutta::step_lie(Dynamics& dynamics, Vector& y, double t, double h) {
  // RKMK in the chart q = q_n ∘ exp(θ): the chart state z = (θ, Ω, channels) starts at (0, Ω_n,
  // a_n); k_i holds (J_r⁻¹(θ_i) Ω_i, Ω̇_i, power_i).
  const model::StateLayout l = dynamics.layout();
  const std::size_t s = tab_.b.size();
  const Eigen::Index nv = velocity_size(l);
  const Eigen::Index v0 = velocity_offset(l);
  k_.resize(s);
  Vector theta(3 * l.bodies), vel(nv), f;
  for (std::size_t i = 0; i < s; ++i) {
    theta.setZero();
    vel = y.segment(v0, nv);
    for (std::size_t j = 0; j < i; ++j) {
      if (tab_.a[i][j] == 0.0) continue;
      theta += h * tab_.a[i][j] * k_[j].head(3 * l.bodies);
      vel += h * tab_.a[i][j] * k_[j].tail(nv);
    }
    stage_ = y;
    for (int b = 0; b < l.bodies; ++b) {
      stage_.segment<4>(4 * b) = (quat_at(y, b) * geom::exp_map(theta.segment<3>(3 * b))).coeffs();
    }
    stage_.segment(v0, nv) = vel;
    dynamics.rhs(t + tab_.c[i] * h, stage_, f, model::kAllGroups & ~model::kKinematics);
    k_[i].resize(3 * l.bodies + nv);
    for (int b = 0; b < l.bodies; ++b) {
      k_[i].segment<3>(3 * b) =
          geom::right_jacobian_inverse(theta.segment<3>(3 * b)) * vel.segment<3>(3 * b);
    }
    k_[i].tail(nv) = f.segment(v0, nv);
  }
  theta.setZero();
  for (std::size_t i = 0; i < s; ++i) {
    theta += h * tab_.b[i] * k_[i].head(3 * l.bodies);
    y.segment(v0, nv) += h * tab_.b[i] * k_[i].tail(nv);
  }
  for (int b = 0; b < l.bodies; ++b) {
    // The one place an element moves: the exponential map of the step's chart coordinate.
    const Vec3 th = theta.segment<3>(3 * b);
    y.segment<4>(4 * b) =
        geom::move_element(quat_at(y, b), th, 1.0, geom::Retraction::exponential).coeffs();
  }
  return {h, static_cast<int>(s)};
}

// ---- Lie-group velocity Verlet ----------------------------------------------------------------

const StepperTraits& LieVerlet::traits() const noexcept {
  // Second order for position-dependent forces, first order in velocity-dependent ones. Kick,
  // drift, kick: already synchronised. Stable below ω dt = 2 on an elastic oscillation; its two
  // half kicks take Coriolis at the old velocity, each a forward-Euler rotation.
  static const StepperTraits t{.order = 1,
                               .symplectic = true,
                               .keeps_unit_quaternion = true,
                               .conservative_order = 2,
                               .exact_flows = kConstantBodyRates | kFreeRigidBody,
                               .inertial_energy_growth = &stability::two_half_euler};
  static const StepperTraits t_explicit = explicit_gyroscopic_traits(t);
  if (gyroscopic_ != GyroscopicStep::exact) return t_explicit;
  return t;
}

StepResult LieVerlet::step(Dynamics& dynamics, Vector& y, double t, double dt) {
  const model::StateLayout l = dynamics.layout();
  const Eigen::Index v0 = velocity_offset(l), nv = velocity_size(l);
  const std::uint32_t forces =
      kick_groups(dynamics, gyroscopic_, model::kAllGroups & ~model::kKinematics);
  dynamics.rhs(t, y, f_, forces);
  y.segment(v0, nv) += 0.5 * dt * f_.segment(v0, nv);  // kick
  drift(dynamics, gyroscopic_, y, dt, geom::Retraction::exponential);
  dynamics.rhs(t + dt, y, f_, forces);
  y.segment(v0, nv) += 0.5 * dt * f_.segment(v0, nv);  // kick
  return {dt, 2};
}

}  // namespace qusi::integrators
