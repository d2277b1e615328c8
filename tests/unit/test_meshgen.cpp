// Element generation (meshgen/, Sect. 5): the mesh of a polygon domain with an island covers the
// region exactly, has only convex counter-clockwise elements that do not overlap, and every shared
// side becomes a bond; the same seed gives the same file byte for byte; a domain across the
// antimeridian works; the width of the Bering Strait in a mesh made from GSHHG matches the
// shoreline distance; bad domains and specs are refused with messages that name the problem.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "core/geom/intersection.hpp"
#include "core/geom/polygon.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/bond_detection.hpp"
#include "core/model/element_file.hpp"
#include "core/model/errors.hpp"
#include "meshgen/cut.hpp"
#include "meshgen/gshhg.hpp"
#include "meshgen/mesh.hpp"
#include "meshgen/projection.hpp"
#include "meshgen/quality.hpp"
#include "meshgen/spec.hpp"

namespace qusi::meshgen {
namespace {

using geom::Vec2;

constexpr const char* kSquare = R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "polygon"
outer_lonlat_deg = [[-170.0, 70.0], [-168.0, 70.0], [-168.0, 71.0], [-170.0, 71.0], [-170.0, 70.0]]
islands_lonlat_deg = [[[-169.2, 70.4], [-169.0, 70.6], [-168.8, 70.4], [-169.2, 70.4]]]
[size]
spacing_km = 5.0
[[size.refine]]
kind = "point"
lonlat_deg = [-169.5, 70.7]
spacing_km = 2.0
growth = 0.2
)";

MeshResult make(const std::string& text, const char* name = "test.toml") {
  return generate_mesh(parse_mesh_spec(text, name));
}

// Shoelace, written out here so that the coverage check does not use the code under test.
double shoelace(const std::vector<Vec2>& p) {
  double a = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const Vec2& u = p[k];
    const Vec2& w = p[(k + 1) % p.size()];
    a += (u.x() - p[0].x()) * (w.y() - p[0].y()) - (w.x() - p[0].x()) * (u.y() - p[0].y());
  }
  return 0.5 * a;
}

/// Sides shared vertex for vertex (identical lon/lat in the file) by two bondable records.
int shared_sides(const model::ElementFile& f) {
  std::map<std::pair<std::pair<double, double>, std::pair<double, double>>, int> sides;
  for (std::size_t e = 0; e < f.records.size(); ++e) {
    const auto& v = f.records[e].vertices;
    for (std::size_t k = 0; k < v.size(); ++k) {
      const auto& a = v[k];
      const auto& b = v[(k + 1) % v.size()];
      sides[{{a.lon_deg, a.lat_deg}, {b.lon_deg, b.lat_deg}}] = static_cast<int>(e);
    }
  }
  int n = 0;
  for (std::size_t e = 0; e < f.records.size(); ++e) {
    if (!f.records[e].bond) continue;
    const auto& v = f.records[e].vertices;
    for (std::size_t k = 0; k < v.size(); ++k) {
      const auto& a = v[k];
      const auto& b = v[(k + 1) % v.size()];
      const auto it = sides.find({{b.lon_deg, b.lat_deg}, {a.lon_deg, a.lat_deg}});
      if (it != sides.end() && it->second > static_cast<int>(e) && f.records[it->second].bond) ++n;
    }
  }
  return n;
}

