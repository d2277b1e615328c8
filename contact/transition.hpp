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
//
// D_c ≤ 1 (default, docs/equations.md "Ambiguities"). The solution has D_c > 1 whenever the
// collision spring k* g²/s̄ is softer than α²/β times the bond's: D_c = 2 for α = 1, β = 0.5 and
// matched stiffnesses (4 with eq34-literal), a failed contact stiffer than the intact bond, which
// also raises the eq 36 crushing threshold σ_c D_c above the intact σ_c. With D_c capped at 1 the
// force and the energy can no longer both be matched: in terms of e = A_i − A_o, force ∝ D_c e and
// energy ∝ D_c e², and with e_f = α F⊥_b s̄/(k* g) (the excess for force α F⊥_b at D_c = 1) and
// e_s the excess above (the D_c = e_f/e_s solution), the contact keeps
//   - force α F⊥_b and the largest energy ≤ β W⊥_b: e = min(e_s, A_i), D_c = e_f/e, when that
//     D_c ≤ 1 (the uncapped result);
//   - otherwise D_c = 1 and e = min(√(e_f e_s), A_i): energy β W⊥_b (or less at the A_o clamp)
//     and the largest force that allows, α F⊥_b √(e_s/e_f) < α F⊥_b.
// That is the largest force with D_c ≤ 1, A_o ≥ 0 and energy ≤ β W⊥_b: the energy bound (the
// booked transition loss W_b − W^c ≥ 0) comes first, the force as close to α F⊥_b as it allows.
// `uncapped` keeps the plain solution, D_c > 1 and all.
#pragma once

#include <cstdint>

#include "contact/collision.hpp"

namespace qusi::contact {

enum class TransitionRule : std::uint8_t {
  solve_32_33,   ///< the solution of eq 32-33 with the A_o ≥ 0 clamp (default)
  eq34_literal,  ///< eq 34-35 as printed (with the same clamp)
};

/// Whether the post-transition D_c may exceed 1.
enum class TransitionDurability : std::uint8_t {
  capped,    ///< D_c ≤ 1; the force gives way first when both cannot be matched (default)
  uncapped,  ///< D_c as eq 35 gives it, possibly > 1
};

struct TransitionParams {
  double alpha = 1.0;  ///< α: post/pre-failure normal force ratio
  double beta = 1.0;   ///< β: post/pre-failure elastic energy ratio
  TransitionRule rule = TransitionRule::solve_32_33;
  TransitionDurability durability = TransitionDurability::capped;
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
  bool capped = false;          ///< D_c was capped at 1: force below α F⊥_b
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
