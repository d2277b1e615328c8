// Elements: convex polygons on the sphere (Sect. 2.1 step 1). An element owns its static
// properties; its moving state (attitude, angular velocity) lives in the world state. Mass and
// inertia are derived from the outline and material, never stored twice.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "core/geom/polygon.hpp"
#include "core/geom/types.hpp"

namespace qusi::model {

using geom::Mat3;
using geom::Quat;
using geom::Vec2;
using geom::Vec3;

/// Element roles (Sect. 2.1, 2.5).
enum class ElementKind : std::uint8_t {
  ice,      ///< free floe element
  coast,    ///< immovable boundary element
  control,  ///< stress-controlled boundary element (Sect. 2.5)
};

std::string_view to_string(ElementKind kind) noexcept;

struct Material {
  double thickness_m = 1.0;          ///< h
  double density_kg_m3 = 900.0;      ///< ρ_i
  double youngs_modulus_Pa = 1.0e9;  ///< E (eq 6)
  double shear_modulus_Pa = 3.85e8;  ///< G (eq 7); E / (2 (1 + 0.3))
};

struct Element {
  ElementKind kind = ElementKind::ice;
  int group = 0;  ///< group / floe label (Sect. 2.1)
  Material material;
  /// Vertices in metres in the element's own tangent plane (gnomonic coordinates), counter-
  /// clockwise, with the area centroid at the origin.
  std::vector<Vec2> vertices_m;
  /// Attitude at t = 0 (local -> global, see core/geom/quaternion.hpp).
  Quat attitude0 = Quat::Identity();
  /// Body-frame angular velocity at t = 0, rad/s (from the file's initial velocity and spin).
  Vec3 omega0_rad_s = Vec3::Zero();

  geom::PolygonView outline() const noexcept { return vertices_m; }
  double area_m2() const noexcept;
  double mass_kg() const noexcept {
    return material.density_kg_m3 * material.thickness_m * area_m2();
  }
  /// Moment of inertia about the radial axis through the centroid, kg m² (the I of eq 37).
  double spin_inertia_kg_m2() const noexcept;
  /// Full inertia tensor about the sphere's centre in the local frame, kg m²: the lamina's
  /// central tensor plus m R² diag(1, 1, 0) (DESIGN.md "Two formulations").
  Mat3 inertia_about_centre(double radius_m) const noexcept;
  /// Radius of the bounding disk about the centroid, m (Sect. 2.1 step 4).
  double bounding_radius_m() const noexcept;
  /// Mean side length, m (one half of eq 26).
  double mean_side_m() const noexcept { return geom::mean_side_length(vertices_m); }
  /// Mean apothem 2A/P, m: the element's centroid-to-side distance for collision stiffness
  /// (exactly the apothem for a regular polygon; see contact/collision.hpp).
  double mean_apothem_m() const noexcept;
};

/// Build an element from its vertices on the sphere (unit vectors, counter-clockwise seen from
/// outside). The centroid is the point whose tangent plane puts the planar area centroid of the
/// gnomonic outline at the origin (found by fixed-point iteration, converged to rounding), the
/// attitude is eq 38-40 at that point, and the local vertices are the gnomonic coordinates.
Element make_element(std::span<const Vec3> vertex_units, double radius_m, ElementKind kind,
                     int group, const Material& material);

/// Global unit vector of local vertex k of an element at attitude p.
Vec3 vertex_unit(const Element& e, const Quat& p, int k, double radius_m) noexcept;

/// Body-frame angular velocity that gives a centroid velocity (east, north, m/s) and a spin
/// (rad/s, counter-clockwise seen from above) for an element at attitude p.
Vec3 omega_from_velocity(const Quat& p, const Vec2& velocity_en_m_s, double spin_rad_s,
                         double radius_m) noexcept;

/// Centroid velocity (east, north, m/s) of an element at attitude p with body rates Ω.
Vec2 velocity_en_from_omega(const Quat& p, const Vec3& omega_rad_s, double radius_m) noexcept;

}  // namespace qusi::model
