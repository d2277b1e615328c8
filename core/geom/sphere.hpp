// Points on the sphere as unit vectors of the global frame (x towards lon 0 on the equator, y
// towards lon 90 E, z towards the north pole), and the local east/north/up frame. Angles in
// radians.
#pragma once

#include "core/geom/types.hpp"

namespace qusi::geom {

struct LonLat {
  double lon_rad = 0.0;  ///< longitude, radians east, in (-pi, pi]
  double lat_rad = 0.0;  ///< latitude, radians north, in [-pi/2, pi/2]
};

/// Unit vector of a longitude/latitude pair.
Vec3 unit_from_lonlat(LonLat p) noexcept;

/// Longitude/latitude of a non-zero vector (its length is ignored). At the poles lon = 0.
LonLat lonlat_from_unit(const Vec3& u) noexcept;

/// Central angle between two non-zero vectors, radians; accurate for tiny and near-antipodal
/// separations alike (atan2 of |a x b| and a.b, not acos).
double central_angle(const Vec3& a, const Vec3& b) noexcept;

/// Great-circle distance on a sphere of radius radius_m.
inline double great_circle_distance(const Vec3& a, const Vec3& b, double radius_m) noexcept {
  return radius_m * central_angle(a, b);
}

/// East/north/up frame at a unit vector, as the columns of a rotation matrix (global components).
/// At a pole, where east is undefined, the limit along longitude 0 is used: east = +y.
Mat3 east_north_up(const Vec3& unit) noexcept;

}  // namespace qusi::geom
