// Adapter to Box2D 2.4.1 for planar cross-checks (the only place that includes Box2D). Box2D works
// in single precision, with 0.01 m polygon skins, at most 8 vertices per polygon, and is tuned for
// bodies of 0.1-10 m; callers keep to that range.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>

#include "core/geom/polygon.hpp"

namespace qusi::verification {

using geom::Vec2;

struct Box2dMass {
  double area_m2;                  ///< mass at unit density
  Vec2 centroid_m;                 ///< centre of mass
  double polar_about_centroid_m4;  ///< Box2D's I (about the body origin) shifted to the centroid
};

/// Mass properties from b2PolygonShape::ComputeMass at unit density. Returns nullopt when Box2D
/// would refuse the polygon (more than 8 vertices, or vertices closer than its weld distance).
std::optional<Box2dMass> box2d_mass(geom::PolygonView poly);

struct Box2dManifold {
  int point_count = 0;
  Vec2 normal = Vec2::Zero();  ///< world normal from polygon A to polygon B
  std::array<Vec2, 2> points{Vec2::Zero(), Vec2::Zero()};  ///< world contact points
  std::array<double, 2> separations{0.0, 0.0};  ///< negative when penetrating (skins included)
};

/// b2CollidePolygons + b2WorldManifold for two polygons given in world coordinates (identity
/// transforms). nullopt when Box2D would refuse either polygon.
std::optional<Box2dManifold> box2d_collide(geom::PolygonView a, geom::PolygonView b);

/// A fixed pair of Box2D shapes, built once, so that a benchmark times Box2D's narrow phase alone
/// (bench/bench_contact.cpp sets it beside collision_force on the same pair).
class Box2dPolygonPair {
 public:
  /// nullopt when Box2D would refuse either polygon.
  static std::optional<Box2dPolygonPair> make(geom::PolygonView a, geom::PolygonView b);
  Box2dPolygonPair(Box2dPolygonPair&&) noexcept;
  Box2dPolygonPair& operator=(Box2dPolygonPair&&) noexcept;
  ~Box2dPolygonPair();

  /// b2CollidePolygons(A, identity, B, identity) into a b2Manifold; returns its point count.
  int collide() const noexcept;

 private:
  struct Shapes;
  explicit Box2dPolygonPair(std::unique_ptr<Shapes> shapes) noexcept;
  std::unique_ptr<Shapes> shapes_;
};

/// Box2D's polygon skin radius (b2_polygonRadius), m.
double box2d_polygon_radius_m();

}  // namespace qusi::verification