TEST(Meshgen, PolygonWithIslandCoversTheRegionWithConvexDisjointBondedElements) {
  const MeshResult m = make(kSquare);
  ASSERT_GT(m.planar.ice.size(), 300u);
  ASSERT_GT(m.coast.size(), 60u);
  // Coverage in the plane: the elements tile the (simplified) region. Relative 1e-9: sums of
  // ~1000 shoelace areas of km-size polygons at ~100 km from the origin round to ~1e-14.
  double ice = 0.0;
  for (const auto& e : m.planar.ice) {
    std::vector<Vec2> p;
    for (int id : e) p.push_back(m.planar.v[id]);
    const geom::PolygonCheck c = geom::check_convex_polygon(p);
    ASSERT_TRUE(c.ok()) << geom::to_string(c.fault);
    ASSERT_GT(shoelace(p), 0.0);  // counter-clockwise
    ice += shoelace(p);
  }
  double region = 0.0;
  for (const auto& r : m.planar.region.rings) region += shoelace(r.p);
  EXPECT_NEAR(ice / region, 1.0, 1e-9);
  // The island is a hole: the region is the square's area minus the island's.
  double outer = shoelace(m.planar.region.rings[0].p);
  EXPECT_LT(region, outer);

  // No two elements overlap (all pairs): neighbours touch along shared sides only, so their
  // clipped overlap is rounding-sized; 1e-9 of the smaller area is far above that rounding
  // (~1e-15) and far below any real overlap.
  const std::size_t n = m.file.records.size();
  std::vector<std::vector<Vec2>> poly(n);
  for (std::size_t e = 0; e < n; ++e) poly[e] = element_polygon(m, e);
  geom::Intersection x;
  int overlaps = 0;
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      if (geom::separated(poly[a], poly[b])) continue;
      geom::intersect_convex(poly[a], poly[b], x);
      const double smaller = std::min(shoelace(poly[a]), shoelace(poly[b]));
      if (x.area_m2 > 1e-9 * smaller) ++overlaps;
    }
  }
  EXPECT_EQ(overlaps, 0);

  // Every shared side is a bond on the sphere and nothing else is.
  const auto elements = model::make_elements(m.file, geom::kEarthRadius_m);
  const auto bonds = model::detect_bonds(elements, model::bond_flags(m.file), geom::kEarthRadius_m);
  EXPECT_TRUE(bonds.violations.empty());
  EXPECT_EQ(static_cast<int>(bonds.bonds.size()), shared_sides(m.file));
  // Each coast element bonds to the ice element whose boundary side it shares.
  int ice_coast = 0;
  for (const auto& b : bonds.bonds) {
    ice_coast += (elements[b.i].kind == model::ElementKind::coast) !=
                 (elements[b.j].kind == model::ElementKind::coast);
  }
  EXPECT_EQ(ice_coast, static_cast<int>(m.coast.size()));

  // The file reads back and passes the element-file checks (qusi check-elements).
  const std::string text = model::format_element_file(m.file);
  EXPECT_NO_THROW(model::parse_element_file(text, "mesh.toml"));
}

TEST(Meshgen, CoastElementsAreLabelledBySideAndFollowTheBondOption) {
  std::string spec = kSquare;
  spec += "[boundary]\nbonded = true\nopen = [1]\nfree_slip = [3]\n";
  const MeshResult m = make(spec);
  // Side k of the outer ring is group k + 1 (south, east, north, west here); the island's three
  // sides are groups 5-7. Group 1 is open water: no coast elements there.
  std::map<int, int> count;
  for (const auto& r : m.file.records) {
    if (r.kind != model::ElementKind::coast) continue;
    ++count[r.group];
    EXPECT_EQ(r.bond, r.group != 3) << "group " << r.group;
  }
  EXPECT_EQ(count.count(1), 0u);
  for (int g : {2, 3, 4, 5, 6, 7}) EXPECT_GT(count[g], 0) << "group " << g;
  EXPECT_EQ(count.size(), 6u);
  EXPECT_GT(m.coast_stats.open_sides, 5);
  // Coast elements on the east side lie east of the domain's east side (lon > -168).
  for (const auto& r : m.file.records) {
    if (r.kind != model::ElementKind::coast || r.group != 2) continue;
    double lon = 0.0;
    for (const auto& v : r.vertices) lon += v.lon_deg / static_cast<double>(r.vertices.size());
    EXPECT_GT(lon, -168.0);
  }
}

TEST(Meshgen, SameSeedSameBytesOtherSeedOtherMesh) {
  const std::string a = model::format_element_file(make(kSquare).file);
  const std::string b = model::format_element_file(make(kSquare).file);
  EXPECT_EQ(a, b);
  std::string other = kSquare;
  other += "[elements]\nseed = 2\n";
  EXPECT_NE(model::format_element_file(make(other).file), a);
}

