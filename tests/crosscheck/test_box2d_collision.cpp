// Cross-check of the collision geometry against Box2D 2.4.1's b2CollidePolygons (label
// crosscheck). Box2D's normal is the axis of least penetration; ours is the direction of the
// overlap-area gradient (the summed chord normals). They must agree in sign for every overlapping
// pair, and in angle for shallow face contacts, where both are the normal of the penetrated face.
// (Near a corner, or corner to corner, the two legitimately differ: the least-penetration axis is
// then another face than the one the boundary crosses.) Box2D's contact points must lie within
// the penetration depth of one of our chords.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>

#include "contact/collision.hpp"
#include "tests/support/contact_fixtures.hpp"
#include "verification/box2d_crosscheck.hpp"

namespace qusi::testing {
namespace {

double overlap_area(const Outline& a, const Outline& b) {
  geom::Intersection x;
  geom::intersect_convex(a, b, x);
  return x.area_m2;
}

double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

struct Placed {
  Outline w1, w2;
  double depth = 0.0;  // m, along the approach direction
};

// Element 2 approaches element 1 along a random direction until the outlines first touch
// (bisection on the overlap area), then moves in by `depth_fraction` of element 1's size.
rc::Gen<Placed> gen_placed(double min_frac, double max_frac) {
  return rc::gen::exec([=] {
    const Outline l1 = *gen_convex(*rc::gen::inRange(5, 30) / 10.0);
    const Outline l2 = *gen_convex(*rc::gen::inRange(5, 30) / 10.0);
    const Pose p1{Vec2::Zero(), *rc::gen::inRange(0, 6283) / 1000.0};
    const double th2 = *rc::gen::inRange(0, 6283) / 1000.0;
    const double dir = *rc::gen::inRange(0, 6283) / 1000.0;
    const Vec2 u(std::cos(dir), std::sin(dir));
    const Outline w1 = place(l1, p1);
    const double r1 = geom::max_vertex_distance(l1, Vec2::Zero());
    const double r2 = geom::max_vertex_distance(l2, Vec2::Zero());
    double lo = 0.0, hi = r1 + r2 + 0.1;  // overlapping at lo, apart at hi
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (overlap_area(w1, place(l2, {mid * u, th2})) > 0.0 ? lo : hi) = mid;
    }
    const double size = std::min(r1, r2);
    const double frac =
        *rc::gen::inRange(static_cast<int>(min_frac * 1e4), static_cast<int>(max_frac * 1e4)) *
        1e-4;
    Placed out;
    out.w1 = w1;
    out.depth = frac * size;
    out.w2 = place(l2, {(hi - out.depth) * u, th2});
    return out;
  });
}

struct Ours {
  contact::CollisionResult r;
  geom::Intersection x;
};

Ours ours(const Placed& pl) {
  contact::CollisionSpec spec;
  spec.k_N_m2 = 1e6;
  spec.mean_side_m = 1.0;
  spec.thickness_m = 1.0;
  Ours o;
  o.r = contact::collision_force(spec, {}, {pl.w1, pl.w2, contact::Body{}, contact::Body{}}, o.x);
  return o;
}

RC_GTEST_PROP(Box2dCollision, NormalAgreesInSignForOverlappingPairs, ()) {
  const Placed pl = *gen_placed(0.001, 0.5);
  const auto b2 = verification::box2d_collide(pl.w1, pl.w2);
  RC_PRE(b2.has_value() && b2->point_count > 0);
  const Ours o = ours(pl);
  RC_PRE(o.r.overlap && !o.r.contained && o.r.chord_length_m > 0.0);
  RC_ASSERT(o.r.normal.dot(b2->normal) > 0.0);
}

// A constructed shallow face contact: a corner of element 2 pokes a depth δ into the middle part
// of one of element 1's faces, with both of its sides steeper than 15° to that face, or element
// 2's face lies antiparallel on element 1's face (face-face). Then the face is the axis of least
// penetration for Box2D and the line of our chord, and the two normals must agree.
struct FaceContact {
  Placed pl;
  Vec2 face_normal;
};

rc::Gen<FaceContact> gen_face_contact(bool face_face) {
  return rc::gen::exec([=] {
    const Outline l1 = *gen_convex(*rc::gen::inRange(5, 30) / 10.0);
    const Outline l2 = *gen_convex(*rc::gen::inRange(5, 30) / 10.0);
    const int n1 = static_cast<int>(l1.size()), n2 = static_cast<int>(l2.size());
    const int k = *rc::gen::inRange(0, n1);
    const Vec2 a = l1[k], b = l1[(k + 1) % n1];
    const Vec2 t = (b - a).normalized();
    const Vec2 nrm(t.y(), -t.x());  // outward normal of element 1's face k
    const double depth = *rc::gen::inRange(5, 200) * 1e-4 * (b - a).norm();
    const int j = *rc::gen::inRange(0, n2);
    const Vec2 prev = l2[(j + n2 - 1) % n2], v = l2[j], next = l2[(j + 1) % n2];
    Pose p2;
    Vec2 target;
    if (face_face) {
      // Element 2's side j -> j+1 antiparallel to face k, its midpoint at a random point of the
      // face.
      const Vec2 s2 = (next - v).normalized();
      const double theta = std::atan2(-t.y(), -t.x()) - std::atan2(s2.y(), s2.x());
      // Element 2's face must lie within element 1's, clear of its ends: otherwise it leaves
      // through a neighbouring side and the contact is not face-on-face.
      const double half = 0.5 * (next - v).norm() / (b - a).norm();
      RC_PRE(half < 0.4);
      const double along =
          half + 0.05 + (1.0 - 2.0 * half - 0.1) * *rc::gen::inRange(0, 1001) / 1000.0;
      target = a + along * (b - a) - depth * nrm;
      p2.theta = theta;
      p2.c = target - rotate(0.5 * (v + next), theta);
    } else {
      // Outward bisector at vertex j, turned to point into element 1 (with a tilt).
      const Vec2 bis = ((v - prev).normalized() + (v - next).normalized()).normalized();
      const double tilt = *rc::gen::inRange(-300, 300) / 1000.0;
      const Vec2 into = rotate(-nrm, tilt);
      p2.theta = std::atan2(into.y(), into.x()) - std::atan2(bis.y(), bis.x());
      const double along = *rc::gen::inRange(25, 75) / 100.0;
      target = a + along * (b - a) - depth * nrm;
      p2.c = target - rotate(v, p2.theta);
      for (const Vec2& w : {prev, next}) {
        const Vec2 side = rotate(w - v, p2.theta).normalized();
        RC_PRE(std::abs(geom::cross(side, t)) >= std::sin(15.0 * geom::kPi / 180.0));
      }
    }
    FaceContact fc;
    fc.pl.w1 = l1;
    fc.pl.w2 = place(l2, p2);
    fc.pl.depth = depth;
    fc.face_normal = nrm;
    return fc;
  });
}

void check_face_contact(bool face_face) {
  const FaceContact fc = *gen_face_contact(face_face);
  const auto b2 = verification::box2d_collide(fc.pl.w1, fc.pl.w2);
  RC_PRE(b2.has_value() && b2->point_count > 0);
  const Ours o = ours(fc.pl);
  RC_PRE(o.r.overlap && !o.r.contained);
  // Ours is the face normal to rounding; Box2D's to single precision on metre coordinates: 1e-3 rad
  // is a thousand float ulps and far below the angle between distinct faces (≥ 15° here).
  const auto angle = [](const Vec2& u, const Vec2& v) {
    return std::atan2(std::abs(geom::cross(u, v)), u.dot(v));
  };
  RC_ASSERT(angle(o.r.normal, fc.face_normal) <= 1e-9);
  RC_ASSERT(angle(o.r.normal, b2->normal) <= 1e-3);
  // Box2D reports each point midway between the clipped incident point (a vertex of the incident
  // face) and the reference face; separations include both 0.01 m skins. A point that truly
  // penetrates is within δ/2 of the boundary piece of element 2 that our chord spans (the chord's
  // polyline, the Q sides of the overlap), +1e-5 m for Box2D's floats.
  const double skins = 2.0 * verification::box2d_polygon_radius_m();
  for (int i = 0; i < b2->point_count; ++i) {
    if (b2->separations[i] + skins > 0.0) continue;  // inside the skin only
    double best = 1e300;
    for (int k = 0; k < o.x.n; ++k) {
      if (o.x.side_source[k] == geom::SideSource::p) continue;
      best = std::min(
          best, distance_to_segment(b2->points[i], o.x.vertex[k], o.x.vertex[(k + 1) % o.x.n]));
    }
    RC_ASSERT(best <= 0.5 * fc.pl.depth + 1e-5);
  }
}

RC_GTEST_PROP(Box2dCollision, CornerIntoFaceNormalAndPointsAgree, ()) {
  check_face_contact(false);
}

RC_GTEST_PROP(Box2dCollision, FaceOnFaceNormalAndPointsAgree, ()) {
  check_face_contact(true);
}

}  // namespace
}  // namespace qusi::testing
