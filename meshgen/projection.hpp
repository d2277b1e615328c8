// The map projection of the planar work (Sect. 5, Fig. 5a and 5e): a projection on the model's
// sphere, centred on the domain, with its exact inverse. Only projection.cpp includes PROJ.
//
// Kinds: Lambert azimuthal equal-area ("laea", the default: planar areas are areas on the
// sphere, so element areas and the coverage sum keep their meaning), polar/oblique stereographic
// ("stere", conformal: angles and element shapes are kept) and gnomonic ("gnom": straight lines
// are great circles, so a planar convex polygon is exactly the spherical one). All are azimuthal
// and centred on (lon0, lat0), which keeps distortion smallest near the domain.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "core/geom/types.hpp"

namespace qusi::meshgen {

enum class ProjectionKind { laea, stere, gnom };

std::string_view to_string(ProjectionKind kind) noexcept;

class Projection {
 public:
  /// Centre in degrees (file boundary); radius of the model sphere in metres.
  Projection(ProjectionKind kind, double lon0_deg, double lat0_deg, double radius_m);
  ~Projection();
  Projection(Projection&&) noexcept;
  Projection& operator=(Projection&&) noexcept;

  /// Plane coordinates (m) of a point given in degrees.
  geom::Vec2 forward_deg(double lon_deg, double lat_deg) const;
  /// Degrees (lon in (-180, 180], lat in [-90, 90]) of a plane point.
  void inverse_deg(const geom::Vec2& xy_m, double& lon_deg, double& lat_deg) const;

  /// The PROJ definition in use (for reports).
  const std::string& definition() const noexcept { return definition_; }
  ProjectionKind kind() const noexcept { return kind_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string definition_;
  ProjectionKind kind_;
  double lon0_deg_ = 0.0;  ///< the longitude given to a pole (any is right there)
};

}  // namespace qusi::meshgen
