#include "core/geom/polygon.hpp"

#include <algorithm>
#include <cmath>

namespace qusi::geom {

double signed_area(PolygonView poly) noexcept {
  const std::size_t n = poly.size();
  if (n < 3) return 0.0;
  // Relative to the first vertex: shoelace terms stay small for polygons far from the origin.
  const Vec2 o = poly[0];
  double twice = 0.0;
  for (std::size_t i = 1; i + 1 < n; ++i) twice += cross(poly[i] - o, poly[i + 1] - o);
  return 0.5 * twice;
}

AreaMoments area_moments(PolygonView poly) noexcept {
  AreaMoments m;
  const std::size_t n = poly.size();
  if (n < 3) return m;
  const Vec2 o = poly[0];
  double a2 = 0.0;  // twice the area
  double sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;
  // Triangle fan from o: standard exact integrals of 1, x, y, x², y², xy over each triangle.
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Vec2 a = poly[i] - o;
    const Vec2 b = poly[i + 1] - o;
    const double c = cross(a, b);
    a2 += c;
    sx += c * (a.x() + b.x());
    sy += c * (a.y() + b.y());
    sxx += c * (a.x() * a.x() + a.x() * b.x() + b.x() * b.x());
    syy += c * (a.y() * a.y() + a.y() * b.y() + b.y() * b.y());
    sxy += c * (2.0 * a.x() * a.y() + a.x() * b.y() + b.x() * a.y() + 2.0 * b.x() * b.y());
  }
  const double area = 0.5 * a2;
  m.area_m2 = area;
  if (area == 0.0) {
    m.centroid_m = o;
    return m;
  }
  const Vec2 c_rel(sx / (6.0 * area), sy / (6.0 * area));
  // Moments about o, then shifted to the centroid (parallel-axis theorem).
  const double ixx_o = syy / 12.0;
  const double iyy_o = sxx / 12.0;
  const double ixy_o = sxy / 24.0;
  m.centroid_m = o + c_rel;
  m.ixx_m4 = ixx_o - area * c_rel.y() * c_rel.y();
  m.iyy_m4 = iyy_o - area * c_rel.x() * c_rel.x();
  m.ixy_m4 = ixy_o - area * c_rel.x() * c_rel.y();
  return m;
}

double perimeter(PolygonView poly) noexcept {
  const std::size_t n = poly.size();
  double s = 0.0;
  for (std::size_t i = 0; i < n; ++i) s += (poly[(i + 1) % n] - poly[i]).norm();
  return s;
}

double mean_side_length(PolygonView poly) noexcept {
  return poly.empty() ? 0.0 : perimeter(poly) / static_cast<double>(poly.size());
}

double max_vertex_distance(PolygonView poly, const Vec2& from) noexcept {
  double r2 = 0.0;
  for (const Vec2& v : poly) r2 = std::max(r2, (v - from).squaredNorm());
  return std::sqrt(r2);
}

std::string_view to_string(PolygonFault fault) noexcept {
  switch (fault) {
    case PolygonFault::none:
      return "ok";
    case PolygonFault::too_few_vertices:
      return "fewer than 3 vertices";
    case PolygonFault::too_many_vertices:
      return "more than 16 vertices";
    case PolygonFault::non_finite:
      return "non-finite (NaN or Inf) coordinate";
    case PolygonFault::duplicate_vertex:
      return "duplicate vertex";
    case PolygonFault::degenerate:
      return "degenerate (zero area or collinear vertices)";
    case PolygonFault::self_intersecting:
      return "self-intersecting";
    case PolygonFault::clockwise:
      return "clockwise (vertices must be counter-clockwise)";
    case PolygonFault::non_convex:
      return "non-convex";
  }
  return "unknown";
}

namespace {

// Proper or touching intersection of closed segments ab and cd.
bool segments_intersect(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d,
                        double eps) noexcept {
  const double d1 = cross(b - a, c - a);
  const double d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c);
  const double d4 = cross(d - c, b - c);
  const auto opposite = [eps](double s, double t) {
    return (s > eps && t < -eps) || (s < -eps && t > eps);
  };
  if (opposite(d1, d2) && opposite(d3, d4)) return true;
  const auto on_segment = [eps](const Vec2& p, const Vec2& q, const Vec2& r, double side) {
    // r collinear with pq and within its bounding box
    return std::abs(side) <= eps && r.x() >= std::min(p.x(), q.x()) - eps &&
           r.x() <= std::max(p.x(), q.x()) + eps && r.y() >= std::min(p.y(), q.y()) - eps &&
           r.y() <= std::max(p.y(), q.y()) + eps;
  };
  return on_segment(a, b, c, d1) || on_segment(a, b, d, d2) || on_segment(c, d, a, d3) ||
         on_segment(c, d, b, d4);
}

}  // namespace

PolygonCheck check_convex_polygon(PolygonView poly, double rel_tol, double angle_tol_rad) noexcept {
  const int n = static_cast<int>(poly.size());
  if (n < 3) return {PolygonFault::too_few_vertices, -1, -1};
  if (n > kMaxElementVertices) return {PolygonFault::too_many_vertices, -1, -1};
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(poly[i].x()) || !std::isfinite(poly[i].y())) {
      return {PolygonFault::non_finite, i, -1};
    }
  }
  double diameter = 0.0;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) diameter = std::max(diameter, (poly[i] - poly[j]).norm());
  }
  const double dup = rel_tol * diameter;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if ((poly[i] - poly[j]).norm() <= dup) return {PolygonFault::duplicate_vertex, i, j};
    }
  }
  if (std::abs(signed_area(poly)) <= rel_tol * diameter * diameter) {
    return {PolygonFault::degenerate, -1, -1};
  }
  // Non-adjacent sides must not touch (a bow-tie, or a polygon that winds twice).
  const double seg_eps = rel_tol * diameter * diameter;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // adjacent through the closing side
      if (segments_intersect(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n], seg_eps)) {
        return {PolygonFault::self_intersecting, i, j};
      }
    }
  }
  // Turning angle at every vertex: all left turns for a convex counter-clockwise polygon.
  int left = 0, right = 0, first_right = -1;
  for (int i = 0; i < n; ++i) {
    const Vec2 e0 = poly[i] - poly[(i + n - 1) % n];
    const Vec2 e1 = poly[(i + 1) % n] - poly[i];
    const double s = cross(e0, e1) / (e0.norm() * e1.norm());  // sin of the turning angle
    if (std::abs(s) <= angle_tol_rad) {                        // straight angle or a spike
      return {PolygonFault::degenerate, i, -1};
    }
    if (s > 0.0) {
      ++left;
    } else {
      ++right;
      if (first_right < 0) first_right = i;
    }
  }
  if (right == n) return {PolygonFault::clockwise, -1, -1};
  if (right > 0) {
    // A simple polygon with mixed turns is non-convex; report a reflex vertex of the dominant
    // orientation so the message points at the right corner.
    if (signed_area(poly) < 0.0) return {PolygonFault::clockwise, -1, -1};
    return {PolygonFault::non_convex, first_right, -1};
  }
  return {};
}

}  // namespace qusi::geom
