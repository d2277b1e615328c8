// Convex polygons in a plane: mass properties, side lengths (eq 26), validation.
//
// Polygons are spans of vertices, counter-clockwise, with no repeated closing vertex. Elements
// have at most kMaxElementVertices vertices so that narrow-phase work runs in fixed buffers.
#pragma once

#include <span>
#include <string_view>

#include "core/geom/types.hpp"

namespace qusi::geom {

inline constexpr int kMaxElementVertices = 16;

using PolygonView = std::span<const Vec2>;

/// Area and second moments of a polygon (a uniform lamina of unit areal density).
struct AreaMoments {
  double area_m2 = 0.0;  ///< signed: positive for counter-clockwise vertices
  Vec2 centroid_m = Vec2::Zero();
  double ixx_m4 = 0.0;  ///< ∫ (y - cy)² dA
  double iyy_m4 = 0.0;  ///< ∫ (x - cx)² dA
  double ixy_m4 = 0.0;  ///< ∫ (x - cx)(y - cy) dA
  /// Polar moment about the centroid, ∫ r² dA.
  double polar_m4() const noexcept { return ixx_m4 + iyy_m4; }
};

/// Signed area by the shoelace formula (positive when counter-clockwise).
double signed_area(PolygonView poly) noexcept;

/// Area, centroid and central second moments, computed about the first vertex for accuracy.
AreaMoments area_moments(PolygonView poly) noexcept;

/// Sum of side lengths.
double perimeter(PolygonView poly) noexcept;

/// Mean side length of one polygon: (s_1 + ... + s_n) / n, one half of eq 26.
double mean_side_length(PolygonView poly) noexcept;

/// eq 26: s̄ = ½ (mean side of P + mean side of Q).
inline double pair_mean_side_length(PolygonView p, PolygonView q) noexcept {
  return 0.5 * (mean_side_length(p) + mean_side_length(q));
}

/// Largest distance from a point to any vertex (the bounding-disk radius about that point).
double max_vertex_distance(PolygonView poly, const Vec2& from) noexcept;

/// What is wrong with a polygon, in the order the checks run.
enum class PolygonFault {
  none,
  too_few_vertices,   ///< fewer than 3
  too_many_vertices,  ///< more than kMaxElementVertices
  non_finite,         ///< a NaN or infinite coordinate
  duplicate_vertex,   ///< two vertices closer than the tolerance
  degenerate,         ///< (near) zero area, or a vertex collinear with its neighbours
  self_intersecting,  ///< two non-adjacent sides cross
  clockwise,          ///< convex but ordered clockwise
  non_convex,         ///< a reflex (interior angle > 180°) vertex
};

struct PolygonCheck {
  PolygonFault fault = PolygonFault::none;
  int vertex = -1;  ///< the offending vertex (or first vertex of the offending side), if any
  int other = -1;   ///< the second vertex or side involved, if any
  bool ok() const noexcept { return fault == PolygonFault::none; }
};

std::string_view to_string(PolygonFault fault) noexcept;

/// Validate a polygon as an element outline: finite, 3..kMaxElementVertices distinct vertices,
/// simple, counter-clockwise and strictly convex. Tolerances are relative to the polygon's size:
/// vertices closer than rel_tol * diameter are duplicates; a vertex whose turning angle is below
/// angle_tol_rad is collinear.
PolygonCheck check_convex_polygon(PolygonView poly, double rel_tol = 1e-9,
                                  double angle_tol_rad = 1e-9) noexcept;

}  // namespace qusi::geom
