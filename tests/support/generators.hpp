// RapidCheck generators shared by the property and cross-check tests: uniform numbers, random
// convex polygons (metre and kilometre scale), rigid motions, unit quaternions, points on the
// sphere, and bonded patches of elements on the sphere.
//
// Every generator draws at full range whatever RapidCheck's size parameter is (rc::gen::resize),
// so the first cases are as varied as the last; shrinking still moves towards the lower bounds.
// Polygons are strictly convex and counter-clockwise by construction (vertices at sorted angles on
// an ellipse, no two closer in angle than 0.4 of the mean spacing), so they pass
// geom::check_convex_polygon and stay well-conditioned.
#pragma once

#include <rapidcheck.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <ostream>
#include <vector>

#include "core/geom/polygon.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sphere.hpp"
#include "core/geom/types.hpp"

namespace qusi::testing {

using geom::Quat;
using geom::Vec2;
using geom::Vec3;

/// Uniform double in [lo, hi] on a grid of 2^40 steps (fine enough for every use here).
inline rc::Gen<double> gen_uniform(double lo, double hi) {
  constexpr std::int64_t kSteps = std::int64_t{1} << 40;
  return rc::gen::map(rc::gen::resize(100, rc::gen::inRange<std::int64_t>(0, kSteps + 1)),
                      [lo, hi](std::int64_t k) {
                        return lo +
                               (hi - lo) * (static_cast<double>(k) / static_cast<double>(kSteps));
                      });
}

/// Uniform integer in [lo, hi] (both included).
inline rc::Gen<int> gen_int(int lo, int hi) {
  return rc::gen::resize(100, rc::gen::inRange(lo, hi + 1));
}

/// A strictly convex counter-clockwise polygon with n_min..n_max vertices: sorted jittered angles
/// on an ellipse with semi-axes in [0.5, 2] scale_m, turned by a random angle and centred within
/// offset_m of the origin.
inline rc::Gen<std::vector<Vec2>> gen_convex_polygon(double scale_m, double offset_m, int n_min = 3,
                                                     int n_max = 8) {
  return rc::gen::mapcat(gen_int(n_min, n_max), [=](int n) {
    return rc::gen::apply(
        [n, scale_m](double a, double b, double turn, double phase, double cx, double cy,
                     const std::vector<double>& jitter) {
          const double step = 2.0 * geom::kPi / n;
          const double c = std::cos(turn), s = std::sin(turn);
          std::vector<Vec2> poly(static_cast<std::size_t>(n));
          for (int k = 0; k < n; ++k) {
            const double t = phase + step * (k + 0.3 * jitter[static_cast<std::size_t>(k)]);
            const Vec2 e(a * scale_m * std::cos(t), b * scale_m * std::sin(t));
            poly[static_cast<std::size_t>(k)] =
                Vec2(cx + c * e.x() - s * e.y(), cy + s * e.x() + c * e.y());
          }
          return poly;
        },
        gen_uniform(0.5, 2.0), gen_uniform(0.5, 2.0), gen_uniform(-geom::kPi, geom::kPi),
        gen_uniform(0.0, 2.0 * geom::kPi), gen_uniform(-offset_m, offset_m),
        gen_uniform(-offset_m, offset_m),
        rc::gen::container<std::vector<double>>(static_cast<std::size_t>(n),
                                                gen_uniform(-1.0, 1.0)));
  });
}

/// Metre-scale convex polygons (3..8 vertices, semi-axes 0.5..2 m, centre within 1 m).
inline rc::Gen<std::vector<Vec2>> gen_convex_polygon_m() {
  return gen_convex_polygon(1.0, 1.0);
}

/// Kilometre-scale convex polygons (3..8 vertices, semi-axes 0.5..2 km, centre within 1 km).
inline rc::Gen<std::vector<Vec2>> gen_convex_polygon_km() {
  return gen_convex_polygon(1.0e3, 1.0e3);
}

/// A rigid motion of the plane: rotation about the origin, then a shift.
struct RigidMotion2 {
  double angle_rad = 0.0;
  Vec2 shift_m = Vec2::Zero();
  Vec2 apply(const Vec2& x) const {
    const double c = std::cos(angle_rad), s = std::sin(angle_rad);
    return Vec2(c * x.x() - s * x.y(), s * x.x() + c * x.y()) + shift_m;
  }
  std::vector<Vec2> apply(const std::vector<Vec2>& poly) const {
    std::vector<Vec2> out;
    out.reserve(poly.size());
    for (const Vec2& v : poly) out.push_back(apply(v));
    return out;
  }
};

/// Rotation by any angle and a shift of up to shift_scale_m in each coordinate.
inline rc::Gen<RigidMotion2> gen_rigid_motion(double shift_scale_m) {
  return rc::gen::apply(
      [](double angle, double x, double y) {
        return RigidMotion2{angle, Vec2(x, y)};
      },
      gen_uniform(-geom::kPi, geom::kPi), gen_uniform(-shift_scale_m, shift_scale_m),
      gen_uniform(-shift_scale_m, shift_scale_m));
}

/// Unit quaternion uniform on SO(3) (Shoemake's subgroup algorithm).
inline rc::Gen<Quat> gen_unit_quaternion() {
  return rc::gen::apply(
      [](double u1, double u2, double u3) {
        const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
        const double t2 = 2.0 * geom::kPi * u2, t3 = 2.0 * geom::kPi * u3;
        return Quat(a * std::sin(t2), a * std::cos(t2), b * std::sin(t3), b * std::cos(t3))
            .normalized();
      },
      gen_uniform(0.0, 1.0), gen_uniform(0.0, 1.0), gen_uniform(0.0, 1.0));
}

/// Point uniform on the unit sphere.
inline rc::Gen<Vec3> gen_unit_vector() {
  return rc::gen::apply(
      [](double z, double phi) {
        const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
        return Vec3(r * std::cos(phi), r * std::sin(phi), z);
      },
      gen_uniform(-1.0, 1.0), gen_uniform(-geom::kPi, geom::kPi));
}

/// Where a patch of elements is centred: anywhere, on the antimeridian, or at or near a pole.
enum class PatchSite { anywhere, antimeridian, north_pole, near_south_pole };

/// A bonded patch: nx x ny quadrilaterals from a lattice of spacing spacing_m on the tangent plane
/// at `centre`, nodes jittered by up to 0.15 spacing (quads stay strictly convex), mapped to the
/// sphere by the inverse gnomonic projection. Shared corners are the same unit vectors. Element
/// (ix, iy) is index iy * nx + ix; its side 0 runs along the bottom, 1 right, 2 top, 3 left.
struct Patch {
  int nx = 0, ny = 0;
  double spacing_m = 0.0;
  std::vector<std::vector<Vec3>> elements;  ///< vertex unit vectors, counter-clockwise
  /// Lattice bonds: horizontal neighbours share (side 1, side 3), vertical (side 2, side 0).
  int expected_bonds() const { return (nx - 1) * ny + nx * (ny - 1); }
};

inline Patch make_patch(const Vec3& centre, double spacing_m, int nx, int ny,
                        const std::vector<Vec2>& jitter, double radius_m) {
  const geom::Mat3 enu = geom::east_north_up(centre);
  Patch p;
  p.nx = nx;
  p.ny = ny;
  p.spacing_m = spacing_m;
  const auto node = [&](int i, int j) {
    const Vec2 jt = jitter[static_cast<std::size_t>(j * (nx + 1) + i)];
    const double x = (i - 0.5 * nx + 0.15 * jt.x()) * spacing_m;
    const double y = (j - 0.5 * ny + 0.15 * jt.y()) * spacing_m;
    return (x * enu.col(0) + y * enu.col(1) + radius_m * enu.col(2)).normalized().eval();
  };
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      p.elements.push_back(
          {node(ix, iy), node(ix + 1, iy), node(ix + 1, iy + 1), node(ix, iy + 1)});
    }
  }
  return p;
}

