// Cross-check of polygon mass properties (core/geom/polygon.hpp) against Box2D 2.4.1's
// b2PolygonShape::Set + ComputeMass (label crosscheck), through verification/box2d_crosscheck.
// Box2D computes in single precision, so the tolerances are float-level (see each bound).
#include <gtest/gtest.h>

#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/geom/polygon.hpp"
#include "tests/support/generators.hpp"
#include "verification/box2d_crosscheck.hpp"

namespace qusi::testing {
namespace {

// Metre-scale convex polygons with 3..8 vertices (Box2D's b2_maxPolygonVertices), centred within
// 1 m of the origin, the size range Box2D is tuned for. The generator keeps vertices far apart
// (>= ~0.3 m) compared with Box2D's weld distance (0.5 b2_linearSlop = 2.5 mm); the adapter
// refuses anything Box2D would abort on, and the property requires that it did not refuse.
RC_GTEST_PROP(Box2dMass, AreaCentroidAndPolarMomentMatchComputeMass, ()) {
  const std::vector<Vec2> poly = *gen_convex_polygon(1.0, 1.0, 3, 8).as("polygon");
  const auto b2 = verification::box2d_mass(poly);
  RC_ASSERT(b2.has_value());
  const geom::AreaMoments ours = geom::area_moments(poly);
  // Float inputs carry relative rounding 6e-8 (2^-24) per coordinate; Box2D's fan of triangles
  // about its centroid estimate sums <= 8 terms, so its area is good to ~1e-6 relative.
  RC_ASSERT(std::abs(b2->area_m2 - ours.area_m2) <= 1e-5 * ours.area_m2);
  // Centroid: coordinates ~3 m, float rounding ~2e-7 m each, a few dozen operations.
  RC_ASSERT((b2->centroid_m - ours.centroid_m).norm() <= 1e-5);
  // The polar moment is Box2D's I about the origin minus A |c|²: with |c| <= ~1.5 m that
  // subtraction loses up to a factor ~10 of float precision, hence 1e-4 relative.
  RC_ASSERT(std::abs(b2->polar_about_centroid_m4 - ours.polar_m4()) <= 1e-4 * ours.polar_m4());
}

// A square of side 1 m at (2, 3): area 1, centroid (2.5, 3.5), polar moment (1 + 1)/12 m⁴ (by
// hand), in both implementations.
TEST(Box2dMass, UnitSquare) {
  const std::vector<Vec2> sq = {{2, 3}, {3, 3}, {3, 4}, {2, 4}};
  const auto b2 = verification::box2d_mass(sq);
  ASSERT_TRUE(b2.has_value());
  const geom::AreaMoments ours = geom::area_moments(sq);
  EXPECT_NEAR(ours.area_m2, 1.0, 1e-15);
  EXPECT_NEAR(ours.polar_m4(), 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(ours.centroid_m.x(), 2.5, 1e-15);
  EXPECT_NEAR(b2->area_m2, 1.0, 1e-6);  // float
  EXPECT_NEAR(b2->centroid_m.x(), 2.5, 1e-6);
  EXPECT_NEAR(b2->centroid_m.y(), 3.5, 1e-6);
  // I about the origin is 1/6 + 1 · (2.5² + 3.5²) = 18.67: float rounding of that is ~2e-6,
  // and the shift back to the centroid keeps it.
  EXPECT_NEAR(b2->polar_about_centroid_m4, 1.0 / 6.0, 1e-5);
}

// The adapter refuses what Box2D would abort on instead of crashing the test.
TEST(Box2dMass, RefusesTooManyOrWeldedVertices) {
  std::vector<Vec2> nine;
  for (int k = 0; k < 9; ++k) {
    nine.push_back({std::cos(2 * geom::kPi * k / 9), std::sin(2 * geom::kPi * k / 9)});
  }
  EXPECT_FALSE(verification::box2d_mass(nine).has_value());
  const std::vector<Vec2> welded = {{0, 0}, {1, 0}, {1, 1}, {1.001, 1.0}, {0, 1}};
  EXPECT_FALSE(verification::box2d_mass(welded).has_value());
}

}  // namespace
}  // namespace qusi::testing
