// The stable time step an element set implies (Sect. 5: small or thin elements "can greatly
// limit the time-step"). The estimate is the one `qusi run` refuses dt by, 1/ω_max over every
// bond and candidate collision (core/model/world.hpp contact_rate2, World::max_stiffness_rate2).
// The reference is the same estimate for a patch of regular hexagons at the local spacing, and
// the ratio of the two is the clean-up's target ([quality] min_dt_ratio) and the report's
// measure. The report evaluates the element file itself on the sphere through model::World;
// the clean-up, which works on plane polygons, uses own_rate2 below.
#pragma once

#include <span>
#include <vector>

#include "core/geom/types.hpp"
#include "core/model/element.hpp"

namespace qusi::meshgen {

/// A model::Element whose local outline is the plane polygon (counter-clockwise), moved so that
/// its area centroid is at the origin: the mass, inertia, levers and sides World derives from
/// it are those of the plane polygon.
model::Element plane_element(std::span<const geom::Vec2> poly, const model::Material& material,
                             model::ElementKind kind = model::ElementKind::ice);

/// 1/ω (s) of the centre element of seven regular hexagons of centre spacing h (one and its six
/// neighbours, bonded, on a sphere of radius_m), exactly as `qusi run` would estimate it. It is
/// proportional to h for a given material (bond and collision stiffness ∝ 1/h, widths ∝ h,
/// masses ∝ h², r²/I independent of h), so the class computes it once, at 1 km, and scales.
class HexagonReference {
 public:
  HexagonReference(const model::Material& material, double radius_m);
  double dt_s(double spacing_m) const noexcept { return dt_1km_s_ * spacing_m / 1000.0; }

 private:
  double dt_1km_s_ = 0.0;
};

/// The ω² (1/s²) an element is responsible for, from its own geometry: for each side, the bond
/// spring on that side with the element's own compliance 1/m + r²/I counted twice (for a
/// neighbour of the same compliance) — or, for a side on a coast, once against a wall of no
/// lever (the stiffest a coast element can make the bond); and a collision with a copy of
/// itself. Every contact of two elements has ω² ≤ the larger of their own_rate2 (ω² = k (c_a +
/// c_b) ≤ 2 k max(c_a, c_b), and k, a series spring, is at most that of the softer side paired
/// with itself or with a wall), so elements that all meet the target give a mesh that does.
enum class SideContact : char {
  ice,   ///< bonded to another (free) element
  wall,  ///< bonded to an immovable element (a coast, or a landfast piece)
  none,  ///< open water
};
/// wall_mean_side_m: the mean side of the coast elements near e (for the collision candidates
/// World counts with them: a wall of no apothem and that mean side, eq 19 and 26).
double own_rate2(const model::Element& e, const std::vector<SideContact>& sides,
                 double wall_mean_side_m);

}  // namespace qusi::meshgen
