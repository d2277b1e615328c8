// Physical pins of the quaternion convention (DESIGN.md "Conventions"): directions of motion,
// not symbolic identities.
#include <gtest/gtest.h>

#include <cmath>

#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"

namespace qusi::geom {
namespace {

TEST(Quaternion, InitialAttitudeCarriesNorthPoleToCentroid) {
  const Vec3 c = unit_from_lonlat({deg_to_rad(-170.0), deg_to_rad(65.5)});
  const Quat p = initial_attitude(c);
  EXPECT_NEAR(p.norm(), 1.0, 1e-15);
  EXPECT_LT((centroid_unit(p) - c).norm(), 1e-15);
  // Shortest path: the rotation axis is horizontal (perpendicular to both z and c).
  EXPECT_NEAR(p.vec().dot(Vec3::UnitZ()), 0.0, 1e-16);
  EXPECT_NEAR(p.vec().dot(c), 0.0, 1e-15);
}

TEST(Quaternion, InitialAttitudeAtPoles) {
  EXPECT_LT((centroid_unit(initial_attitude(Vec3::UnitZ())) - Vec3::UnitZ()).norm(), 1e-16);
  EXPECT_LT((centroid_unit(initial_attitude(-Vec3::UnitZ())) + Vec3::UnitZ()).norm(), 1e-16);
}

// Positive Ω_y moves the centroid towards local +x; negative Ω_x towards local +y.
TEST(Quaternion, BodyRatesMoveCentroidAlongLocalAxes) {
  const Quat p = initial_attitude(unit_from_lonlat({0.3, 0.8}));
  const Mat3 f = local_frame(p);
  const double dt = 1e-3;
  const Vec3 c0 = centroid_unit(p);
  const Vec3 dx = centroid_unit(move_element(p, {0.0, 1.0, 0.0}, dt, Retraction::exponential)) - c0;
  EXPECT_GT(dx.dot(f.col(0)), 0.99 * dt);  // moved ~dt rad along +x
  EXPECT_NEAR(dx.dot(f.col(1)), 0.0, 1e-12);
  const Vec3 dy =
      centroid_unit(move_element(p, {-1.0, 0.0, 0.0}, dt, Retraction::exponential)) - c0;
  EXPECT_GT(dy.dot(f.col(1)), 0.99 * dt);
  EXPECT_NEAR(dy.dot(f.col(0)), 0.0, 1e-12);
}

// Positive Ω_z turns the element counter-clockwise seen from above (from outside the sphere).
TEST(Quaternion, PositiveSpinIsCounterClockwiseFromAbove) {
  const Quat p = initial_attitude(unit_from_lonlat({1.0, -0.4}));
  const Quat p2 = move_element(p, {0.0, 0.0, 0.1}, 1.0, Retraction::exponential);
  const Vec3 x0 = local_frame(p).col(0);
  const Vec3 x1 = local_frame(p2).col(0);
  const Vec3 up = centroid_unit(p);
  EXPECT_LT((centroid_unit(p2) - up).norm(), 1e-15);  // spin does not move the centroid
  EXPECT_NEAR(x0.cross(x1).dot(up), std::sin(0.1), 1e-14);
}

TEST(Quaternion, EulerRenormaliseIsFirstOrderAccurate) {
  const Quat p = initial_attitude(unit_from_lonlat({0.1, 0.2}));
  const Vec3 w(1e-3, -2e-3, 3e-3);
  const double dt = 1e-2;
  const Quat exact = move_element(p, w, dt, Retraction::exponential);
  const Quat euler = move_element(p, w, dt, Retraction::euler_renormalise);
  EXPECT_NEAR(euler.norm(), 1.0, 1e-15);
  // Local error of Euler + renormalise is O((|Ω| dt)²) ~ 1.4e-9 here (and 0 at first order).
  EXPECT_LT(exact.angularDistance(euler), 1e-8);
  EXPECT_GT(exact.angularDistance(euler), 0.0);
}

TEST(Quaternion, RightJacobianInverseMatchesFiniteDifference) {
  // If p(t) = p0 exp(θ(t)) with ṗ = ½pΩ, then θ̇ = J_r^{-1}(θ) Ω. Check by stepping θ.
  const Quat p0 = initial_attitude(unit_from_lonlat({0.5, 0.5}));
  const Vec3 theta(0.3, -0.2, 0.5);
  const Vec3 omega(0.7, 0.1, -0.4);
  const double h = 1e-6;
  const Quat p = p0 * exp_map(theta);
  const Quat p_next = move_element(p, omega, h, Retraction::exponential);
  const Vec3 theta_next = log_map(p0.conjugate() * p_next);
  const Vec3 rate_fd = (theta_next - theta) / h;
  const Vec3 rate = right_jacobian_inverse(theta) * omega;
  EXPECT_LT((rate_fd - rate).norm(), 1e-5);  // FD truncation O(h |Ω|²) ~ 1e-6
}

TEST(Quaternion, XiKeepsMagnitude) {
  const Vec3 f(3.0, 4.0, 0.05);
  const Vec2 g = xi_normalised(f);
  EXPECT_NEAR(g.norm(), f.norm(), 1e-14);
  EXPECT_NEAR(g.x() / g.y(), 0.75, 1e-15);
}

}  // namespace
}  // namespace qusi::geom
