#include "meshgen/timestep.hpp"

#include <cmath>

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

double plane_bond_rate2(const model::Element& a, int side_a, bool a_free, const model::Element& b,
                        int side_b, bool b_free) {
  // Body data on a sphere so large that the plane is the element's tangent plane; only mass,
  // spin inertia and bounding radius enter contact_rate2, none of which depend on the radius.
  constexpr double kRadius_m = 6.371e6;
  const model::BodyData ba = model::derive_body(a, model::Equations::paper, kRadius_m);
  const model::BodyData bb = model::derive_body(b, model::Equations::paper, kRadius_m);
  const contact::BondSpec s = model::bond_spec_between(a, side_a, b, side_b, model::BondParams{});
  return model::contact_rate2(model::bond_rate_stiffness_N_m(s), ba, a_free, bb, b_free);
}

double hexagon_dt_s(double spacing_m, const model::Material& material) {
  // Two regular hexagons of side s = h/√3 sharing a side; in each, the shared side is side 0.
  const double s = spacing_m / std::sqrt(3.0);
  std::vector<geom::Vec2> hex;
  for (int k = 0; k < 6; ++k) {
    const double a = (k - 0.5) * M_PI / 3.0;  // side 0 (vertices 0 -> 1) faces +x
    hex.push_back(s * geom::Vec2(std::cos(a), std::sin(a)));
  }
  std::vector<geom::Vec2> other;
  for (int k = 0; k < 6; ++k) other.push_back(hex[(k + 3) % 6]);  // side 0 faces -x
  const model::Element a = plane_element(hex, material);
  const model::Element b = plane_element(other, material);
  return 1.0 / std::sqrt(plane_bond_rate2(a, 0, true, b, 0, true));
}

}  // namespace qusi::meshgen
