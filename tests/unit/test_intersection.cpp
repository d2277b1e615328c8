// Degenerate cases of the convex-convex intersection (core/geom/intersection.hpp), with expected
// values worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/geom/intersection.hpp"

namespace qusi::geom {
namespace {

std::vector<Vec2> box(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

std::vector<Vec2> shifted(std::vector<Vec2> p, const Vec2& d) {
  for (Vec2& v : p) v += d;
  return p;
}

double area(const std::vector<Vec2>& p, const std::vector<Vec2>& q) {
  Intersection x;
  intersect_convex(p, q, x);
  return x.area_m2;
}

// Exact coordinates and areas of unit-size shapes: only rounding of a handful of operations.
constexpr double kTight = 1e-14;

// P = [-1, 1]², Q = P turned 45° (corners at (±√2, 0), (0, ±√2)). Each side of Q cuts off one
// corner of P: Q's side x + y = √2 meets x = 1 at y = √2 - 1 and y = 1 at x = √2 - 1. The overlap
// is the regular octagon with side 2√2 - 2 and area 4 - 4 · (2 - √2)² / 2 = 8√2 - 8.
TEST(Intersection, SquareAndTurnedSquareCrossAtEightPoints) {
  const double r2 = std::sqrt(2.0);
  const std::vector<Vec2> p = box(-1, -1, 1, 1);
  const std::vector<Vec2> q = {{r2, 0}, {0, r2}, {-r2, 0}, {0, -r2}};
  Intersection x;
  intersect_convex(p, q, x);
  EXPECT_EQ(x.n, 8);
  EXPECT_EQ(x.n_crossings, 8);
  EXPECT_EQ(x.n_chords, 4);
  EXPECT_NEAR(x.area_m2, 8.0 * r2 - 8.0, kTight);
  EXPECT_FALSE(x.contained());
  for (int k = 0; k < x.n_crossings; ++k) {
    // Every crossing lies on P's boundary (|x| = 1 or |y| = 1) and on Q's (|x| + |y| = √2).
    const Vec2 c = x.crossing[k];
    EXPECT_NEAR(std::max(std::abs(c.x()), std::abs(c.y())), 1.0, kTight);
    EXPECT_NEAR(std::abs(c.x()) + std::abs(c.y()), r2, kTight);
  }
  for (int c = 0; c < x.n_chords; ++c) {
    // Each chord is the part of one side of Q inside P: length 2√2 - 2, full weight.
    EXPECT_NEAR((x.chord[c].exit - x.chord[c].entry).norm(), 2.0 * r2 - 2.0, kTight);
    EXPECT_EQ(x.chord[c].weight, 1.0);
  }
  // Symmetry: the four chord normals cancel.
  EXPECT_LT(area_gradient_translation_q(x).norm(), kTight);
}

// Q = triangle (0.5, 0), (1.5, 0.5), (0.5, 0.5) with its first vertex on P's bottom side and its
// right corner beyond P's right side x = 1. Overlap: (0.5, 0), (1, 0.25), (1, 0.5), (0.5, 0.5),
// area 0.25 - 0.0625 = 0.1875. Moving Q by +x pushes more of it past x = 1: dA/dx = -(length of
// x = 1 inside Q) = -0.25; moving it by ±y keeps the part left of x = 1 the same, and the vertex
// on the bottom side leaves P only to second order: dA/dy = 0.
TEST(Intersection, VertexOnSideCountsAsInside) {
  const std::vector<Vec2> p = box(0, 0, 1, 1);
  const std::vector<Vec2> q = {{0.5, 0.0}, {1.5, 0.5}, {0.5, 0.5}};
  Intersection x;
  intersect_convex(p, q, x);
  EXPECT_NEAR(x.area_m2, 0.1875, kTight);
  EXPECT_EQ(x.n, 4);
  EXPECT_EQ(x.n_crossings, 2);
  EXPECT_EQ(x.n_chords, 1);
  const Vec2 g = area_gradient_translation_q(x);
  EXPECT_NEAR(g.x(), -0.25, kTight);
  EXPECT_NEAR(g.y(), 0.0, kTight);
}

// A triangle inside P touching P's side with one vertex is contained: the touching vertex counts
// as inside, so there is no chord, and the containment flag is set.
TEST(Intersection, ContainedTriangleTouchingWithAVertex) {
  const std::vector<Vec2> p = box(0, 0, 1, 1);
  const std::vector<Vec2> q = {{0.5, 0.0}, {0.8, 0.5}, {0.2, 0.5}};
  Intersection x;
  intersect_convex(p, q, x);
  EXPECT_TRUE(x.q_inside_p);
  EXPECT_FALSE(x.p_inside_q);
  EXPECT_EQ(x.n_chords, 0);
  EXPECT_NEAR(x.area_m2, 0.5 * 0.6 * 0.5, kTight);
}

// Collinear shared side, the ½ rule. P = [0, 1]², Q = [0.5, 1] x [0.25, 0.75]: Q's right side lies
// on P's right side. Translating Q by δ along x:
//   δ > 0: Q pokes out of P, A = 0.5 (0.5 - δ), so dA/dδ from the right is -0.5;
//   δ < 0: Q stays inside P, A = 0.25,          so dA/dδ from the left is 0.
// The area is not differentiable; the documented rule takes the average, -0.25. Along y, Q stays
// inside for small shifts either way: 0.
TEST(Intersection, SharedCollinearSideUsesAverageOfOneSidedDerivatives) {
  const std::vector<Vec2> p = box(0, 0, 1, 1);
  const std::vector<Vec2> q = box(0.5, 0.25, 1.0, 0.75);
  Intersection x;
  intersect_convex(p, q, x);
  EXPECT_NEAR(x.area_m2, 0.25, kTight);
  EXPECT_FALSE(x.q_inside_p);  // the shared side is `both`, not Q-only
  int both = 0;
  for (int k = 0; k < x.n; ++k) both += x.side_source[k] == SideSource::both;
  EXPECT_EQ(both, 1);
  const Vec2 g = area_gradient_translation_q(x);
  const double right = -0.5, left = 0.0;  // the one-sided derivatives above
  EXPECT_NEAR(g.x(), 0.5 * (right + left), kTight);
  EXPECT_NEAR(g.y(), 0.0, kTight);
  // The area function agrees with the hand-derived one-sided slopes (exact: A is linear in δ on
  // each side here, so one-sided differences have no truncation error).
  const double h = 1e-3;
  EXPECT_NEAR((area(p, shifted(q, {h, 0})) - x.area_m2) / h, right, 1e-9);
  EXPECT_NEAR((x.area_m2 - area(p, shifted(q, {-h, 0}))) / h, left, 1e-9);
}

// Two shared sides: P = [0, 1]², Q = [0, 1] x [0.5, 1.5]. Along x either direction loses area at
// rate 0.5 (one-sided derivatives -0.5 and +0.5, average 0); along y, Q's bottom side (a full
// chord) gives dA/dy = -1.
TEST(Intersection, TwoSharedSidesCancelAlongThem) {
  const std::vector<Vec2> p = box(0, 0, 1, 1);
  const std::vector<Vec2> q = box(0, 0.5, 1, 1.5);
  Intersection x;
  intersect_convex(p, q, x);
  EXPECT_NEAR(x.area_m2, 0.5, kTight);
  const Vec2 g = area_gradient_translation_q(x);
  EXPECT_NEAR(g.x(), 0.0, kTight);
  EXPECT_NEAR(g.y(), -1.0, kTight);
  int half = 0;
  for (int c = 0; c < x.n_chords; ++c) half += x.chord[c].weight == 0.5;
  EXPECT_EQ(half, 2);
}

// Touching along a side or at a corner is zero overlap, and separated() proves it.
TEST(Intersection, TouchingEdgesAndCornersDoNotOverlap) {
  const std::vector<Vec2> p = box(0, 0, 1, 1);
  for (const auto& q : {box(1, 0, 2, 1), box(1, 1, 2, 2), box(0.25, 1, 0.75, 3)}) {
    Intersection x;
    intersect_convex(p, q, x);
    EXPECT_FALSE(x.overlaps());
    EXPECT_EQ(x.area_m2, 0.0);
    EXPECT_EQ(x.n_chords, 0);
    EXPECT_FALSE(x.contained());
    EXPECT_TRUE(separated(p, q));
  }
}

TEST(Intersection, ContainmentFlags) {
  const std::vector<Vec2> big = box(-2, -2, 2, 2);
  const std::vector<Vec2> small = box(-0.5, -0.25, 0.5, 0.75);
  Intersection x;
  intersect_convex(big, small, x);
  EXPECT_TRUE(x.q_inside_p);
  EXPECT_FALSE(x.p_inside_q);
  EXPECT_EQ(x.n_chords, 0);
  EXPECT_EQ(x.n_crossings, 0);
  EXPECT_NEAR(x.area_m2, 1.0, kTight);
  intersect_convex(small, big, x);
  EXPECT_TRUE(x.p_inside_q);
  EXPECT_FALSE(x.q_inside_p);
  EXPECT_EQ(x.n_chords, 0);
  EXPECT_NEAR(x.area_m2, 1.0, kTight);
  EXPECT_EQ(area_gradient_translation_q(x), Vec2::Zero());
}

// separated(): a separating axis may exist only among Q's sides. Here P = [0, 1]² and Q is the
// triangle (1.6, 0.5), (1.6, 1.6), (0.5, 1.6) beyond P's corner (1, 1): no side of P separates
// them (Q reaches x < 1 and y < 1), but Q's side x + y = 2.1 does (P's corner has x + y = 2).
TEST(Intersection, SeparatedNeedsTheOtherPolygonsAxes) {
  const std::vector<Vec2> p = box(0, 0, 1, 1);
  const std::vector<Vec2> q = {{1.6, 0.5}, {1.6, 1.6}, {0.5, 1.6}};
  EXPECT_TRUE(separated(p, q));
  EXPECT_TRUE(separated(q, p));
  EXPECT_EQ(area(p, q), 0.0);
  // Moving Q until its hypotenuse x + y = 2.1 - 0.2 cuts P's corner: overlap, not separated.
  const std::vector<Vec2> q2 = shifted(q, {-0.1, -0.1});
  EXPECT_FALSE(separated(p, q2));
  // Cut-off corner: right triangle with legs 0.1, area 0.005.
  EXPECT_NEAR(area(p, q2), 0.005, kTight);
}

TEST(Intersection, OverlappingSquaresAreNotSeparated) {
  const std::vector<Vec2> p = box(0, 0, 1, 1);
  const std::vector<Vec2> q = box(0.5, 0.5, 1.5, 1.5);
  EXPECT_FALSE(separated(p, q));
  EXPECT_NEAR(area(p, q), 0.25, kTight);
  EXPECT_TRUE(separated(p, box(1.5, 0, 2.5, 1)));
}

}  // namespace
}  // namespace qusi::geom