TEST(Meshgen, DomainAcrossTheAntimeridian) {
  const MeshResult m = make(R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "polygon"
outer_lonlat_deg = [[179.0, 60.0], [-179.0, 60.0], [-179.0, 60.8], [179.0, 60.8], [179.0, 60.0]]
[size]
spacing_km = 6.0
)");
  ASSERT_GT(m.planar.ice.size(), 100u);
  double ice = 0.0, region = 0.0;
  for (const auto& e : m.planar.ice) {
    std::vector<Vec2> p;
    for (int id : e) p.push_back(m.planar.v[id]);
    ice += shoelace(p);
  }
  for (const auto& r : m.planar.region.rings) region += shoelace(r.p);
  EXPECT_NEAR(ice / region, 1.0, 1e-9);  // as above
  // Elements straddle the 180th meridian, and the region is the 2 x 0.8 degree box (on a sphere
  // of radius R: R^2 dlon (sin 60.8 - sin 60)); sides are great circles, not parallels, and the
  // outline is simplified to 5 % of the spacing, so allow 1 %.
  int straddling = 0;
  for (const auto& r : m.file.records) {
    bool east = false, west = false;
    for (const auto& v : r.vertices)
      (v.lon_deg > 179.5 ? east : west) |= std::abs(v.lon_deg) > 179.5;
    straddling += east && west;
  }
  EXPECT_GT(straddling, 5);
  const double R = geom::kEarthRadius_m;
  const double exact = R * R * geom::deg_to_rad(2.0) *
                       (std::sin(geom::deg_to_rad(60.8)) - std::sin(geom::deg_to_rad(60.0)));
  EXPECT_NEAR(region / exact, 1.0, 0.01);
  const auto elements = model::make_elements(m.file, R);
  const auto bonds = model::detect_bonds(elements, model::bond_flags(m.file), R);
  EXPECT_EQ(static_cast<int>(bonds.bonds.size()), shared_sides(m.file));
}

TEST(Meshgen, ProjectionInverseIsExactAndMatchesTheSphericalFormula) {
  const double R = geom::kEarthRadius_m;
  const Projection p(ProjectionKind::laea, -170.0, 65.5, R);
  // Spherical Lambert azimuthal equal-area (Snyder 1987, eq 24-2 to 24-4), written out here.
  const double lon = -168.25, lat = 66.1;
  const double l0 = geom::deg_to_rad(-170.0), p0 = geom::deg_to_rad(65.5);
  const double l = geom::deg_to_rad(lon), ph = geom::deg_to_rad(lat);
  const double k = std::sqrt(
      2.0 / (1.0 + std::sin(p0) * std::sin(ph) + std::cos(p0) * std::cos(ph) * std::cos(l - l0)));
  const Vec2 xy = p.forward_deg(lon, lat);
  // 1e-6 m: both evaluate the same closed form in double precision over ~100 km.
  EXPECT_NEAR(xy.x(), R * k * std::cos(ph) * std::sin(l - l0), 1e-6);
  EXPECT_NEAR(
      xy.y(),
      R * k * (std::cos(p0) * std::sin(ph) - std::sin(p0) * std::cos(ph) * std::cos(l - l0)), 1e-6);
  double lo = 0.0, la = 0.0;
  p.inverse_deg(xy, lo, la);
  // 1e-10 deg (1 cm): the inverse is closed-form too; only rounding separates the round trip.
  EXPECT_NEAR(lo, lon, 1e-10);
  EXPECT_NEAR(la, lat, 1e-10);
}

TEST(Meshgen, CutConvexKeepsTheLeftOfARun) {
  // Unit square (ids 0-3) cut by a run from the middle of the south side (edge 0) to the
  // middle of the north side (edge 2) through point 4: the kept piece is the east half.
  const std::vector<int> square = {0, 1, 2, 3};
  CutRun run;
  run.entry_edge = 2;  // enters at the north side's middle going south
  run.entry_t = 0.5;
  run.exit_edge = 0;
  run.exit_t = 0.5;
  run.points = {5, 4, 6};
  const CutResult r = cut_convex(square, std::vector<CutRun>{run});
  ASSERT_EQ(r.pieces.size(), 1u);
  // Going south the left is the east: 6 (south middle) -> 1 (SE) -> 2 (NE) -> 5 (north middle).
  EXPECT_EQ(r.pieces[0].v, (std::vector<int>{5, 4, 6, 1, 2}));
  EXPECT_EQ(r.kept_edges, (std::vector<int>{1}));
}

// ---- GSHHG ----

const std::string kGshhgDir = "/usr/share/gmt-gshhg";