inline rc::Gen<Vec3> gen_patch_centre(PatchSite site) {
  switch (site) {
    case PatchSite::antimeridian:
      return rc::gen::map(gen_uniform(-1.2, 1.2), [](double lat) {
        return geom::unit_from_lonlat({geom::kPi, lat});
      });
    case PatchSite::north_pole:
      return rc::gen::just(Vec3(Vec3::UnitZ()));
    case PatchSite::near_south_pole:
      return rc::gen::apply(
          [](double lon, double colat) {
            return geom::unit_from_lonlat({lon, -0.5 * geom::kPi + colat});
          },
          gen_uniform(-geom::kPi, geom::kPi), gen_uniform(0.0, 1e-4));
    case PatchSite::anywhere:
      break;
  }
  return gen_unit_vector();
}

/// A patch of 1..5 x 1..5 elements of spacing 10 m .. 5 km at the given kind of site.
inline rc::Gen<Patch> gen_patch(PatchSite site, double radius_m) {
  return rc::gen::mapcat(rc::gen::pair(gen_int(1, 5), gen_int(1, 5)), [=](std::pair<int, int> n) {
    const int nx = n.first, ny = n.second;
    return rc::gen::apply(
        [=](const Vec3& centre, double log_spacing, const std::vector<Vec2>& jitter) {
          return make_patch(centre, std::pow(10.0, log_spacing), nx, ny, jitter, radius_m);
        },
        gen_patch_centre(site), gen_uniform(1.0, std::log10(5.0e3)),
        // Not shrunk: shrinking 2 (nx+1)(ny+1) jitter values bit by bit re-runs the property tens
        // of thousands of times and says nothing the lattice size and site do not.
        rc::gen::noShrink(rc::gen::container<std::vector<Vec2>>(
            static_cast<std::size_t>((nx + 1) * (ny + 1)),
            rc::gen::apply([](double x, double y) { return Vec2(x, y); }, gen_uniform(-1.0, 1.0),
                           gen_uniform(-1.0, 1.0)))));
  });
}

}  // namespace qusi::testing

namespace qusi::testing {
// Printable counterexamples (found by argument-dependent lookup; Eigen vectors print through their
// operator<<).
inline void showValue(const RigidMotion2& m, std::ostream& os) {
  os << "rotate " << m.angle_rad << " rad, shift (" << m.shift_m.x() << ", " << m.shift_m.y()
     << ") m";
}
inline void showValue(const Patch& p, std::ostream& os) {
  const Vec3& v = p.elements.front().front();
  os << p.nx << "x" << p.ny << " patch, spacing " << p.spacing_m << " m, first vertex (" << v.x()
     << ", " << v.y() << ", " << v.z() << ")";
}
}  // namespace qusi::testing
