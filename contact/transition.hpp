// Bond -> collision transition (Sect. 3.3, eq 32-35) and post-failure weakening (Sect. 3.4, eq 36).
//
// At the moment a bond fails in compression the collision contact that replaces it gets an
// overlap adjustment A_o and durability D_c such that (DESIGN.md item 4)
//     post-failure normal force  F^c · n_n = α F⊥_b          (eq 32)
//     post-failure energy        W^c       = β W⊥_b          (eq 33)
// With F^c · n_n = (D_c k*/s̄)(A_i − A_o) g and W^c = D_c k* (A_i − A_o)²/(2 s̄) (eq 30-31), where
// g = −∂A_i/∂x₂ · n_n is the chord length seen along the bond normal (b_w for two crossings), the
// solution is
//     A_i − A_o = 2 g β W⊥_b / (α F⊥_b),     D_c = α F⊥_b s̄ / (k* g (A_i − A_o)).
// A_o < 0 would inflate the overlap (Sect. 3.3), so A_o is clamped to 0; then the force is still
// α F⊥_b exactly and the energy falls below β W⊥_b. The printed eq 34 lacks the factor 2 (it
// gives W^c = β W⊥_b / 2, check by substituting into eq 31): it is kept as `eq34-literal`.
#pragma once

#include <cstdint>

#include "contact/collision.hpp"

namespace qusi::contact {

enum class TransitionRule : std::uint8_t {
  solve_32_33,   ///< the solution of eq 32-33 with the A_o ≥ 0 clamp (default)
  eq34_literal,  ///< eq 34-35 as printed (with the same clamp)
};

struct TransitionParams {
  double alpha = 1.0;  ///< α: post/pre-failure normal force ratio
  double beta = 1.0;   ///< β: post/pre-failure elastic energy ratio
  TransitionRule rule = TransitionRule::solve_32_33;
};

struct TransitionInput {
  double bond_normal_force_N = 0.0;   ///< F⊥_b (compressive positive) at failure
  double bond_normal_energy_J = 0.0;  ///< W⊥_b at failure
  double overlap_area_m2 = 0.0;       ///< A_i of the collision geometry at failure
  double normal_chord_m = 0.0;        ///< g = −∂A_i/∂x₂ · n_n
  double k_N_m2 = 0.0;                ///< k*_e of the collision
  double mean_side_m = 0.0;           ///< s̄
};

struct TransitionResult {
  bool matched = false;         ///< eq 32 could be imposed (compressive bond force and an overlap)
  bool clamped = false;         ///< A_o was clamped to 0: energy below β W⊥_b
  CollisionState state;         ///< D_c and A_o for the new collision contact
  double normal_force_N = 0.0;  ///< the collision's F^c · n_n right after the transition
  double energy_J = 0.0;        ///< the collision's W^c right after the transition
};

/// eq 32-35. When no force can be matched (the bond normal force is not compressive, or there is
/// no overlap along the normal) the new contact starts force-free: A_o = A_i, D_c = 1 (the text's
/// "overlap collapses at failure").
TransitionResult bond_to_collision(const TransitionInput& in, const TransitionParams& p) noexcept;

struct WeakeningParams {
  double gamma = 1.0;               ///< Γ: f_rc = Γ f_r (eq 36)
  double residual_threshold = 0.1;  ///< D_t: below it only residual strength remains
};

struct WeakeningStep {
  double durability = 1.0;    ///< D_c after the step
  double rate_per_s = 0.0;    ///< eq 36 rate used (≤ 0)
  bool reset_offset = false;  ///< residual regime exceeded: set A_o = A_i (Sect. 3.4)
};

/// eq 36 over an accepted step (sign fixed as in eq 27, DESIGN.md item 2): D_c decreases at
/// Γ f_r |σ_t|/σ_c while σ_n > σ_c D_c, down to D_t; at or below D_t, D_c stays and every step in
/// which σ_n > σ_c D_c resets A_o to A_i.
WeakeningStep advance_collision_durability(double durability, double sigma_n_Pa,
                                           double compressive_Pa, double tensile_Pa,
                                           double failure_rate_per_s, const WeakeningParams& p,
                                           double dt_s) noexcept;

}  // namespace qusi::contact
