// Bonds (joints) between elements that share a side (Sect. 2.3, eq 6-16).
//
// Corner c1 pairs element 1's vertex a1 with element 2's vertex b2, corner c2 pairs b1 with a2
// (counter-clockwise polygons run a shared side in opposite directions). Δ_c is the displacement
// of element 2's corner vertex from element 1's, K = k_n n̂n̂ᵀ + k_s ŝŝᵀ.
//
// Default (`distributed`, DESIGN.md item 3, eq 12-13): the force per unit length is the linear
// spring D_b K Δ(s) with Δ(s) interpolating the two corners along the joint, so the stored energy
// is the integral over the side,
//     W_b = ½ w_b D_b [k_n (δ̄_n² + Δδ_n²/12) + k_s (δ̄_s² + Δδ_s²/12)]
//         = (w_b D_b / 6) Σ_{n,s} k (δ_1² + δ_1 δ_2 + δ_2²),
// (δ̄ the corners' mean displacement component, Δδ their difference). Its corner forces are
// (w_b D_b / 6) K (2Δ_c + Δ_other); their sum is eq 13 (k* w_b Δ̄), their difference the text's
// force couple from Δ_c1 − Δ_c2, of rotational stiffness k w_b³/12 about the bond midpoint.
// Variant `corner-springs`: each corner carries (w_b/2) D_b K Δ_c, energy
// Σ_c ½ (w_b/2) D_b (k_n δ_n,c² + k_s δ_s,c²): the same eq 13 sum force, a couple three times
// stiffer (k w_b³/4). Either way a relative rotation costs energy (no zero-energy hinge).
//
// The bond force is the exact gradient of the stored energy, including the O(Δ²/d) terms from
// the normal's dependence on the configuration (the normal turns with element 1 in the
// joint-centric orientation, with the centroid line in the element-centric one). Eq 13 is its
// leading term; the extra terms make the bond conserve energy exactly.
#pragma once

#include <cstdint>

#include "contact/body.hpp"

namespace qusi::contact {

/// Orientation of the bond normal n̂ (Sect. 2.3, after eq 13).
enum class BondNormal : std::uint8_t {
  joint_centric,    ///< n̂ perpendicular to element 1's side (traditional)
  element_centric,  ///< n̂ along the line from element 1's centroid to element 2's
};

/// How the bond's elastic force is spread along the joint (DESIGN.md item 3, eq 12-13).
enum class BondCouple : std::uint8_t {
  distributed,     ///< linear spring along the side, couple stiffness k w_b³/12 (default)
  corner_springs,  ///< two springs of k w_b/2 at the corners, couple stiffness k w_b³/4
};

/// Fixed properties of a bond, set when it is created.
struct BondSpec {
  double width_m = 0.0;           ///< w_b: length of the shared side
  double k_normal_N_m2 = 0.0;     ///< k*_n, eq 9 (per unit length of side)
  double k_shear_N_m2 = 0.0;      ///< k*_s, eq 10
  double thickness_m = 0.0;       ///< h in eq 15-16: the thinner element's thickness
  double viscosity_N_s_m3 = 0.0;  ///< η, eq 14
  BondNormal normal = BondNormal::joint_centric;
  BondCouple couple = BondCouple::distributed;
};

/// One side of a bond as the material sees it, for eq 9-10.
struct BondSide {
  double youngs_modulus_Pa;
  double shear_modulus_Pa;
  double thickness_m;
  double lever_m;  ///< d: distance from the element's centroid to the midpoint of the bonded side
};

/// eq 8-10: the spec of a bond between two sides of width w_b.
BondSpec make_bond_spec(const BondSide& s1, const BondSide& s2, double width_m,
                        double viscosity_N_s_m3, BondNormal normal,
                        BondCouple couple = BondCouple::distributed) noexcept;

/// Current geometry in element 1's plane. Element 1's side runs a1 -> b1 (counter-clockwise);
/// element 2's paired side runs a2 -> b2, with a2 paired to b1 and b2 paired to a1.
struct BondGeometry {
  Vec2 a1, b1, a2, b2;
  Body body1, body2;
};

struct BondResult {
  PairWrench elastic;              ///< −∇W_b (eq 13, its couple, the orientation terms)
  PairWrench viscous;              ///< eq 14, per corner at the corner vertices
  Vec2 normal = Vec2::Zero();      ///< n̂, unit, pointing from element 1 towards element 2
  Vec2 midpoint_m = Vec2::Zero();  ///< midpoint of element 1's side (eq 2's application point)
  double sigma_n_Pa = 0.0;         ///< eq 15, compressive positive
  double sigma_s_Pa = 0.0;         ///< eq 16
  double normal_force_N = 0.0;     ///< F⊥_b = −F_elas,1 · n̂ (compressive positive), eq 32
  double energy_J = 0.0;           ///< W_b
  double normal_energy_J = 0.0;    ///< W⊥_b: the k_n part of W_b, eq 33
  double viscous_power_W = 0.0;    ///< power dissipated by eq 14, ≥ 0
};

/// Evaluate a bond of durability D_b (eq 28 scales both stiffnesses by D_b).
BondResult bond_force(const BondSpec& spec, const BondGeometry& g, double durability) noexcept;

}  // namespace qusi::contact
