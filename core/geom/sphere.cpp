#include "core/geom/sphere.hpp"

#include <cmath>

namespace qusi::geom {

Vec3 unit_from_lonlat(LonLat p) noexcept {
  const double cl = std::cos(p.lat_rad);
  return {cl * std::cos(p.lon_rad), cl * std::sin(p.lon_rad), std::sin(p.lat_rad)};
}

LonLat lonlat_from_unit(const Vec3& u) noexcept {
  const double horizontal = std::hypot(u.x(), u.y());
  LonLat out;
  out.lat_rad = std::atan2(u.z(), horizontal);
  out.lon_rad = horizontal > 0.0 ? std::atan2(u.y(), u.x()) : 0.0;
  return out;
}

double central_angle(const Vec3& a, const Vec3& b) noexcept {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

Mat3 east_north_up(const Vec3& unit) noexcept {
  const Vec3 up = unit.normalized();
  const double horizontal = std::hypot(up.x(), up.y());
  // Below this the east direction is numerically undefined (within ~1e-9 m of a pole on Earth).
  constexpr double kPoleTolerance = 1e-15;
  Vec3 east = horizontal > kPoleTolerance ? Vec3(-up.y() / horizontal, up.x() / horizontal, 0.0)
                                          : Vec3(0.0, 1.0, 0.0);
  const Vec3 north = up.cross(east);
  Mat3 m;
  m.col(0) = east;
  m.col(1) = north;
  m.col(2) = up;
  return m;
}

}  // namespace qusi::geom
