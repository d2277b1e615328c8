// What a contact law sees of one element: its rigid-body state in the contact plane (element 1's
// tangent plane, Sect. 4.3). Immovable or prescribed-motion elements have zero inverse mass.
#pragma once

#include "core/geom/types.hpp"

namespace qusi::contact {

using geom::cross;
using geom::perp;
using geom::Vec2;

struct Body {
  Vec2 centroid_m = Vec2::Zero();
  Vec2 velocity_m_s = Vec2::Zero();    ///< centroid velocity in the plane
  double spin_rad_s = 0.0;             ///< angular velocity about the plane normal (ccw positive)
  double inv_mass_per_kg = 0.0;        ///< 1/m; 0 for an immovable element
  double inv_inertia_per_kg_m2 = 0.0;  ///< 1/I about the centroid; 0 for an immovable element

  /// Velocity of the material point at x: v + ω ẑ × (x − c). (Not v + ω·r: STYLE.md lists that
  /// as a known bug in peer codes; tests/unit/test_contact_kinematics.cpp pins it.)
  Vec2 point_velocity(const Vec2& x) const noexcept {
    return velocity_m_s + spin_rad_s * perp(x - centroid_m);
  }
};

/// Forces on the two elements of a pair, each torque about that element's own centroid (N, N m).
struct PairWrench {
  Vec2 force1_N = Vec2::Zero();
  double torque1_N_m = 0.0;
  Vec2 force2_N = Vec2::Zero();
  double torque2_N_m = 0.0;

  /// Add a force f on element 1 at point x, and −f on element 2 at point y.
  void add_pair(const Vec2& f, const Vec2& x, const Vec2& y, const Body& b1,
                const Body& b2) noexcept {
    force1_N += f;
    torque1_N_m += cross(x - b1.centroid_m, f);
    force2_N -= f;
    torque2_N_m -= cross(y - b2.centroid_m, f);
  }
  PairWrench& operator+=(const PairWrench& o) noexcept {
    force1_N += o.force1_N;
    torque1_N_m += o.torque1_N_m;
    force2_N += o.force2_N;
    torque2_N_m += o.torque2_N_m;
    return *this;
  }
  /// Power delivered to the two bodies, W (negative for a dissipative law).
  double power_W(const Body& b1, const Body& b2) const noexcept {
    return force1_N.dot(b1.velocity_m_s) + torque1_N_m * b1.spin_rad_s +
           force2_N.dot(b2.velocity_m_s) + torque2_N_m * b2.spin_rad_s;
  }
};

/// Effective mass of the pair for a relative motion along unit direction u at point x:
/// 1/m_eff = 1/m1 + 1/m2 + ((x−c1)×u)²/I1 + ((x−c2)×u)²/I2. Returns 0 when both are immovable.
inline double effective_mass_kg(const Body& b1, const Body& b2, const Vec2& x,
                                const Vec2& u) noexcept {
  const double r1 = cross(x - b1.centroid_m, u);
  const double r2 = cross(x - b2.centroid_m, u);
  const double inv = b1.inv_mass_per_kg + b2.inv_mass_per_kg + r1 * r1 * b1.inv_inertia_per_kg_m2 +
                     r2 * r2 * b2.inv_inertia_per_kg_m2;
  return inv > 0.0 ? 1.0 / inv : 0.0;
}

}  // namespace qusi::contact
