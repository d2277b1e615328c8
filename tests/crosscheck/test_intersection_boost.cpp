// Cross-check of the convex-convex intersection (core/geom/intersection.hpp) against an
// independent implementation: Boost.Geometry's polygon intersection (label crosscheck).
#include <gtest/gtest.h>

#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>

// GCC 12 reports -Wmaybe-uninitialized inside Boost.Geometry 1.74's rescale policy after inlining
// (members assigned on every path before use); the location is Boost's, so silence it there only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// Boost.Geometry 1.74 by default snaps overlay computations to an integer grid ("rescale
// policy"), which moves intersection areas by ~1e-7 relative (checked against exact rational
// clipping of the same doubles: ours agreed to rounding, Boost did not). Without rescaling it
// agrees with the exact result to ~1e-15; that is the independent reference used here.
#define BOOST_GEOMETRY_NO_ROBUSTNESS
#include <boost/geometry.hpp>
#pragma GCC diagnostic pop

#include "core/geom/intersection.hpp"
#include "tests/support/generators.hpp"

namespace qusi::testing {
namespace {

namespace bg = boost::geometry;
using BPoint = bg::model::d2::point_xy<double>;
// Counter-clockwise (ClockWise = false) and open (Closed = false), like our polygons; Boost's
// default is clockwise and closed.
using BPolygon = bg::model::polygon<BPoint, false, false>;
using BMulti = bg::model::multi_polygon<BPolygon>;

BPolygon to_boost(const std::vector<Vec2>& poly) {
  BPolygon out;
  for (const Vec2& v : poly) bg::append(out.outer(), BPoint(v.x(), v.y()));
  return out;
}

double scale_of(const std::vector<Vec2>& p, const std::vector<Vec2>& q) {
  double s = 0.0;
  for (const Vec2& v : p) s = std::max(s, v.cwiseAbs().maxCoeff());
  for (const Vec2& v : q) s = std::max(s, v.cwiseAbs().maxCoeff());
  return s;
}

void check_against_boost(const std::vector<Vec2>& p, const std::vector<Vec2>& q) {
  const BPolygon bp = to_boost(p), bq = to_boost(q);
  RC_ASSERT(bg::is_valid(bp));
  RC_ASSERT(bg::is_valid(bq));
  BMulti bx;
  bg::intersection(bp, bq, bx);
  const double boost_area = bg::area(bx);

  geom::Intersection x;
  geom::intersect_convex(p, q, x);
  RC_CLASSIFY(x.overlaps() && !x.contained(), "crossing");
  RC_CLASSIFY(x.contained(), "contained");
  RC_CLASSIFY(!x.overlaps(), "disjoint");
  // Both are exact up to rounding on well-separated random vertices; ours also classifies points
  // within 1e-12 of the pair's size of a side as on it, which can move the area by ~1e-12 s² per
  // side. 1e-10 s² covers the <= 16 sides.
  const double s = scale_of(p, q);
  const double tol = 1e-10 * s * s;
  RC_ASSERT(std::abs(x.area_m2 - boost_area) <= tol);
  if (x.overlaps() && boost_area > 1e-6 * s * s) {
    // The overlap is convex, so Boost returns it as one polygon; its centroid agrees to the same
    // relative order (divided by an area >= 1e-6 s², hence 1e-4 s of slack at worst; typically
    // 1e-14 s).
    RC_ASSERT(bx.size() == 1u);
    BPoint c(0.0, 0.0);
    bg::centroid(bx, c);
    const Vec2 ours = geom::area_moments(x.polygon()).centroid_m;
    RC_ASSERT((ours - Vec2(c.x(), c.y())).norm() <= tol * s / boost_area);
  }
}

RC_GTEST_PROP(IntersectionBoost, MetreScaleAreaAndCentroidMatchBoostGeometry, ()) {
  check_against_boost(*gen_convex_polygon_m(), *gen_convex_polygon_m());
}

RC_GTEST_PROP(IntersectionBoost, KilometreScaleAreaAndCentroidMatchBoostGeometry, ()) {
  check_against_boost(*gen_convex_polygon_km(), *gen_convex_polygon_km());
}

// Very different sizes: a metre-scale polygon against a 100 m one, placed near its boundary so
// that many pairs cross and some contain.
RC_GTEST_PROP(IntersectionBoost, MixedScalesMatchBoostGeometry, ()) {
  const std::vector<Vec2> big = *gen_convex_polygon(100.0, 0.0);
  const RigidMotion2 m{0.0, big[0]};
  check_against_boost(big, m.apply(*gen_convex_polygon(1.0, 1.0)));
}

}  // namespace
}  // namespace qusi::testing