std::string bering(char res, double spacing_km) {
  return std::string(R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "gshhg"
lon_min_deg = -175.0
lon_max_deg = -165.0
lat_min_deg = 63.0
lat_max_deg = 68.0
resolution = ")") +
         res + R"("
min_island_area_km2 = 100.0
[size]
spacing_km = 12.0
[[size.refine]]
kind = "line"
lonlat_deg = [[-169.7, 66.08], [-168.1, 65.62]]
spacing_km = )" +
         std::to_string(spacing_km) + R"(
growth = 0.1
[boundary]
open = ["south", "east", "north", "west"]
)";
}

/// Shortest distance between two sets of polylines near the strait, in the gnomonic plane of
/// (169 W, 65.9 N): within 100 km of that point its distances differ from great-circle ones by
/// less than (100 km / R)^2 = 3e-4, far below the tolerances below.
double shortest_distance_m(const std::vector<std::vector<model::LonLatDeg>>& a,
                           const std::vector<std::vector<model::LonLatDeg>>& b) {
  const geom::Mat3 enu = geom::east_north_up(
      geom::unit_from_lonlat({geom::deg_to_rad(-169.0), geom::deg_to_rad(65.9)}));
  const auto plane = [&](const model::LonLatDeg& p) {
    const geom::Vec3 u = enu.transpose() * geom::unit_from_lonlat({geom::deg_to_rad(p.lon_deg),
                                                                   geom::deg_to_rad(p.lat_deg)});
    return Vec2(geom::kEarthRadius_m * u.x() / u.z(), geom::kEarthRadius_m * u.y() / u.z());
  };
  const auto segments = [&](const std::vector<std::vector<model::LonLatDeg>>& lines) {
    std::vector<std::pair<Vec2, Vec2>> out;
    for (const auto& l : lines) {
      for (std::size_t k = 0; k + 1 < l.size(); ++k) {
        const Vec2 p = plane(l[k]), q = plane(l[k + 1]);
        if (p.norm() < 150e3 || q.norm() < 150e3) out.emplace_back(p, q);
      }
    }
    return out;
  };
  const auto point_segment = [](const Vec2& p, const Vec2& u, const Vec2& w) {
    const Vec2 d = w - u;
    const double t = std::clamp((p - u).dot(d) / d.squaredNorm(), 0.0, 1.0);
    return (u + t * d - p).norm();
  };
  const auto sa = segments(a), sb = segments(b);
  double best = 1e300;
  for (const auto& [p, q] : sa) {
    for (const auto& [u, w] : sb) {
      best = std::min({best, point_segment(p, u, w), point_segment(q, u, w), point_segment(u, p, q),
                       point_segment(w, p, q)});
    }
  }
  return best;
}

TEST(Meshgen, GshhgShorelineWidthOfTheBeringStrait) {
  // shared/PACKAGES.md: between the Asian (GSHHS polygon 0) and Alaskan (2) shores, Diomedes
  // excluded, the strait measures about 81.5 km at every resolution.
  const GshhgBox box{-170.5, -167.5, 65.3, 66.5};
  for (char res : {'l', 'i'}) {
    const auto asia = read_gshhg_shoreline(gshhg_file(kGshhgDir, res), box, 0);
    const auto alaska = read_gshhg_shoreline(gshhg_file(kGshhgDir, res), box, 2);
    ASSERT_FALSE(asia.empty());
    ASSERT_FALSE(alaska.empty());
    // 1 %: the reference is quoted to three figures ("about 81.5 km").
    EXPECT_NEAR(shortest_distance_m(asia, alaska) / 81.5e3, 1.0, 0.01) << res;
  }
}

TEST(Meshgen, BeringStraitWidthInTheMeshMatchesTheShoreline) {
  for (char res : {'l', 'i'}) {
    const MeshResult m = make(bering(res, 2.0), "bering.toml");
    // The strait in the mesh: the ice-side sides (vertices 0 and 1) of the coast elements of
    // the Asian shore (group 100 + 0) and of the Alaskan shore (100 + 2).
    std::vector<std::vector<model::LonLatDeg>> asia, alaska;
    for (const auto& r : m.file.records) {
      if (r.kind != model::ElementKind::coast) continue;
      if (r.group == 100) asia.push_back({r.vertices[0], r.vertices[1]});
      if (r.group == 102) alaska.push_back({r.vertices[0], r.vertices[1]});
    }
    ASSERT_GT(asia.size(), 20u);
    ASSERT_GT(alaska.size(), 20u);
    const GshhgBox box{-170.5, -167.5, 65.3, 66.5};
    const double shore =
        shortest_distance_m(read_gshhg_shoreline(gshhg_file(kGshhgDir, res), box, 0),
                            read_gshhg_shoreline(gshhg_file(kGshhgDir, res), box, 2));
    // 2 % (the issue's tolerance): the coastline is simplified to 5 % of the 2 km spacing
    // (100 m per shore, 0.25 % of the width); the rest is the projection and sampling.
    EXPECT_NEAR(shortest_distance_m(asia, alaska) / shore, 1.0, 0.02) << res;
    const QualityReport q = assess(m, geom::kEarthRadius_m);
    EXPECT_EQ(q.overlaps, 0) << res;
    EXPECT_LT(q.coverage_error, 1e-9) << res;
    EXPECT_EQ(q.bonds, q.shared_sides) << res;
  }
}

