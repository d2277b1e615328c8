#include "core/geom/quaternion.hpp"

#include <cassert>
#include <cmath>

namespace qusi::geom {

Quat initial_attitude(const Vec3& centroid) noexcept {
  const Vec3 c = centroid.normalized();
  // eq 39: theta = arccos(c_z / |c|), computed with atan2 for accuracy near the poles.
  const Vec3 axis_raw = Vec3::UnitZ().cross(c);  // = -(c x e_z): eq 40's axis, conjugated (header)
  const double s = axis_raw.norm();
  const double theta = std::atan2(s, c.z());
  if (s == 0.0) {
    // At the north pole theta = 0; at the south pole any horizontal axis is a great circle.
    return c.z() > 0.0 ? Quat::Identity() : Quat(0.0, 1.0, 0.0, 0.0);
  }
  const Vec3 e = axis_raw / s;
  const double half = 0.5 * theta;
  const double sh = std::sin(half);
  return Quat(std::cos(half), e.x() * sh, e.y() * sh, e.z() * sh);  // eq 38
}

Quat attitude_rate(const Quat& p, const Vec3& omega_body_rad_s) noexcept {
  const Quat w(0.0, omega_body_rad_s.x(), omega_body_rad_s.y(), omega_body_rad_s.z());
  Quat r = p * w;
  r.coeffs() *= 0.5;
  return r;
}

Quat exp_map(const Vec3& theta_rad) noexcept {
  const double angle = theta_rad.norm();
  const double half = 0.5 * angle;
  // sin(half)/angle = 1/2 - angle^2/48 + ...; the series is exact to rounding below 1e-4 rad.
  double k;
  if (angle < 1e-4) {
    k = 0.5 - angle * angle / 48.0;
  } else {
    k = std::sin(half) / angle;
  }
  return Quat(std::cos(half), k * theta_rad.x(), k * theta_rad.y(), k * theta_rad.z());
}

Vec3 log_map(const Quat& p) noexcept {
  Quat q = p;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // same rotation, angle in [0, pi]
  const Vec3 v = q.vec();
  const double s = v.norm();
  const double angle = 2.0 * std::atan2(s, q.w());
  if (s < 1e-12) return 2.0 * v / q.w();  // first-order branch, exact to rounding there
  return (angle / s) * v;
}

Mat3 right_jacobian_inverse(const Vec3& theta_rad) noexcept {
  const double a = theta_rad.norm();
  Mat3 k;
  k << 0.0, -theta_rad.z(), theta_rad.y(), theta_rad.z(), 0.0, -theta_rad.x(), -theta_rad.y(),
      theta_rad.x(), 0.0;
  // J_r^{-1} = I + ½[θ]x + (1/a² − (1+cos a)/(2 a sin a)) [θ]x²; the coefficient tends to 1/12.
  double c;
  if (a < 1e-4) {
    c = 1.0 / 12.0 + a * a / 720.0;
  } else {
    c = 1.0 / (a * a) - (1.0 + std::cos(a)) / (2.0 * a * std::sin(a));
  }
  return Mat3::Identity() + 0.5 * k + c * k * k;
}

Quat move_element(const Quat& p, const Vec3& omega_body_rad_s, double dt_s,
                  Retraction retraction) noexcept {
  Quat out;
  switch (retraction) {
    case Retraction::exponential:
      // Rounding hygiene only: the product of unit quaternions is unit to ~1 ulp, and the
      // normalisation keeps that from random-walking over 1e8 steps.
      out = (p * exp_map(dt_s * omega_body_rad_s)).normalized();
      break;
    case Retraction::euler_renormalise: {
      Quat r = attitude_rate(p, omega_body_rad_s);
      out.coeffs() = p.coeffs() + dt_s * r.coeffs();  // eq 45
      out.normalize();                                // eq 46
      break;
    }
  }
  // Unit to rounding, unless the rotation is absurd (non-finite or overflowing rates of a run that
  // has blown up; the driver reports that state and stops).
  assert(!(std::abs(dt_s) * omega_body_rad_s.norm() < 1e100) || std::abs(out.norm() - 1.0) < 1e-14);
  return out;
}

namespace {

// Torque-free rotation about the fixed body axis `axis` (unit) at the rate ω = rate · axis over
// dt: ω is constant along this flow because L · axis is, so p ∘ exp(dt ω) is exact, and the
// body-frame L turns the opposite way so that the global p L stays put. The one exp(dt ω) serves
// both (move_element's exponential retraction is (p ∘ exp(dt ω)) normalised).
void rotate_about_fixed_axis(Quat& p, Vec3& ell, const Vec3& omega, double dt) noexcept {
  const Quat step = exp_map(dt * omega);
  p = (p * step).normalized();
  ell = step.conjugate() * ell;
}

}  // namespace

RigidAxes rigid_axes(const Mat3& j) noexcept {
  assert(j(0, 2) == 0.0 && j(1, 2) == 0.0 && j(2, 0) == 0.0 && j(2, 1) == 0.0);
  RigidAxes x;
  // In-plane principal moments A ≥ B and axes u (of A), v (of B) of the 2 × 2 block.
  const double mean = 0.5 * (j(0, 0) + j(1, 1));
  const double half_diff = 0.5 * (j(0, 0) - j(1, 1));
  const double r = std::hypot(half_diff, j(0, 1));
  x.a = mean + r;
  x.c = j(2, 2);
  const double b = mean - r;
  const double phi = 0.5 * std::atan2(j(0, 1), half_diff);  // angle of u from local x
  x.v = Vec3(-std::sin(phi), std::cos(phi), 0.0);
  x.mu = 1.0 / b - 1.0 / x.a;  // ≥ 0; zero for an axisymmetric J
  x.jxx = j(0, 0);
  x.jyy = j(1, 1);
  x.jxy = j(0, 1);
  x.det = j(0, 0) * j(1, 1) - j(0, 1) * j(0, 1);
  return x;
}

RigidMotion free_rigid_flow(const Quat& p, const Vec3& omega_body_rad_s, const Mat3& inertia_kg_m2,
                            double dt_s) noexcept {
  return free_rigid_flow(p, omega_body_rad_s, inertia_kg_m2, rigid_axes(inertia_kg_m2), dt_s);
}

RigidMotion free_rigid_flow(const Quat& p, const Vec3& omega_body_rad_s, const Mat3& inertia_kg_m2,
                            const RigidAxes& x, double dt_s) noexcept {
  Quat q = p;
  Vec3 ell = inertia_kg_m2 * omega_body_rad_s;  // body-frame angular momentum
  const auto v_rotation = [&](double h) {
    if (x.mu == 0.0) return;
    rotate_about_fixed_axis(q, ell, x.mu * ell.dot(x.v) * x.v, h);
  };
  v_rotation(0.5 * dt_s);
  // The symmetric top T = (L_x² + L_y²)/(2A) + L_z²/(2C): Ω = L/A + κ ẑ with κ = L_z (1/C − 1/A)
  // constant; p(t) = p ∘ exp(t L0/A) ∘ exp(t κ ẑ) and L(t) = Rz(−κt) L0 solve ṗ = ½ p ∘ Ω and
  // L̇ = L × Ω (differentiate: the body rate of that product is Rz(−κt) L0/A + κ ẑ).
  const double kappa = ell.z() * (1.0 / x.c - 1.0 / x.a);
  q = move_element(q, ell / x.a, dt_s, Retraction::exponential);
  rotate_about_fixed_axis(q, ell, kappa * Vec3::UnitZ(), dt_s);
  v_rotation(0.5 * dt_s);
  // Ω = J⁻¹ L by the block structure: the 2 × 2 block's inverse and L_z / C.
  const Vec3 omega((x.jyy * ell.x() - x.jxy * ell.y()) / x.det,
                   (x.jxx * ell.y() - x.jxy * ell.x()) / x.det, ell.z() / x.c);
  return {q, omega};
}

Vec2 xi_normalised(const Vec3& force_local) noexcept {
  const double in_plane2 = force_local.x() * force_local.x() + force_local.y() * force_local.y();
  if (in_plane2 == 0.0) return Vec2::Zero();
  const double xi = std::sqrt((in_plane2 + force_local.z() * force_local.z()) / in_plane2);
  return xi * force_local.head<2>();
}

}  // namespace qusi::geom
