#include "meshgen/timestep.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "contact/stiffness.hpp"
#include "core/geom/polygon.hpp"
#include "core/model/world.hpp"

namespace qusi::meshgen {

model::Element plane_element(std::span<const geom::Vec2> poly, const model::Material& material,
                             model::ElementKind kind) {
  model::Element e;
  e.kind = kind;
  e.material = material;
  const geom::Vec2 c = geom::area_moments(poly).centroid_m;
  e.vertices_m.reserve(poly.size());
  for (const geom::Vec2& p : poly) e.vertices_m.push_back(p - c);
  return e;
}

HexagonReference::HexagonReference(const model::Material& material, double radius_m) {
  // Seven hexagons of side s = h/√3 around (lon, lat) = (0, 0), in the tangent plane there
  // (gnomonic: x east, y north), every vertex computed once from its lattice position so that
  // neighbours share vertices exactly and bond. Pointy-top hexagons: centres at axial (q, r).
  constexpr double h = 1000.0;
  const double s = h / std::sqrt(3.0);
  const auto centre = [&](int q, int r) {
    return geom::Vec2(h * (q + 0.5 * r), h * 0.5 * std::sqrt(3.0) * r);
  };
  const auto unit = [&](const geom::Vec2& p) {
    return geom::Vec3(1.0, p.x() / radius_m, p.y() / radius_m).normalized();
  };
  const int axial[7][2] = {{0, 0}, {1, 0}, {0, 1}, {-1, 1}, {-1, 0}, {0, -1}, {1, -1}};
  model::WorldSpec ws;
  for (const auto& a : axial) {
    const geom::Vec2 c = centre(a[0], a[1]);
    std::vector<geom::Vec3> v;
    for (int k = 0; k < 6; ++k) {
      const double ang = (30.0 + 60.0 * k) * M_PI / 180.0;
      // Rounded to a 1e-6 m grid, so that the vertex two hexagons share is one value.
      geom::Vec2 p = c + s * geom::Vec2(std::cos(ang), std::sin(ang));
      p = (p * 1e6).array().round() / 1e6;
      v.push_back(unit(p));
    }
    ws.elements.push_back(model::make_element(v, radius_m, model::ElementKind::ice, 0, material));
  }
  ws.params.planet.radius_m = radius_m;
  const model::World world(std::move(ws));
  if (world.bonds().size() != 12) {
    throw std::logic_error("HexagonReference: the seven hexagons did not bond (12 bonds)");
  }
  dt_1km_s_ = 1.0 / std::sqrt(world.element_stiffness_rate2()[0]);
}

double own_rate2(const model::Element& e, const std::vector<SideContact>& sides,
                 double wall_mean_side_m) {
  constexpr double kRadius_m = 6.371e6;  // only mass, spin inertia and bounding radius are used
  const model::BodyData b = model::derive_body(e, model::Equations::paper, kRadius_m);
  const double c = 1.0 / b.mass_kg + b.bounding_radius_m * b.bounding_radius_m /
                                         b.spin_inertia_kg_m2;  // compliance, 1/kg
  const double et = e.material.youngs_modulus_Pa * e.material.thickness_m;
  const double gt = e.material.shear_modulus_Pa * e.material.thickness_m;
  const std::size_t n = e.vertices_m.size();
  double w2 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (sides[k] == SideContact::none) continue;
    const bool wall = sides[k] == SideContact::wall;
    const geom::Vec2& a = e.vertices_m[k];
    const geom::Vec2& d = e.vertices_m[(k + 1) % n];
    const double lever = (0.5 * (a + d)).norm();
    const double width = (d - a).norm();
    // eq 9-10 with the same side on both ends (k = E t / 2d), or a wall of no lever (E t / d).
    const double self = std::max(contact::series_stiffness(et, 1.0, lever, et, 1.0, lever),
                                 contact::series_stiffness(gt, 1.0, lever, gt, 1.0, lever));
    const double spring = wall ? 2.0 * self * width : self * width;
    w2 = std::max(w2, spring * (wall ? c : 2.0 * c));
  }
  // eq 19 with A = δ b_w against a copy of itself (k* from the mean apothem, eq 26's mean side).
  const contact::CollisionSpec cs =
      contact::make_collision_spec(b.collision_side, b.collision_side);
  w2 = std::max(w2, model::collision_rate_stiffness_N_m(cs) * 2.0 * c);
  // Against a wall: k* of a side with no lever is E t / apothem, and the mean side is the
  // pair's (eq 26); the wall is immovable, so e's compliance counts once.
  if (std::find(sides.begin(), sides.end(), SideContact::wall) != sides.end()) {
    const double k_wall = et / b.collision_side.mean_apothem_m;
    w2 = std::max(w2, k_wall * 0.5 * (b.collision_side.mean_side_m + wall_mean_side_m) * c);
  }
  return w2;
}

}  // namespace qusi::meshgen
