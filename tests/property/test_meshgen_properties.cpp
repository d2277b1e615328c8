// Element generation over random domains (meshgen/, Sect. 5): for random star-shaped polygons
// with an optional island, random spacing, perturbation and seed, the elements cover the planar
// region to 1e-9, every element is strictly convex and counter-clockwise, no two overlap, and
// every shared side is a bond on the sphere.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "core/geom/intersection.hpp"
#include "core/geom/polygon.hpp"
#include "core/model/bond_detection.hpp"
#include "core/model/world.hpp"
#include "meshgen/mesh.hpp"
#include "meshgen/quality.hpp"
#include "meshgen/spec.hpp"
#include "meshgen/timestep.hpp"

namespace qusi::meshgen {
namespace {

using geom::Vec2;

double shoelace(const std::vector<Vec2>& p) {
  double a = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const Vec2& u = p[k];
    const Vec2& w = p[(k + 1) % p.size()];
    a += (u.x() - p[0].x()) * (w.y() - p[0].y()) - (w.x() - p[0].x()) * (u.y() - p[0].y());
  }
  return 0.5 * a;
}

RC_GTEST_PROP(MeshgenProperties, RandomDomainsGiveValidTilings, ()) {
  const int n = *rc::gen::inRange(5, 12);
  const double lon0 = *rc::gen::inRange(-179, 179);
  const double lat0 = *rc::gen::inRange(-75, 75);
  const double radius_deg = 0.2 + 0.05 * *rc::gen::inRange(0, 6);
  const bool island = *rc::gen::arbitrary<bool>();
  const int seed = *rc::gen::inRange(0, 1000000);
  const double perturbation = 0.05 * *rc::gen::inRange(0, 7);
  std::ostringstream spec;
  spec.precision(17);
  spec << "format = \"qusi-mesh-spec\"\nversion = 1\n[domain]\nkind = \"polygon\"\n"
       << "outer_lonlat_deg = [";
  std::vector<double> r(n);
  for (int k = 0; k < n; ++k) r[k] = radius_deg * (0.7 + 0.06 * *rc::gen::inRange(0, 6));
  const double coslat = std::cos(geom::deg_to_rad(lat0));
  for (int k = 0; k <= n; ++k) {
    const double a = 2.0 * geom::kPi * (k % n) / n;
    double lon = lon0 + r[k % n] * std::cos(a) / coslat;
    if (lon > 180.0) lon -= 360.0;
    spec << (k ? ", " : "") << "[" << lon << ", " << lat0 + r[k % n] * std::sin(a) << "]";
  }
  spec << "]\n";
  if (island) {
    const double s = 0.2 * radius_deg;
    spec << "islands_lonlat_deg = [[[" << lon0 << ", " << lat0 - s << "], [" << lon0 + s / coslat
         << ", " << lat0 + s << "], [" << lon0 - s / coslat << ", " << lat0 + s << "], [" << lon0
         << ", " << lat0 - s << "]]]\n";
  }
  spec << "[size]\nspacing_km = " << 111.0 * radius_deg / 6.0 << "\n[elements]\nseed = " << seed
       << "\nperturbation = " << perturbation << "\n";
  const MeshResult m = generate_mesh(parse_mesh_spec(spec.str(), "random.toml"));
  RC_ASSERT(!m.planar.ice.empty());

  double ice = 0.0;
  const std::size_t ne = m.file.records.size();
  std::vector<std::vector<Vec2>> poly(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    poly[e] = element_polygon(m, e);
    RC_ASSERT(geom::check_convex_polygon(poly[e]).ok());
    RC_ASSERT(shoelace(poly[e]) > 0.0);
    if (e < m.planar.ice.size()) ice += shoelace(poly[e]);
  }
  double region = 0.0;
  for (const auto& ring : m.planar.region.rings) region += shoelace(ring.p);
  // 1e-9: the elements tile the region exactly; only the summation rounds (~1e-15).
  RC_ASSERT(std::abs(ice / region - 1.0) < 1e-9);
  geom::Intersection x;
  for (std::size_t a = 0; a < ne; ++a) {
    for (std::size_t b = a + 1; b < ne; ++b) {
      if (geom::separated(poly[a], poly[b])) continue;
      geom::intersect_convex(poly[a], poly[b], x);
      // Shared sides clip to rounding-sized overlaps (~1e-15 of the area).
      RC_ASSERT(x.area_m2 <= 1e-9 * std::min(shoelace(poly[a]), shoelace(poly[b])));
    }
  }
  // Shared sides (identical vertex coordinates in the file) are exactly the bonds found.
  std::map<std::pair<std::pair<double, double>, std::pair<double, double>>, int> sides;
  for (std::size_t e = 0; e < ne; ++e) {
    const auto& v = m.file.records[e].vertices;
    for (std::size_t k = 0; k < v.size(); ++k) {
      sides[{{v[k].lon_deg, v[k].lat_deg},
             {v[(k + 1) % v.size()].lon_deg, v[(k + 1) % v.size()].lat_deg}}] = static_cast<int>(e);
    }
  }
  int shared = 0;
  for (std::size_t e = 0; e < ne; ++e) {
    const auto& v = m.file.records[e].vertices;
    for (std::size_t k = 0; k < v.size(); ++k) {
      const auto it = sides.find({{v[(k + 1) % v.size()].lon_deg, v[(k + 1) % v.size()].lat_deg},
                                  {v[k].lon_deg, v[k].lat_deg}});
      if (it != sides.end() && it->second > static_cast<int>(e)) ++shared;
    }
  }
  const auto elements = model::make_elements(m.file, geom::kEarthRadius_m);
  const auto bonds = model::detect_bonds(elements, model::bond_flags(m.file), geom::kEarthRadius_m);
  RC_ASSERT(static_cast<int>(bonds.bonds.size()) == shared);
  RC_ASSERT(bonds.violations.empty());

  // The time-step guarantee (issue 13): qusi run's estimate puts every ice element at the
  // [quality] target or above, and every coast side has its wall.
  const QualityReport q = assess(m, geom::kEarthRadius_m);
  RC_ASSERT(q.dt_ratio.min >= 0.4);
  RC_ASSERT(m.coast_stats.dropped == 0);
}

// The clean-up's own ratio (meshgen/timestep.hpp own_rate2) is conservative: for two random
// convex elements sharing a side, the ω² World finds for their bond and their collision
// candidate is at most the larger of their own_rate2. A random convex polygon A (vertices on a
// circle), and B its mirror image across one side stretched and sheared away from it (an
// affine map fixing that side keeps B convex and the side shared vertex for vertex).
RC_GTEST_PROP(MeshgenProperties, OwnRateBoundsWhatWorldFindsForTwoElements, ()) {
  const int n = *rc::gen::inRange(3, 9);
  const double radius = 100.0 + 10.0 * *rc::gen::inRange(0, 300);  // 100 m to 3.1 km
  std::vector<double> ang;
  for (int k = 0; k < n; ++k) ang.push_back(*rc::gen::inRange(0, 3600) * geom::kPi / 1800.0);
  std::sort(ang.begin(), ang.end());
  ang.erase(std::unique(ang.begin(), ang.end()), ang.end());
  RC_PRE(ang.size() >= 3u);
  std::vector<Vec2> a;
  for (double t : ang) a.push_back(radius * Vec2(std::cos(t), std::sin(t)));
  RC_PRE(geom::check_convex_polygon(a).ok());
  const std::size_t k = *rc::gen::inRange<std::size_t>(0, a.size());
  const Vec2 p = a[k], q = a[(k + 1) % a.size()];
  const Vec2 t = (q - p).normalized();
  const Vec2 nrm(t.y(), -t.x());                           // outward of A across side k
  const double stretch = 0.05 * *rc::gen::inRange(2, 60);  // 0.1 to 3
  const double shear = 0.05 * *rc::gen::inRange(-20, 21);  // -1 to 1
  std::vector<Vec2> b{q, p};                               // B's side 0 is A's side k reversed
  for (std::size_t m = 2; m < a.size(); ++m) {
    const Vec2 r = a[(k + m) % a.size()] - p;
    const double along = r.dot(t), off = -r.dot(nrm);  // off > 0 inside A
    b.push_back(p + (along + shear * off) * t + stretch * off * nrm);
  }
  std::reverse(b.begin() + 2, b.end());
  RC_PRE(geom::check_convex_polygon(b).ok());
  model::Material mat;
  const auto on_sphere = [&](const std::vector<Vec2>& poly) {
    std::vector<geom::Vec3> u;
    for (const Vec2& x : poly) {
      u.push_back(
          geom::Vec3(1.0, x.x() / geom::kEarthRadius_m, x.y() / geom::kEarthRadius_m).normalized());
    }
    return model::make_element(u, geom::kEarthRadius_m, model::ElementKind::ice, 0, mat);
  };
  model::WorldSpec ws;
  ws.elements = {on_sphere(a), on_sphere(b)};
  const model::World w(std::move(ws));
  RC_ASSERT(w.bonds().size() == 1u);
  std::vector<SideContact> sa(a.size(), SideContact::none), sb(b.size(), SideContact::none);
  sa[k] = SideContact::ice;
  sb[0] = SideContact::ice;
  const double own = std::max(own_rate2(plane_element(a, mat), sa, 0.0),
                              own_rate2(plane_element(b, mat), sb, 0.0));
  // 1e-6: the plane and the sphere differ by (size / R)^2 < 1e-6 at these sizes.
  RC_ASSERT(w.max_stiffness_rate2() <= own * (1.0 + 1e-6));
}

}  // namespace
}  // namespace qusi::meshgen

