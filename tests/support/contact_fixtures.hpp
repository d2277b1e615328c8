// Shared fixtures for contact-law tests: rigid poses in the plane, placed polygons, bonded pairs
// and RapidCheck generators for them. Poses are (centroid, rotation angle); local outlines have
// their area centroid at the origin.
#pragma once

#include <gtest/gtest.h>
#include <rapidcheck.h>

#include <cmath>
#include <vector>

#include "contact/bond.hpp"
#include "contact/collision.hpp"
#include "core/geom/polygon.hpp"

namespace qusi::testing {

using geom::Vec2;
using Outline = std::vector<Vec2>;

struct Pose {
  Vec2 c = Vec2::Zero();
  double theta = 0.0;
};

inline Vec2 rotate(const Vec2& v, double a) {
  const double ca = std::cos(a), sa = std::sin(a);
  return {ca * v.x() - sa * v.y(), sa * v.x() + ca * v.y()};
}

inline Vec2 place_point(const Vec2& local, const Pose& p) {
  return p.c + rotate(local, p.theta);
}

inline Outline place(const Outline& local, const Pose& p) {
  Outline out;
  out.reserve(local.size());
  for (const Vec2& v : local) out.push_back(place_point(v, p));
  return out;
}

/// Shift an outline so that its area centroid is at the origin.
inline Outline centred(Outline poly) {
  const Vec2 c = geom::area_moments(poly).centroid_m;
  for (Vec2& v : poly) v -= c;
  return poly;
}

/// Regular n-gon with circumradius r, one vertex at angle phase.
inline Outline regular_polygon(int n, double r, double phase = 0.0) {
  Outline out;
  for (int k = 0; k < n; ++k) {
    const double a = phase + 2.0 * geom::kPi * k / n;
    out.push_back({r * std::cos(a), r * std::sin(a)});
  }
  return out;
}

inline contact::Body body_at(const Pose& p, double mass, double inertia,
                             const Vec2& v = Vec2::Zero(), double spin = 0.0) {
  contact::Body b;
  b.centroid_m = p.c;
  b.velocity_m_s = v;
  b.spin_rad_s = spin;
  b.inv_mass_per_kg = mass > 0.0 ? 1.0 / mass : 0.0;
  b.inv_inertia_per_kg_m2 = inertia > 0.0 ? 1.0 / inertia : 0.0;
  return b;
}

/// Random strictly convex polygon with 3..max_n vertices: points on an ellipse at sorted random
/// angles (any such set is in convex position), centred at its centroid. `scale` is the
/// semi-major axis in metres.
inline rc::Gen<Outline> gen_convex(double scale, int max_n = 8) {
  return rc::gen::exec([=] {
    const int n = *rc::gen::inRange(3, max_n + 1);
    const double aspect = *rc::gen::inRange(40, 101) / 100.0;  // semi-minor / semi-major
    const double tilt = *rc::gen::inRange(0, 6283) / 1000.0;
    // Angles on a grid of 2n slots with jitter: keeps sides from becoming arbitrarily short
    // (near-duplicate vertices are a separate, degenerate case tested on its own).
    std::vector<double> angles;
    const double slot = 2.0 * geom::kPi / n;
    for (int k = 0; k < n; ++k) {
      const double jitter = *rc::gen::inRange(-30, 31) / 100.0;
      angles.push_back((k + jitter) * slot);
    }
    Outline poly;
    for (double a : angles) {
      poly.push_back(rotate({scale * std::cos(a), scale * aspect * std::sin(a)}, tilt));
    }
    return centred(poly);
  });
}

/// A bonded pair: element 1's outline and side k, and element 2's outline built as the mirror
/// image of element 1 across that side, stretched normal to it and sheared along it (an affine map
/// that fixes the side line, so element 2 is convex and shares the side exactly). Both local
/// outlines are centred; `pose2` places element 2 so that the side matches with element 1 at the
/// identity pose.
struct BondedPair {
  Outline local1, local2;
  int side1 = 0;  ///< element 1's side k: vertex k -> k+1
  int side2 = 0;  ///< element 2's paired side l: vertex l -> l+1 (l pairs with k+1)
  Pose pose2;     ///< element 2's rest pose when element 1 is at the identity pose
};

inline BondedPair make_bonded_pair(const Outline& poly1, int side, double stretch, double shear) {
  BondedPair bp;
  bp.local1 = poly1;
  bp.side1 = side;
  const int n = static_cast<int>(poly1.size());
  const Vec2 a = poly1[side];
  const Vec2 b = poly1[(side + 1) % n];
  const Vec2 t = (b - a).normalized();
  const Vec2 nout(t.y(), -t.x());
  // Mirror with stretch/shear, reversing the order to stay counter-clockwise.
  Outline mirrored;
  for (int k = 0; k < n; ++k) {
    const Vec2 v = poly1[(side - k + 2 * n) % n];  // side+? walks backwards from a
    const Vec2 r = v - a;
    const double along = r.dot(t);
    const double inward = -r.dot(nout);  // ≥ 0 for element 1's vertices
    const Vec2 m = a + (along + shear * inward) * t + stretch * inward * nout;
    mirrored.push_back(m);
  }
  // mirrored[0] = a (paired with element 1's vertex `side`), mirrored[n-1] = b. Rotate so that
  // element 2's side l runs from b (index l) to a (index l+1): l = n - 1.
  const Vec2 c2 = geom::area_moments(mirrored).centroid_m;
  bp.local2.clear();
  for (const Vec2& v : mirrored) bp.local2.push_back(v - c2);
  bp.side2 = n - 1;
  bp.pose2 = {c2, 0.0};
  return bp;
}

/// Bond geometry for poses of the two elements.
inline contact::BondGeometry bond_geometry(const BondedPair& bp, const Pose& p1, const Pose& p2,
                                           const contact::Body& b1, const contact::Body& b2) {
  const int n1 = static_cast<int>(bp.local1.size());
  const int n2 = static_cast<int>(bp.local2.size());
  contact::BondGeometry g;
  g.a1 = place_point(bp.local1[bp.side1], p1);
  g.b1 = place_point(bp.local1[(bp.side1 + 1) % n1], p1);
  g.a2 = place_point(bp.local2[bp.side2], p2);
  g.b2 = place_point(bp.local2[(bp.side2 + 1) % n2], p2);
  g.body1 = b1;
  g.body2 = b2;
  return g;
}

/// Compose a small pose change (rotation about the pose's own centroid, then translation).
inline Pose perturbed(const Pose& p, const Vec2& dc, double dtheta) {
  return {p.c + dc, p.theta + dtheta};
}

}  // namespace qusi::testing
