// Basic value types of the geometric core. All lengths in metres, angles in radians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace qusi::geom {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// 2-D cross product (z component of a x b).
inline double cross(const Vec2& a, const Vec2& b) noexcept {
  return a.x() * b.y() - a.y() * b.x();
}

/// Rotate a 2-D vector by +90 degrees (counter-clockwise): J a with J = [[0,-1],[1,0]].
inline Vec2 perp(const Vec2& a) noexcept {
  return {-a.y(), a.x()};
}

/// Mean Earth radius, the default sphere radius (DESIGN.md "Conventions").
inline constexpr double kEarthRadius_m = 6.371e6;

inline constexpr double kPi = 3.14159265358979323846;

inline double deg_to_rad(double deg) noexcept {
  return deg * (kPi / 180.0);
}
inline double rad_to_deg(double rad) noexcept {
  return rad * (180.0 / kPi);
}

}  // namespace qusi::geom
