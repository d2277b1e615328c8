#include "contact/bond.hpp"

#include <algorithm>
#include <cmath>

#include "contact/stiffness.hpp"

namespace qusi::contact {

BondSpec make_bond_spec(const BondSide& s1, const BondSide& s2, double width_m,
                        double viscosity_N_s_m3, BondNormal normal, BondCouple couple) noexcept {
  BondSpec spec;
  spec.width_m = width_m;
  spec.k_normal_N_m2 = series_stiffness(s1.youngs_modulus_Pa, s1.thickness_m, s1.lever_m,
                                        s2.youngs_modulus_Pa, s2.thickness_m, s2.lever_m);  // eq 9
  spec.k_shear_N_m2 = series_stiffness(s1.shear_modulus_Pa, s1.thickness_m, s1.lever_m,
                                       s2.shear_modulus_Pa, s2.thickness_m, s2.lever_m);  // eq 10
  spec.thickness_m = std::min(s1.thickness_m, s2.thickness_m);
  spec.viscosity_N_s_m3 = viscosity_N_s_m3;
  spec.normal = normal;
  spec.couple = couple;
  return spec;
}

BondResult bond_force(const BondSpec& spec, const BondGeometry& g, double durability) noexcept {
  BondResult r;
  const Body& b1 = g.body1;
  const Body& b2 = g.body2;
  const double w = spec.width_m;

  // Normal direction and the lever that turns it (for the orientation terms of the gradient).
  Vec2 n;
  Vec2 centre_line = Vec2::Zero();
  if (spec.normal == BondNormal::joint_centric) {
    const Vec2 t = g.b1 - g.a1;
    n = Vec2(t.y(), -t.x()) / t.norm();  // outward normal of element 1's side
  } else {
    centre_line = b2.centroid_m - b1.centroid_m;
    n = centre_line / centre_line.norm();
  }
  const Vec2 s = perp(n);
  r.normal = n;
  r.midpoint_m = 0.5 * (g.a1 + g.b1);

  // W_b = ½ Σ_{c,c'} M_cc' Δ_cᵀ K Δ_c' with the corner coupling matrix M (eq 28: times D_b):
  //   distributed:    M = (w_b D_b / 6) [[2, 1], [1, 2]]  (∫ of the linear Δ(s) along the side)
  //   corner springs: M = (w_b D_b / 2) [[1, 0], [0, 1]]
  // Both rows of M sum to w_b D_b / 2, so the force on the contact is eq 13 either way.
  const double scale = w * durability;
  const bool distributed = spec.couple == BondCouple::distributed;
  const double m_self = distributed ? scale / 3.0 : 0.5 * scale;
  const double m_other = distributed ? scale / 6.0 : 0.0;

  const Vec2 x1[2] = {g.a1, g.b1};                   // element 1's corner vertices
  const Vec2 x2[2] = {g.b2, g.a2};                   // element 2's paired vertices
  const Vec2 d[2] = {x2[0] - x1[0], x2[1] - x1[1]};  // Δ_c
  double dn[2], ds[2];
  for (int c = 0; c < 2; ++c) {
    dn[c] = d[c].dot(n);  // δ_n (positive = opening)
    ds[c] = d[c].dot(s);  // δ_s
  }
  Vec2 f_sum = Vec2::Zero();
  double dW_dphi = 0.0;  // derivative of W_b with respect to the normal's angle
  for (int c = 0; c < 2; ++c) {
    const int o = 1 - c;
    // ∂W/∂Δ_c: the pull on element 1's corner c.
    const double fn = spec.k_normal_N_m2 * (m_self * dn[c] + m_other * dn[o]);
    const double fs = spec.k_shear_N_m2 * (m_self * ds[c] + m_other * ds[o]);
    const Vec2 f = fn * n + fs * s;
    r.elastic.add_pair(f, x1[c], x2[c], b1, b2);
    f_sum += f;
    r.energy_J += 0.5 * (fn * dn[c] + fs * ds[c]);  // W = ½ Σ_c Δ_c · ∂W/∂Δ_c
    r.normal_energy_J += 0.5 * fn * dn[c];
    // dK/dφ = JK − KJ and M symmetric give dW/dφ = −Σ_c (JΔ_c) · ∂W/∂Δ_c.
    dW_dphi -= perp(d[c]).dot(f);
  }
  if (spec.normal == BondNormal::joint_centric) {
    // φ turns with element 1: generalised torque −∂W/∂θ1 gains −dW/dφ.
    r.elastic.torque1_N_m -= dW_dphi;
  } else {
    // φ = angle of (c2 − c1): ∂φ/∂c2 = perp(c2 − c1)/|c2 − c1|² = −∂φ/∂c1.
    const Vec2 dphi_dc2 = perp(centre_line) / centre_line.squaredNorm();
    r.elastic.force2_N -= dW_dphi * dphi_dc2;
    r.elastic.force1_N += dW_dphi * dphi_dc2;
  }

  // eq 15-16 from the eq 13 force on the contact (compressive positive).
  const double area = w * spec.thickness_m;
  r.normal_force_N = -f_sum.dot(n);
  r.sigma_n_Pa = r.normal_force_N / area;
  r.sigma_s_Pa = -f_sum.dot(s) / area;

  // eq 14: η w_b² (v2 − v1), shared between the corners and evaluated at each corner pair's
  // midpoint, so that it damps relative rotation too, vanishes for a rigid motion of the pair,
  // and (acting at one point on both elements) conserves angular momentum.
  if (spec.viscosity_N_s_m3 > 0.0) {
    const double c_half = 0.5 * spec.viscosity_N_s_m3 * w * w;
    for (int c = 0; c < 2; ++c) {
      const Vec2 m = 0.5 * (x1[c] + x2[c]);
      const Vec2 dv = b2.point_velocity(m) - b1.point_velocity(m);
      r.viscous.add_pair(c_half * dv, m, m, b1, b2);
      r.viscous_power_W += c_half * dv.squaredNorm();
    }
  }
  return r;
}

}  // namespace qusi::contact