// ---- bad input ----

void expect_error(const std::string& text, const std::vector<std::string>& parts) {
  try {
    make(text, "bad.toml");
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const InputError& e) {
    const std::string m = e.what();
    for (const std::string& p : parts) EXPECT_NE(m.find(p), std::string::npos) << m;
  }
}

std::string polygon(const std::string& ring) {
  return "format = \"qusi-mesh-spec\"\nversion = 1\n[domain]\nkind = \"polygon\"\n"
         "outer_lonlat_deg = " +
         ring + "\n[size]\nspacing_km = 5.0\n";
}

TEST(Meshgen, BadDomainsAreRefusedWithClearMessages) {
  // A bow tie: sides 0 and 2 cross.
  expect_error(
      polygon("[[-170.0, 70.0], [-168.0, 71.0], [-168.0, 70.0], [-170.0, 71.0], [-170.0, 70.0]]"),
      {"bad.toml", "[domain]", "self-intersecting", "allowed"});
  // Open: the last vertex does not repeat the first.
  expect_error(polygon("[[-170.0, 70.0], [-168.0, 70.0], [-168.0, 71.0], [-170.0, 71.0]]"),
               {"bad.toml", "outer_lonlat_deg", "open", "allowed"});
  // Empty: all vertices on one meridian.
  expect_error(polygon("[[-170.0, 70.0], [-170.0, 70.5], [-170.0, 71.0], [-170.0, 70.0]]"),
               {"bad.toml", "[domain]", "zero area"});
  // Too few vertices.
  expect_error(polygon("[[-170.0, 70.0], [-168.0, 70.0], [-170.0, 70.0]]"),
               {"bad.toml", "outer_lonlat_deg", "at least 4"});
  // No water in the box: central Siberia.
  expect_error(R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "gshhg"
lon_min_deg = 100.0
lon_max_deg = 101.0
lat_min_deg = 60.0
lat_max_deg = 61.0
resolution = "l"
[size]
spacing_km = 5.0
)",
               {"bad.toml", "no water in the box", "binned_GSHHS_l.nc"});
  // An empty box.
  expect_error(R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "gshhg"
lon_min_deg = 100.0
lon_max_deg = 101.0
lat_min_deg = 61.0
lat_max_deg = 61.0
[size]
spacing_km = 5.0
)",
               {"bad.toml", "lat_max_deg", "empty"});
  // An island outside the outer ring.
  expect_error(R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "polygon"
outer_lonlat_deg = [[-170.0, 70.0], [-168.0, 70.0], [-168.0, 71.0], [-170.0, 71.0], [-170.0, 70.0]]
islands_lonlat_deg = [[[-160.2, 70.4], [-160.0, 70.6], [-159.8, 70.4], [-160.2, 70.4]]]
[size]
spacing_km = 5.0
)",
               {"island 0", "outside the outer ring"});
}

TEST(Meshgen, BadSpecKeysAreRefused) {
  std::string text = kSquare;
  text += "[elements]\nperturbaton = 0.2\n";
  expect_error(text, {"bad.toml", "perturbaton", "perturbation"});
  text = kSquare;
  text += "[elements]\nperturbation = 0.9\n";
  expect_error(text, {"perturbation", "0.35"});
  expect_error("format = \"qusi-mesh-spec\"\nversion = 1\n[size]\nspacing_km = 5.0\n",
               {"bad.toml", "domain", "missing"});
}

}  // namespace
}  // namespace qusi::meshgen
