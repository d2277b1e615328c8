// Collisions (Sect. 2.4 and 3.1-3.3; eq 19-26, 30-31).
//
// Elastic part: the potential W = D_c k* (A_i − A_o)² / (2 s̄) (eq 31; with D_c = 1, A_o = 0 it is
// γ k* A_i²/2 with γ = 1/s̄, eq 25-26) for A_i > A_o, zero otherwise. The force is its exact
// gradient. Moving element 2 changes the overlap only through its boundary inside element 1, so
// ∂A_i/∂x₂ = Σ_chords (outward normal × chord length) and ∂A_i/∂θ₂ is the same chords' moment
// about c₂: each chord carries γ k* D_c (A_i − A_o) b_w n̂ (eq 19/30 for that chord), applied at its
// midpoint, and element 1 gets the opposite force at the same point. With two crossings this is
// eq 19 exactly; with more (DESIGN.md item 5) it sums every chord. b_w reported below is the
// length of the summed chord vector |∂A_i/∂x₂|.
//
// Stiffness k*: eq 9 with each element's lever d taken as its mean apothem 2A/P (for a regular
// polygon, the centroid-to-side distance that eq 6 uses), so that a collision between the faces
// of two regular polygons has exactly the stiffness of the bond they would form (Sect. 3.1).
//
// Dissipative parts, both at one contact point (the force-weighted mean of the chord midpoints):
//  - Coulomb friction along the contact tangent, |F| = min(λ|F_elas|, m_eff |v_t| / τ) (eq 20-22);
//  - normal viscous damping, |F| = min(ν|F_elas|, m_eff |v_n| / τ) (eq 23, "limited in the same
//    way as F_fric").
// τ is the cap time, the step length: the cap stops the force from reversing the relative
// velocity within a step (eq 21). Eq 21 uses min(m1, m2) as the mass; with equal masses that
// stops the relative sliding twice over and reverses it, so the default is the pair's effective
// mass at the contact point (translation and rotation of both), and `eq21-min-mass` keeps the
// text's form for comparison.
#pragma once

#include <cstdint>

#include "contact/body.hpp"
#include "core/geom/intersection.hpp"

namespace qusi::contact {

enum class FrictionCap : std::uint8_t {
  effective_mass,  ///< m_eff of the pair at the contact point along the force direction
  eq21_min_mass,   ///< min(m1, m2) as printed in eq 21
};

/// Shape of the dissipative contact forces (friction eq 20-22, normal damping eq 23) as a function
/// of the relative velocity v along their direction, with f_max = λ|F_elas| (or ν|F_elas|) and the
/// linear rate m_eff/τ below the limit:
enum class FrictionLaw : std::uint8_t {
  /// f_max tanh(m_eff v / (f_max τ)): smooth in v, so the right-hand side is smooth and
  /// higher-order steppers keep their order; slope m_eff/τ at v = 0 (a dashpot of relaxation time
  /// τ while sticking), Coulomb's f_max when sliding faster than the regularisation velocity
  /// v_r = f_max τ / m_eff.
  regularised,
  /// min(f_max, m_eff |v| / τ) sign v, eq 21-22 as printed: the same slope and limit with a kink
  /// at v_r, where higher-order steppers drop to first order.
  eq21_cap,
};

struct CollisionSpec {
  double k_N_m2 = 0.0;                ///< k*_e: eq 9 with mean-apothem levers
  double mean_side_m = 0.0;           ///< s̄, eq 26; γ = 1/s̄ (eq 25)
  double thickness_m = 0.0;           ///< contact face thickness (the thinner element) for σ_n
  double friction_coefficient = 0.0;  ///< λ, eq 20
  double viscous_coefficient = 0.0;   ///< ν, eq 23
  double cap_time_s = 0.0;            ///< τ of the eq 21 cap (the step length)
  FrictionCap cap = FrictionCap::effective_mass;
  FrictionLaw law = FrictionLaw::regularised;
  double mass1_kg = 0.0;  ///< used only by eq21_min_mass (∞ for immovable: pass a huge value)
  double mass2_kg = 0.0;
};

/// One side of a collision as the material sees it.
struct CollisionSide {
  double youngs_modulus_Pa;
  double thickness_m;
  double mean_apothem_m;  ///< 2A/P of the element
  double mean_side_m;     ///< mean side length of the element (eq 26)
};

/// k* (eq 9 with apothem levers) and s̄ (eq 26) for a pair; dissipative fields left at zero.
CollisionSpec make_collision_spec(const CollisionSide& s1, const CollisionSide& s2) noexcept;

/// Contact memory: the durability D_c and overlap adjustment A_o of eq 30-31 (Sect. 3.3-3.4).
struct CollisionState {
  double durability = 1.0;         ///< D_c
  double overlap_offset_m2 = 0.0;  ///< A_o ≥ 0
};

struct CollisionInput {
  geom::PolygonView poly1;  ///< element 1's outline in element 1's plane
  geom::PolygonView poly2;  ///< element 2's outline in the same plane
  Body body1, body2;
};

struct CollisionResult {
  bool overlap = false;    ///< the interiors overlap (A_i > 0)
  bool contained = false;  ///< one outline lies entirely inside the other: no chord, no force
  int n_chords = 0;
  double area_m2 = 0.0;               ///< A_i
  double chord_length_m = 0.0;        ///< b_w = |∂A_i/∂x₂|
  Vec2 area_gradient = Vec2::Zero();  ///< ∂A_i/∂x₂ (points from element 2 into element 1)
  Vec2 normal = Vec2::Zero();         ///< unit contact normal from element 1 towards element 2
  Vec2 contact_point_m = Vec2::Zero();
  PairWrench elastic;             ///< eq 19 / 30, the gradient of eq 31
  PairWrench friction;            ///< eq 20-22
  PairWrench viscous;             ///< eq 23
  double normal_force_N = 0.0;    ///< |F_elas| (compressive, ≥ 0)
  double sigma_n_Pa = 0.0;        ///< |F_elas| / (b_w h), compressive positive (for eq 36)
  double energy_J = 0.0;          ///< W^c, eq 31
  double friction_power_W = 0.0;  ///< dissipated, ≥ 0
  double viscous_power_W = 0.0;   ///< dissipated, ≥ 0
};

/// Evaluate a collision contact. The intersection is returned through `scratch` so callers that
/// need its polygon or crossings (reports, tests) can read it without recomputing.
CollisionResult collision_force(const CollisionSpec& spec, const CollisionState& state,
                                const CollisionInput& in, geom::Intersection& scratch) noexcept;

/// Elastic energy of eq 31 for an overlap area (no geometry): D_c k (A − A_o)² / (2 s̄), A > A_o.
double collision_energy(const CollisionSpec& spec, const CollisionState& state,
                        double area_m2) noexcept;

}  // namespace qusi::contact
