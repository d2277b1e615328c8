// The stable time step an element set implies (Sect. 5: small or thin elements "can greatly
// limit the time-step"). The estimate is the one `qusi run` refuses dt by, 1/ω_max with ω² of
// every contact from core/model/world.hpp's contact_rate2; here it is evaluated on the plane
// polygons during the clean-up, and compared with the same estimate for regular hexagons at the
// local spacing. That ratio is the clean-up's target ([quality] min_dt_ratio) and the report's
// measure; the report itself evaluates the element file on the sphere through model::World.
#pragma once

#include <span>
#include <vector>

#include "core/geom/types.hpp"
#include "core/model/element.hpp"
#include "core/model/params.hpp"

namespace qusi::meshgen {

/// A model::Element whose local outline is the plane polygon (counter-clockwise), moved so that
/// its area centroid is at the origin: the mass, inertia, levers and sides World derives from
/// it are those of the plane polygon.
model::Element plane_element(std::span<const geom::Vec2> poly, const model::Material& material,
                             model::ElementKind kind = model::ElementKind::ice);

/// ω² (1/s²) of a bond between side side_a of a and side side_b of b (the same side, seen from
/// each), with the bond parameters of a case that sets none: what World gives that bond.
double plane_bond_rate2(const model::Element& a, int side_a, bool a_free, const model::Element& b,
                        int side_b, bool b_free);

/// 1/ω (s) of the bond between two regular hexagons of centre spacing h_m: the limit a regular
/// lattice of that spacing has. Exactly proportional to h_m for a given material (k ∝ 1/h,
/// w_b ∝ h, m ∝ h², r²/I independent of h), which the tests check.
double hexagon_dt_s(double spacing_m, const model::Material& material);

}  // namespace qusi::meshgen
