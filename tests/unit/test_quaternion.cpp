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

// ---- the exact torque-free flow (free_rigid_flow) ---------------------------------------------

// Reference: classical RK4 on Euler's equations J Ω̇ = −Ω × JΩ and ṗ = ½ p ∘ Ω in R⁴, with steps
// small enough that its error (~(h |Ω|)⁴) is far below the tolerances used.
RigidMotion rk4_free_body(Quat p, Vec3 w, const Mat3& j, double t, int n) {
  const Mat3 ji = j.inverse();
  const auto f = [&](const Eigen::Vector4d& q, const Vec3& om, Eigen::Vector4d& dq, Vec3& dw) {
    Quat qq;
    qq.coeffs() = q;
    dq = attitude_rate(qq, om).coeffs();
    dw = -ji * om.cross(j * om);
  };
  const double h = t / n;
  Eigen::Vector4d q = p.coeffs();
  for (int i = 0; i < n; ++i) {
    Eigen::Vector4d k1q, k2q, k3q, k4q;
    Vec3 k1w, k2w, k3w, k4w;
    f(q, w, k1q, k1w);
    f(q + 0.5 * h * k1q, w + 0.5 * h * k1w, k2q, k2w);
    f(q + 0.5 * h * k2q, w + 0.5 * h * k2w, k3q, k3w);
    f(q + h * k3q, w + h * k3w, k4q, k4w);
    q += h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
    w += h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
  }
  p.coeffs() = q.normalized();
  return {p, w};
}

double attitude_distance(const Quat& a, const Quat& b) {
  return std::min((a.coeffs() - b.coeffs()).norm(), (a.coeffs() + b.coeffs()).norm());
}

const Quat kP0(Eigen::AngleAxisd(0.9, Vec3(0.2, -1.0, 0.4).normalized()));
const Vec3 kW0(0.7, -0.5, 1.3);  // rad/s

// Axisymmetric J (prolate and oblate): one step of any length is the exact motion.
TEST(FreeRigidFlow, AxisymmetricBodyIsExactInOneStep) {
  for (const Vec3& d : {Vec3(2.0, 2.0, 0.5), Vec3(1.0, 1.0, 3.0)}) {
    const Mat3 j = d.asDiagonal();
    const RigidMotion ref = rk4_free_body(kP0, kW0, j, 3.0, 20000);
    const RigidMotion m = free_rigid_flow(kP0, kW0, j, 3.0);
    // RK4 at h |Ω| = 2.4e-4 errs by ~1e-14; the flow by rounding.
    EXPECT_LT(attitude_distance(m.attitude, ref.attitude), 1e-12) << d.transpose();
    EXPECT_LT((m.omega_rad_s - ref.omega_rad_s).norm(), 1e-12) << d.transpose();
    // ν = (A − C) Ω_z / A: the tangential body rates turn by −ν t, Ω_z is kept.
    const double nu = (d.x() - d.z()) * kW0.z() / d.x();
    const Vec2 turned = Eigen::Rotation2Dd(-nu * 3.0) * Vec2(kW0.head<2>());
    EXPECT_LT((m.omega_rad_s.head<2>() - turned).norm(), 1e-14);
    EXPECT_EQ(m.omega_rad_s.z(), kW0.z());
  }
}

// Asymmetric J with principal axes off the local x/y (J_xy ≠ 0): the splitting is second order,
// keeps |L| and the global L to rounding and the energy without drift.
TEST(FreeRigidFlow, AsymmetricBodyIsSecondOrderAndKeepsTheInvariants) {
  Mat3 j;
  j << 3.0, 0.4, 0.0, 0.4, 2.0, 0.0, 0.0, 0.0, 1.5;
  const double t = 2.0;
  const RigidMotion ref = rk4_free_body(kP0, kW0, j, t, 40000);
  double err[3];
  for (int level = 0; level < 3; ++level) {
    const int n = 40 << level;
    RigidMotion m{kP0, kW0};
    for (int i = 0; i < n; ++i) m = free_rigid_flow(m.attitude, m.omega_rad_s, j, t / n);
    err[level] =
        attitude_distance(m.attitude, ref.attitude) + (m.omega_rad_s - ref.omega_rad_s).norm();
  }
  EXPECT_NEAR(std::log2(err[0] / err[1]), 2.0, 0.1) << err[0] << " " << err[1];
  EXPECT_NEAR(std::log2(err[1] / err[2]), 2.0, 0.1) << err[1] << " " << err[2];

  const Vec3 l0 = kP0 * (j * kW0);
  const double e0 = 0.5 * kW0.dot(j * kW0);
  RigidMotion m{kP0, kW0};
  double max_de = 0.0;
  for (int i = 0; i < 2000; ++i) {
    m = free_rigid_flow(m.attitude, m.omega_rad_s, j, 0.05);
    max_de = std::max(max_de, std::abs(0.5 * m.omega_rad_s.dot(j * m.omega_rad_s) / e0 - 1.0));
  }
  // 2000 steps of rounding on O(1) numbers.
  EXPECT_LT((m.attitude * (j * m.omega_rad_s) - l0).norm(), 1e-12 * l0.norm());
  EXPECT_NEAR(m.attitude.norm(), 1.0, 1e-15);
  // Energy error of the splitting: O((h (1 − B/A) |Ω|)²) = O(1e-3), bounded, not drifting.
  EXPECT_LT(max_de, 5e-3);
}

// A floe-like J (A ≈ m R², C = m a²/6, ten decades apart): a large step is still exact, and the
// speed R |Ω_t| is kept to rounding.
TEST(FreeRigidFlow, FloeInertiaKeepsSpeedToRounding) {
  const double m = 9e8, r = 6.371e6, c = m * 1e6 / 6.0;
  const Mat3 j = Vec3(m * r * r + 0.5 * c, m * r * r + 0.5 * c, c).asDiagonal();
  const Vec3 w0(1e-8, 3e-8, 1e-4);
  RigidMotion s{kP0, w0};
  for (int i = 0; i < 1440; ++i) s = free_rigid_flow(s.attitude, s.omega_rad_s, j, 60.0);
  EXPECT_NEAR(s.omega_rad_s.head<2>().norm() / w0.head<2>().norm(), 1.0, 1e-13);
  const RigidMotion one = free_rigid_flow(kP0, w0, j, 86400.0);
  EXPECT_LT(r * attitude_distance(s.attitude, one.attitude), 1e-6);  // metres on the sphere
}

TEST(Quaternion, XiKeepsMagnitude) {
  const Vec3 f(3.0, 4.0, 0.05);
  const Vec2 g = xi_normalised(f);
  EXPECT_NEAR(g.norm(), f.norm(), 1e-14);
  EXPECT_NEAR(g.x() / g.y(), 0.75, 1e-15);
}

}  // namespace
}  // namespace qusi::geom
