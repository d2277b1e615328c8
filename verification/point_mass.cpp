#include "verification/point_mass.hpp"

#include "core/geom/sphere.hpp"

namespace qusi::verification {

namespace {

// Tangent vector from east/north components at unit position u.
Vec3 from_en(const Vec3& u, const Vec2& en) {
  const geom::Mat3 enu = geom::east_north_up(u);
  return en.x() * enu.col(0) + en.y() * enu.col(1);
}

// Acceleration of the constrained point: tangential force / m plus the centripetal term that
// keeps |r| = R (the normal reaction): a = F_t/m − (|v|²/R²) r.
Vec3 acceleration(const PointMassForcing& f, const Vec3& r, const Vec3& v, double t) {
  const Vec3 u = r.normalized();
  Vec3 force = Vec3::Zero();
  const auto drag = [&](double rho, double cd, const Vec3& fluid) -> Vec3 {
    const Vec3 rel = fluid - v;
    return rho * cd * f.area_m2 * rel.norm() * rel;
  };
  force += drag(f.drag.air_density_kg_m3, f.drag.air_drag_coefficient,
                from_en(u, f.wind.sample_en(u, t)));
  force += drag(f.drag.water_density_kg_m3, f.drag.water_drag_coefficient,
                from_en(u, f.ocean.sample_en(u, t)));
  force -= f.mass_kg * f.gravity_m_s2 * from_en(u, f.slope.sample_en(u, t));
  const double fcor = 2.0 * f.omega_e_rad_s * u.z();
  force -= f.mass_kg * fcor * u.cross(v);
  // Keep only the tangential part of the forces (as the model does), then add the constraint.
  force -= force.dot(u) * u;
  return force / f.mass_kg - (v.squaredNorm() / (f.radius_m * f.radius_m)) * r;
}

}  // namespace

PointMassState integrate_point_mass(const PointMassForcing& f, PointMassState s, double t0,
                                    double t1, int steps) {
  const double h = (t1 - t0) / steps;
  for (int n = 0; n < steps; ++n) {
    const double t = t0 + n * h;
    const Vec3 k1r = s.v_m_s, k1v = acceleration(f, s.r_m, s.v_m_s, t);
    const Vec3 k2r = s.v_m_s + 0.5 * h * k1v;
    const Vec3 k2v = acceleration(f, s.r_m + 0.5 * h * k1r, k2r, t + 0.5 * h);
    const Vec3 k3r = s.v_m_s + 0.5 * h * k2v;
    const Vec3 k3v = acceleration(f, s.r_m + 0.5 * h * k2r, k3r, t + 0.5 * h);
    const Vec3 k4r = s.v_m_s + h * k3v;
    const Vec3 k4v = acceleration(f, s.r_m + h * k3r, k4r, t + h);
    s.r_m += (h / 6.0) * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
    s.v_m_s += (h / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    // Project back onto the constraint manifold (rounding hygiene, O(h⁵) per step otherwise).
    s.r_m = f.radius_m * s.r_m.normalized();
    const Vec3 u = s.r_m.normalized();
    s.v_m_s -= s.v_m_s.dot(u) * u;
  }
  return s;
}

}  // namespace qusi::verification
