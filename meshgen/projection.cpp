#include "meshgen/projection.hpp"

#include <proj.h>

#include <cmath>

#include "core/model/errors.hpp"
#include "core/model/toml_util.hpp"

namespace qusi::meshgen {

std::string_view to_string(ProjectionKind kind) noexcept {
  switch (kind) {
    case ProjectionKind::laea:
      return "laea";
    case ProjectionKind::stere:
      return "stere";
    case ProjectionKind::gnom:
      return "gnom";
  }
  return "?";
}

struct Projection::Impl {
  PJ_CONTEXT* ctx = nullptr;
  PJ* pj = nullptr;
  ~Impl() {
    if (pj) proj_destroy(pj);
    if (ctx) proj_context_destroy(ctx);
  }
};

Projection::Projection(ProjectionKind kind, double lon0_deg, double lat0_deg, double radius_m)
    : impl_(std::make_unique<Impl>()), kind_(kind), lon0_deg_(lon0_deg) {
  using model::toml_util::format_number;
  // A bare "+proj=..." definition is a conversion that takes radians (shared/PACKAGES.md). +R
  // puts it on the model's sphere rather than an ellipsoid.
  definition_ = "+proj=" + std::string(to_string(kind)) + " +lat_0=" + format_number(lat0_deg) +
                " +lon_0=" + format_number(lon0_deg) + " +R=" + format_number(radius_m) +
                " +x_0=0 +y_0=0 +units=m";
  impl_->ctx = proj_context_create();
  proj_log_level(impl_->ctx, PJ_LOG_NONE);  // the library never prints
  impl_->pj = proj_create(impl_->ctx, definition_.c_str());
  if (!impl_->pj) {
    throw InputError("projection '" + definition_ + "': PROJ refused it (" +
                     proj_context_errno_string(impl_->ctx, proj_context_errno(impl_->ctx)) +
                     "); allowed: a centre with lat in [-90, 90]");
  }
}

Projection::~Projection() = default;
Projection::Projection(Projection&&) noexcept = default;
Projection& Projection::operator=(Projection&&) noexcept = default;

geom::Vec2 Projection::forward_deg(double lon_deg, double lat_deg) const {
  PJ_COORD c = proj_coord(geom::deg_to_rad(lon_deg), geom::deg_to_rad(lat_deg), 0.0, 0.0);
  const PJ_COORD r = proj_trans(impl_->pj, PJ_FWD, c);
  if (!std::isfinite(r.xy.x) || !std::isfinite(r.xy.y)) {
    throw InputError("projection '" + definition_ + "': point (" + std::to_string(lon_deg) + ", " +
                     std::to_string(lat_deg) +
                     ") deg cannot be projected; allowed: points in the hemisphere around the "
                     "centre (gnomonic: less than 90 deg away)");
  }
  return {r.xy.x, r.xy.y};
}

void Projection::inverse_deg(const geom::Vec2& xy_m, double& lon_deg, double& lat_deg) const {
  PJ_COORD c = proj_coord(xy_m.x(), xy_m.y(), 0.0, 0.0);
  const PJ_COORD r = proj_trans(impl_->pj, PJ_INV, c);
  if (!std::isfinite(r.lp.lam) || !std::isfinite(r.lp.phi)) {
    // PROJ's oblique inverse takes asin of a value that rounds to just above 1 at a pole itself
    // (a box reaching 90 deg has the pole as a vertex): that point is the pole. 1e-6 m: far
    // below any element, far above the rounding of a forward projection (~1e-9 m).
    for (const double lat : {90.0, -90.0}) {
      PJ_COORD pc = proj_coord(0.0, geom::deg_to_rad(lat), 0.0, 0.0);
      const PJ_COORD q = proj_trans(impl_->pj, PJ_FWD, pc);
      if (std::isfinite(q.xy.x) && std::hypot(q.xy.x - xy_m.x(), q.xy.y - xy_m.y()) < 1e-6) {
        lon_deg = std::remainder(lon0_deg_, 360.0);  // in [-180, 180]
        if (lon_deg == -180.0) lon_deg = 180.0;
        lat_deg = lat;
        return;
      }
    }
    throw InputError("projection '" + definition_ + "': plane point (" + std::to_string(xy_m.x()) +
                     ", " + std::to_string(xy_m.y()) + ") m has no inverse");
  }
  lon_deg = geom::rad_to_deg(r.lp.lam);
  lat_deg = geom::rad_to_deg(r.lp.phi);
  if (lon_deg <= -180.0) lon_deg += 360.0;
  if (lon_deg > 180.0) lon_deg -= 360.0;
}

}  // namespace qusi::meshgen
