#include "verification/box2d_crosscheck.hpp"

#include <box2d/box2d.h>

#include <utility>
#include <vector>

namespace qusi::verification {
namespace {

// Debian's Box2D keeps its assertions on: b2PolygonShape::Set aborts on more than
// b2_maxPolygonVertices points or on points it welds together. Check both before calling it.
bool box2d_accepts(geom::PolygonView poly) {
  const int n = static_cast<int>(poly.size());
  if (n < 3 || n > b2_maxPolygonVertices) return false;
  const double weld = 0.5 * static_cast<double>(b2_linearSlop);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      if ((poly[i] - poly[j]).squaredNorm() < 4.0 * weld * weld) return false;
    }
  }
  return true;
}

b2PolygonShape to_shape(geom::PolygonView poly) {
  std::vector<b2Vec2> pts;
  pts.reserve(poly.size());
  for (const Vec2& v : poly) pts.emplace_back(static_cast<float>(v.x()), static_cast<float>(v.y()));
  b2PolygonShape s;
  s.Set(pts.data(), static_cast<int32>(pts.size()));
  return s;
}

Vec2 to_vec(const b2Vec2& v) {
  return {static_cast<double>(v.x), static_cast<double>(v.y)};
}

}  // namespace

std::optional<Box2dMass> box2d_mass(geom::PolygonView poly) {
  if (!box2d_accepts(poly)) return std::nullopt;
  const b2PolygonShape s = to_shape(poly);
  b2MassData md;
  s.ComputeMass(&md, 1.0f);
  Box2dMass out;
  out.area_m2 = static_cast<double>(md.mass);
  out.centroid_m = to_vec(md.center);
  // ComputeMass reports I about the body origin: shift to the centroid (parallel axes).
  out.polar_about_centroid_m4 =
      static_cast<double>(md.I) - out.area_m2 * out.centroid_m.squaredNorm();
  return out;
}

std::optional<Box2dManifold> box2d_collide(geom::PolygonView a, geom::PolygonView b) {
  if (!box2d_accepts(a) || !box2d_accepts(b)) return std::nullopt;
  const b2PolygonShape sa = to_shape(a);
  const b2PolygonShape sb = to_shape(b);
  b2Transform identity;
  identity.SetIdentity();
  b2Manifold m;
  b2CollidePolygons(&m, &sa, identity, &sb, identity);
  Box2dManifold out;
  out.point_count = m.pointCount;
  if (m.pointCount == 0) return out;
  b2WorldManifold wm;
  wm.Initialize(&m, identity, sa.m_radius, identity, sb.m_radius);
  out.normal = to_vec(wm.normal);
  for (int i = 0; i < m.pointCount; ++i) {
    out.points[i] = to_vec(wm.points[i]);
    out.separations[i] = static_cast<double>(wm.separations[i]);
  }
  return out;
}

struct Box2dPolygonPair::Shapes {
  b2PolygonShape a, b;
  b2Transform identity;
};

Box2dPolygonPair::Box2dPolygonPair(std::unique_ptr<Shapes> shapes) noexcept
    : shapes_(std::move(shapes)) {}
Box2dPolygonPair::Box2dPolygonPair(Box2dPolygonPair&&) noexcept = default;
Box2dPolygonPair& Box2dPolygonPair::operator=(Box2dPolygonPair&&) noexcept = default;
Box2dPolygonPair::~Box2dPolygonPair() = default;

std::optional<Box2dPolygonPair> Box2dPolygonPair::make(geom::PolygonView a, geom::PolygonView b) {
  if (!box2d_accepts(a) || !box2d_accepts(b)) return std::nullopt;
  auto shapes = std::make_unique<Shapes>();
  shapes->a = to_shape(a);
  shapes->b = to_shape(b);
  shapes->identity.SetIdentity();
  return Box2dPolygonPair(std::move(shapes));
}

int Box2dPolygonPair::collide() const noexcept {
  b2Manifold m;
  b2CollidePolygons(&m, &shapes_->a, shapes_->identity, &shapes_->b, shapes_->identity);
  return m.pointCount;
}

double box2d_polygon_radius_m() {
  return static_cast<double>(b2_polygonRadius);
}

}  // namespace qusi::verification
