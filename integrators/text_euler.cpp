#include "integrators/text_euler.hpp"
#include "integrators/stability.hpp"

#include <stdexcept>

#include "core/geom/quaternion.hpp"

namespace qusi::integrators {

const StepperTraits& TextEuler::traits() const noexcept {
  // Order 1 overall (Euler forces, AB2 only on Coriolis); symplectic for the elastic part
  // (Ω first, then q with the new Ω); |q| = 1 kept by its own eq 46 renormalisation.
  // Two evaluations a step (the Coriolis group apart); the AB2 start-up is forward Euler on the
  // Coriolis term, at no extra cost. Its velocities lag half a step (synchronise below).
  // Stable below ω dt = 2 on an elastic oscillation; Coriolis by AB2 grows as AB2 does. Its
  // drift (eq 45-46, normalise(q + dt/2 q∘Ω)) is not the exponential map, so it is exact only for
  // the free rigid body, through the exact gyroscopic drift.
  static const StepperTraits t{.order = 1,
                               .multistep = true,
                               .symplectic = true,
                               .keeps_unit_quaternion = true,
                               .steady_rhs_per_step = 2,
                               .startup_extra_rhs = 0,
                               .staggered_velocity = true,
                               .exact_flows = kFreeRigidBody,
                               .inertial_energy_growth = &stability::adams_bashforth2,
                               .conservative_energy_order = 2};
  static const StepperTraits t_explicit = explicit_gyroscopic_traits(t);
  return gyroscopic_ == GyroscopicStep::exact ? t : t_explicit;
}

// Write the step as K_h then D_h (kick Ω and the channels with the forces at q^n, then drift q
// with the new Ω). With K_{h/2} a half kick at fixed q, the Störmer-Verlet step is
// S = K_{h/2} D_h K_{h/2} = K_{h/2} (D_h K_h) K_{h/2}⁻¹: text-euler is Verlet seen through the
// change of variables u = K_{h/2}(y). So its states (q^{n+1}, Ω^n) map to Verlet's whole-step
// states, q^{n+1} with Ω_sync = Ω^n + h/2 Ω̇(t_{n+1}, q^{n+1}, Ω^n), by one half kick, and the
// channels with them (a_sync = a + h/2 · power): the energy of that state is the Verlet energy,
// which stays within O(h²) of its start on a conservative problem, where the raw (q^{n+1}, Ω^n)
// swings by O(h) (docs/integrators.md "Synchronised energy"). It is also the mean of Ω^n and
// the next step's Ω^{n+1}, without taking that step. Exact for position forces; the
// velocity-dependent groups (drag, damping, Coriolis) are taken at Ω^n rather than Ω(t_{n+1})
// and Coriolis by forward Euler rather than the next kick's AB2 (3/2 C^{n+1} − 1/2 C^n): both
// O(h²) in Ω_sync, so the map stays second-order consistent, and it needs no history.
// The lag is the run's h/2 even after a step of another length h' (the cut last step): with
// y_n = K_{−λ} u_n, the step D_{h'} K_{h'} y_n = D_{h'} K_{h'−λ} u_n leaves Ω behind Verlet's
// u_{n+1} by λ Ω̇ + O(h h'), so the half kick is always the run's h/2, which the caller passes.
int TextEuler::synchronise(Dynamics& dynamics, Vector& y, double t, double dt) const {
  return half_kick(dynamics, gyroscopic_, y, t, dt, f_main_);
}

StepResult TextEuler::step(Dynamics& dynamics, Vector& y, double t, double dt) {
  const model::StateLayout l = dynamics.layout();
  dynamics.rhs(t, y, f_main_,
               kick_groups(dynamics, gyroscopic_,
                           model::kAllGroups & ~model::kCoriolis & ~model::kKinematics));
  dynamics.rhs(t, y, f_coriolis_, model::kCoriolis);
  if (!has_history_) f_coriolis_prev_ = f_coriolis_;  // AB2 start-up: forward Euler
  // eq 44: Ω^{n} = Ω^{n-1} + Δt H, Coriolis by AB2 (3/2 now − 1/2 before); the energy channels
  // are integrated with the same forward-Euler forces.
  const int w0 = l.omega_offset();
  const int nw = l.size() - w0;
  y.segment(w0, nw) += dt * (f_main_.segment(w0, nw) + 1.5 * f_coriolis_.segment(w0, nw) -
                             0.5 * f_coriolis_prev_.segment(w0, nw));
  // eq 45-46 with the new Ω: q^{n+1} = normalise(q^n + Δt/2 q^n ∘ Ω^n); or, carrying the
  // gyroscopic term, the exact torque-free flow from (q^n, Ω^n).
  drift(dynamics, gyroscopic_, y, dt, geom::Retraction::euler_renormalise);
  std::swap(f_coriolis_prev_, f_coriolis_);
  has_history_ = true;
  return {dt, 2};
}

std::vector<double> TextEuler::save_state() const {
  std::vector<double> s;
  s.push_back(has_history_ ? 1.0 : 0.0);
  if (has_history_)
    s.insert(s.end(), f_coriolis_prev_.data(), f_coriolis_prev_.data() + f_coriolis_prev_.size());
  return s;
}

void TextEuler::restore_state(std::span<const double> s) {
  if (s.empty()) throw std::invalid_argument("text-euler: empty restart state");
  if (!(s[0] == 0.0 || s[0] == 1.0) || (s[0] == 0.0 && s.size() != 1) ||
      (s[0] == 1.0 && s.size() < 2)) {
    throw std::invalid_argument("text-euler: restart state of " + std::to_string(s.size()) +
                                " values starting with " + std::to_string(s[0]) +
                                "; allowed: 0 alone, or 1 and the Coriolis history");
  }
  has_history_ = s[0] != 0.0;
  if (has_history_) {
    f_coriolis_prev_ =
        Eigen::Map<const Vector>(s.data() + 1, static_cast<Eigen::Index>(s.size() - 1));
  }
}

bool TextEuler::restored_state_fits(Eigen::Index state_size) const {
  return !has_history_ || f_coriolis_prev_.size() == state_size;
}

}  // namespace qusi::integrators