namespace qusi::meshgen {
namespace {

// Islands smaller than an element (diameter 0.15 to 0.8 of the far-field spacing, so that
// without the island term a cell could hold the whole ring) are kept as coast: never covered by
// ice, whatever the seed, perturbation (up to the largest allowed, 0.35), diameter fraction (up
// to the largest allowed) and growth.
RC_GTEST_PROP(MeshgenProperties, SmallIslandsAreKeptAsCoast, ()) {
  const double lon0 = *rc::gen::inRange(-179, 179);
  const double lat0 = *rc::gen::inRange(-75, 75);
  const double coslat = std::cos(geom::deg_to_rad(lat0));
  const double radius_deg = 0.15;                      // the outer square's half side (~17 km)
  const double spacing_km = 111.0 * radius_deg / 3.0;  // ~5.5 km: about 40 cells
  const double diameter_km = spacing_km * (0.15 + 0.05 * *rc::gen::inRange(0, 14));
  const int corners = *rc::gen::inRange(3, 7);
  const double turn = 0.1 * *rc::gen::inRange(0, 62);
  // Island centre anywhere in the inner half of the square, at least half a spacing from its
  // sides plus the island radius.
  const double ox = 0.01 * *rc::gen::inRange(-50, 51) * radius_deg;
  const double oy = 0.01 * *rc::gen::inRange(-50, 51) * radius_deg;
  const int seed = *rc::gen::inRange(0, 1000000);
  const double perturbation = *rc::gen::inRange(0, 8) / 20.0;  // 0 to 0.35 exactly
  const double fraction = std::min(kMaxIslandFraction, *rc::gen::inRange(3, 7) / 20.0);
  const double growth = 0.1 * *rc::gen::inRange(3, 6);
  // Fewer smoothing passes leave less regular cells (and keep the 200 cases near 3 s).
  const int smoothing = *rc::gen::element(10, 20, 40);
  std::ostringstream spec;
  spec.precision(17);
  const auto lon = [&](double dx_deg) {
    double l = lon0 + dx_deg / coslat;
    return l > 180.0 ? l - 360.0 : l;
  };
  const double r = radius_deg;
  spec << "format = \"qusi-mesh-spec\"\nversion = 1\n[domain]\nkind = \"polygon\"\n"
       << "min_island_area_km2 = 0.0\nouter_lonlat_deg = [[" << lon(-r) << ", " << lat0 - r
       << "], [" << lon(r) << ", " << lat0 - r << "], [" << lon(r) << ", " << lat0 + r << "], ["
       << lon(-r) << ", " << lat0 + r << "], [" << lon(-r) << ", " << lat0 - r << "]]\n"
       << "islands_lonlat_deg = [[";
  const double rad_deg = 0.5 * diameter_km / 111.0;
  for (int k = 0; k <= corners; ++k) {
    const double a = turn + 2.0 * geom::kPi * (k % corners) / corners;
    spec << (k ? ", " : "") << "[" << lon(ox + rad_deg * std::cos(a)) << ", "
         << lat0 + oy + rad_deg * std::sin(a) << "]";
  }
  spec << "]]\n[size]\nspacing_km = " << spacing_km
       << "\n[size.islands]\ndiameter_fraction = " << fraction << "\ngrowth = " << growth
       << "\n[elements]\nseed = " << seed << "\nperturbation = " << perturbation
       << "\nsmoothing_iterations = " << smoothing << "\n";
  const MeshResult m = generate_mesh(parse_mesh_spec(spec.str(), "island.toml"));
  RC_ASSERT(m.islands.kept == 1);
  RC_ASSERT(m.islands.lost == 0);
  RC_ASSERT(m.tess.dropped_rings == 0);
  // The island is a hole of the region the elements fill, and no element covers its centre.
  const PlanarRing& island = m.planar.region.rings.back();
  RC_ASSERT(shoelace(island.p) < 0.0);
  Vec2 c = Vec2::Zero();
  for (const Vec2& p : island.p) c += p / static_cast<double>(island.p.size());
  for (std::size_t e = 0; e < m.file.records.size(); ++e) {
    PlanarRing poly;
    poly.p = element_polygon(m, e);
    if (m.file.records[e].kind == model::ElementKind::ice) RC_ASSERT(!ring_contains(poly, c));
  }
  // The elements (ice, and pieces the clean-up made coast) tile the region with the hole:
  // 1e-9 as above, the tiling is exact up to summation rounding.
  double tiled = 0.0, region = 0.0;
  for (std::size_t e = 0; e < m.planar.ice.size(); ++e) tiled += shoelace(element_polygon(m, e));
  for (const auto& ring : m.planar.region.rings) region += shoelace(ring.p);
  RC_ASSERT(std::abs(tiled / region - 1.0) < 1e-9);
  // Nothing overlaps near the island (within its diameter plus two spacings), where the coast
  // elements around it converge; 1e-9 of the smaller area as above.
  const double reach = 1e3 * (diameter_km + 2.0 * spacing_km);
  std::vector<std::vector<Vec2>> near;
  for (std::size_t e = 0; e < m.file.records.size(); ++e) {
    std::vector<Vec2> p = element_polygon(m, e);
    if ((p[0] - c).norm() < reach) near.push_back(std::move(p));
  }
  geom::Intersection x;
  for (std::size_t a = 0; a < near.size(); ++a) {
    for (std::size_t b = a + 1; b < near.size(); ++b) {
      if (geom::separated(near[a], near[b])) continue;
      geom::intersect_convex(near[a], near[b], x);
      RC_ASSERT(x.area_m2 <= 1e-9 * std::min(shoelace(near[a]), shoelace(near[b])));
    }
  }
  // Coast elements around it (groups 5 and up: after the outer square's four sides).
  int around = 0;
  for (const auto& rec : m.file.records) {
    around += rec.kind == model::ElementKind::coast && rec.group >= 5;
  }
  RC_ASSERT(around >= 3);
}

}  // namespace
}  // namespace qusi::meshgen
