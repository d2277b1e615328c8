#include "contact/transition.hpp"

#include <algorithm>
#include <cmath>

namespace qusi::contact {

TransitionResult bond_to_collision(const TransitionInput& in, const TransitionParams& p) noexcept {
  TransitionResult r;
  const double f = in.bond_normal_force_N;
  const double g = in.normal_chord_m;
  const double a = in.overlap_area_m2;
  if (!(f > 0.0) || !(g > 0.0) || !(a > 0.0) || !(p.alpha > 0.0) || !(p.beta >= 0.0)) {
    r.state.durability = 1.0;
    r.state.overlap_offset_m2 = std::max(a, 0.0);
    return r;
  }
  r.matched = true;
  const double factor = p.rule == TransitionRule::solve_32_33 ? 2.0 : 1.0;
  const double e_s = factor * g * p.beta * in.bond_normal_energy_J / (p.alpha * f);  // eq 34
  const double e_f = p.alpha * f * in.mean_side_m / (in.k_N_m2 * g);  // force α F⊥_b at D_c = 1
  double excess = e_s;                                                // A_i − A_o
  if (excess > a) {
    excess = a;  // A_o ≥ 0 (Sect. 3.3)
    r.clamped = true;
  }
  if (!(excess > 0.0)) {
    // β W⊥_b = 0: no stored energy may survive; the force cannot be matched either.
    r.matched = false;
    r.state.durability = 1.0;
    r.state.overlap_offset_m2 = a;
    return r;
  }
  r.state.durability = p.alpha * f * in.mean_side_m / (in.k_N_m2 * g * excess);  // eq 35
  if (p.durability == TransitionDurability::capped && r.state.durability > 1.0) {
    // D_c ≤ 1: keep the energy bound, give up force (transition.hpp).
    r.capped = true;
    r.state.durability = 1.0;
    excess = std::sqrt(e_f * e_s);
    r.clamped = excess > a;
    if (r.clamped) excess = a;
  }
  r.state.overlap_offset_m2 = r.clamped ? 0.0 : a - excess;                         // eq 34
  r.normal_force_N = r.state.durability * in.k_N_m2 * excess * g / in.mean_side_m;  // eq 30 · n_n
  r.energy_J = r.state.durability * in.k_N_m2 * excess * excess / (2.0 * in.mean_side_m);  // eq 31
  return r;
}

WeakeningStep advance_collision_durability(double durability, double sigma_n_Pa,
                                           double compressive_Pa, double tensile_Pa,
                                           double failure_rate_per_s, const WeakeningParams& p,
                                           double dt_s) noexcept {
  WeakeningStep out;
  out.durability = durability;
  if (!(sigma_n_Pa > compressive_Pa * durability)) return out;  // eq 36, first case
  if (durability <= p.residual_threshold) {
    out.reset_offset = true;  // residual strength only (Sect. 3.4)
    return out;
  }
  out.rate_per_s = -p.gamma * failure_rate_per_s * std::abs(tensile_Pa) / compressive_Pa;
  out.durability = std::max(durability + out.rate_per_s * dt_s, p.residual_threshold);
  return out;
}

}  // namespace qusi::contact
