// Gnomonic projection to and from an element's tangent plane (Sect. 4.3, eq 47-48).
//
// A point is given in a tangent frame whose z axis is the plane's outward radial direction. The
// projection takes the ray from the sphere's centre through the point to where it meets the plane
// z = R: (x, y) = R (X/Z, Y/Z). Great circles map to straight lines, which is why convex spherical
// polygons stay convex in every element's plane.
#pragma once

#include <cmath>

#include "core/geom/types.hpp"

namespace qusi::geom {

/// Project a point (any non-zero length, Z > 0) in tangent-frame components onto the plane z = R.
inline Vec2 gnomonic_forward(const Vec3& point_local, double radius_m) noexcept {
  return {radius_m * point_local.x() / point_local.z(),
          radius_m * point_local.y() / point_local.z()};
}

/// Unit vector (tangent-frame components) of the plane point (x, y) on the plane z = R.
inline Vec3 gnomonic_inverse(const Vec2& plane_m, double radius_m) noexcept {
  return Vec3(plane_m.x(), plane_m.y(), radius_m).normalized();
}

/// eq 47: radial scale of the projection, d r_g / d r_o, at great-circle distance r_o from the
/// tangent point.
inline double gnomonic_radial_scale(double r_o_m, double radius_m) noexcept {
  const double c = std::cos(r_o_m / radius_m);
  return 1.0 / (c * c);
}

/// eq 48: transverse scale of the projection, d p_g / d p_o, at distance r_o.
inline double gnomonic_transverse_scale(double r_o_m, double radius_m) noexcept {
  return 1.0 / std::cos(r_o_m / radius_m);
}

}  // namespace qusi::geom
