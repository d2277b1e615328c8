#include "core/model/element.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/geom/gnomonic.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"

namespace qusi::model {

std::string_view to_string(ElementKind kind) noexcept {
  switch (kind) {
    case ElementKind::ice:
      return "ice";
    case ElementKind::coast:
      return "coast";
    case ElementKind::control:
      return "control";
  }
  return "unknown";
}

double Element::area_m2() const noexcept {
  return geom::signed_area(vertices_m);
}

double Element::spin_inertia_kg_m2() const noexcept {
  return material.density_kg_m3 * material.thickness_m * geom::area_moments(vertices_m).polar_m4();
}

Mat3 Element::inertia_about_centre(double radius_m) const noexcept {
  const geom::AreaMoments am = geom::area_moments(vertices_m);
  const double rho_h = material.density_kg_m3 * material.thickness_m;
  const double m = rho_h * am.area_m2;
  Mat3 j;
  j << rho_h * am.ixx_m4 + m * radius_m * radius_m, -rho_h * am.ixy_m4, 0.0,  //
      -rho_h * am.ixy_m4, rho_h * am.iyy_m4 + m * radius_m * radius_m, 0.0,   //
      0.0, 0.0, rho_h * am.polar_m4();
  return j;
}

double Element::bounding_radius_m() const noexcept {
  return geom::max_vertex_distance(vertices_m, Vec2::Zero());
}

double Element::mean_apothem_m() const noexcept {
  return 2.0 * area_m2() / geom::perimeter(vertices_m);
}

Element make_element(std::span<const Vec3> vertex_units, double radius_m, ElementKind kind,
                     int group, const Material& material) {
  Element e;
  e.kind = kind;
  e.group = group;
  e.material = material;
  e.vertices_m.resize(vertex_units.size());

  Vec3 c = Vec3::Zero();
  for (const Vec3& v : vertex_units) c += v.normalized();
  c.normalize();
  // Fixed point: move the tangent point to the planar centroid of the projected outline. The
  // planar offset shrinks by a factor ~ (size/R)² per pass, so a handful of passes reach rounding.
  constexpr int kMaxPasses = 50;
  for (int pass = 0; pass < kMaxPasses; ++pass) {
    e.attitude0 = geom::initial_attitude(c);
    const Quat inv = e.attitude0.conjugate();
    for (std::size_t k = 0; k < vertex_units.size(); ++k) {
      e.vertices_m[k] = geom::gnomonic_forward(inv * vertex_units[k], radius_m);
    }
    const geom::AreaMoments am = geom::area_moments(e.vertices_m);
    const double size = std::sqrt(std::abs(am.area_m2));
    // Below max(1e-13 of the size, 16 R ε) the offset is rounding: the tangent point itself is
    // only known to ~R ε (1.4e-9 m on Earth), so further passes cannot improve it.
    const double floor =
        std::max(1e-13 * size, 16.0 * radius_m * std::numeric_limits<double>::epsilon());
    if (am.centroid_m.norm() <= floor || !std::isfinite(size)) break;
    c = e.attitude0 * geom::gnomonic_inverse(am.centroid_m, radius_m);
  }
  return e;
}

Vec3 vertex_unit(const Element& e, const Quat& p, int k, double radius_m) noexcept {
  return p * geom::gnomonic_inverse(e.vertices_m[k], radius_m);
}

Vec3 omega_from_velocity(const Quat& p, const Vec2& velocity_en_m_s, double spin_rad_s,
                         double radius_m) noexcept {
  const Mat3 enu = geom::east_north_up(geom::centroid_unit(p));
  const Vec3 v_global = velocity_en_m_s.x() * enu.col(0) + velocity_en_m_s.y() * enu.col(1);
  const Vec3 v_local = p.conjugate() * v_global;
  // V_local = R (Ω_y, −Ω_x) (DESIGN.md "Conventions").
  return {-v_local.y() / radius_m, v_local.x() / radius_m, spin_rad_s};
}

Vec2 velocity_en_from_omega(const Quat& p, const Vec3& omega_rad_s, double radius_m) noexcept {
  const Vec3 v_local(radius_m * omega_rad_s.y(), -radius_m * omega_rad_s.x(), 0.0);
  const Vec3 v_global = p * v_local;
  const Mat3 enu = geom::east_north_up(geom::centroid_unit(p));
  return {v_global.dot(enu.col(0)), v_global.dot(enu.col(1))};
}

}  // namespace qusi::model
