// Element generation (meshgen/, Sect. 5): the mesh of a polygon domain with an island covers the
// region exactly, has only convex counter-clockwise elements that do not overlap, and every shared
// side becomes a bond; the same seed gives the same file byte for byte; a domain across the
// antimeridian works; the width of the Bering Strait in a mesh made from GSHHG matches the
// shoreline distance; bad domains and specs are refused with messages that name the problem.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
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
#include "meshgen/segment_tree.hpp"
#include "meshgen/size_function.hpp"
#include "meshgen/spec.hpp"
#include "tests/support/cli.hpp"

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
    // The strait in the mesh: the ice-side sides of the coast elements of the Asian shore
    // (group 100 + 0) and of the Alaskan shore (100 + 2). A coast element backs a run of
    // boundary sides: its ice-side vertices come first and are the ones ice elements share
    // (vertices 0 and 1 alone sample a run only at its end).
    std::set<std::pair<double, double>> ice_vertices;
    for (const auto& r : m.file.records) {
      if (r.kind != model::ElementKind::ice) continue;
      for (const auto& v : r.vertices) ice_vertices.insert({v.lon_deg, v.lat_deg});
    }
    // Only the walls built on the outline (the records after the planar ice): ice pieces the
    // clean-up made landfast are immovable ice in the water, not the shoreline.
    std::vector<std::vector<model::LonLatDeg>> asia, alaska;
    for (std::size_t e = m.planar.ice.size(); e < m.file.records.size(); ++e) {
      const auto& r = m.file.records[e];
      if (r.kind != model::ElementKind::coast || (r.group != 100 && r.group != 102)) continue;
      std::vector<model::LonLatDeg> side;
      for (const auto& v : r.vertices) {
        if (!ice_vertices.count({v.lon_deg, v.lat_deg})) break;
        side.push_back(v);
      }
      if (side.size() >= 2) (r.group == 100 ? asia : alaska).push_back(std::move(side));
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

// ---- the size function's graded segments (meshgen/segment_tree.hpp) ----

/// SplitMix64: a portable stream for the test's own random input.
struct TestRng {
  std::uint64_t s;
  double uniform() {
    std::uint64_t x = (s += 0x9e3779b97f4a7c15ULL);
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return static_cast<double>((x ^ (x >> 31)) >> 11) * (1.0 / 9007199254740992.0);
  }
};

double brute_distance(const Vec2& x, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((x - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (a + t * d - x).norm();
}

TEST(Meshgen, SegmentTreeSearchesGiveTheBruteForceAnswersExactly) {
  // A random-walk "coast" of 3000 segments (with repeated and zero-length ones), each with its
  // own spacing and growth, and queries near and far from it: the pruned searches must return
  // exactly (==) what a loop over every segment returns, since h must not depend on the tree.
  TestRng rng{42};
  std::vector<GradedSegment> seg;
  Vec2 p(0.0, 0.0);
  for (int k = 0; k < 3000; ++k) {
    const double a = 2.0 * geom::kPi * rng.uniform();
    const Vec2 q = k % 500 == 7 ? p : p + 800.0 * rng.uniform() * Vec2(std::cos(a), std::sin(a));
    seg.push_back({p, q, 500.0 + 3000.0 * rng.uniform(), 0.05 + 0.5 * rng.uniform()});
    if (k % 700 == 3) seg.push_back(seg.back());  // a duplicate: ties in nearest()
    p = q;
  }
  const SegmentTree tree(seg);
  ASSERT_EQ(tree.size(), seg.size());
  Vec2 lo = seg[0].a, hi = seg[0].a;
  for (const auto& s : seg) lo = lo.cwiseMin(s.a), hi = hi.cwiseMax(s.a);
  for (int k = 0; k < 4000; ++k) {
    const Vec2 x(lo.x() - 20e3 + (hi.x() - lo.x() + 40e3) * rng.uniform(),
                 lo.y() - 20e3 + (hi.y() - lo.y() + 40e3) * rng.uniform());
    const double cap = k % 2 ? 8000.0 : 1e300;
    double best = cap;
    int nearest = -1;
    double nd = 1e300;
    for (std::size_t i = 0; i < seg.size(); ++i) {
      const double d = brute_distance(x, seg[i].a, seg[i].b);
      best = std::min(best, seg[i].spacing_m + seg[i].growth * d);
      if (d < nd) nd = d, nearest = static_cast<int>(i);
    }
    ASSERT_EQ(tree.min_graded(x, cap), best) << k;
    ASSERT_EQ(tree.nearest(x), nearest) << k;
  }
  EXPECT_EQ(SegmentTree().min_graded(Vec2(1.0, 2.0), 7.0), 7.0);
  EXPECT_EQ(SegmentTree().nearest(Vec2(1.0, 2.0)), -1);
}

TEST(Meshgen, GradedSegmentsGiveTheSpacingAtTheCoastGrowingWithDistance) {
  // A straight coast along y = 0 from x = -50 km to 50 km in 100 segments, s = 1 km, g = 0.1,
  // far field 6 km: h(x, y) = min(6 km, 1 km + 0.1 |y|) above its middle, 1 km on it.
  std::vector<GradedSegment> seg;
  for (int k = 0; k < 100; ++k) {
    seg.push_back({Vec2(-50e3 + 1e3 * k, 0.0), Vec2(-50e3 + 1e3 * (k + 1), 0.0), 1e3, 0.1});
  }
  const SizeFunction h(6e3, {}, seg);
  EXPECT_EQ(h.min_spacing(), 1e3);
  EXPECT_EQ(h.max_spacing(), 6e3);
  EXPECT_EQ(h.lipschitz(), 0.1);
  // 1e-9 m: one distance and one multiply-add, evaluated in double precision.
  for (double y : {0.0, 1e3, -7e3, 30e3, 49e3, 51e3, 200e3}) {
    EXPECT_NEAR(h(Vec2(3.3e3, y)), std::min(6e3, 1e3 + 0.1 * std::abs(y)), 1e-9) << y;
  }
  // Beyond the coast's end the distance is to its end point.
  EXPECT_NEAR(h(Vec2(60e3, 0.0)), 2e3, 1e-9);
  // Lipschitz with the growth: |h(x) - h(y)| <= g |x - y| on random pairs (relative 1e-12 for
  // the rounding of the two evaluations).
  TestRng rng{7};
  for (int k = 0; k < 2000; ++k) {
    const Vec2 a(-80e3 + 160e3 * rng.uniform(), -80e3 + 160e3 * rng.uniform());
    const Vec2 b = a + Vec2(-5e3 + 10e3 * rng.uniform(), -5e3 + 10e3 * rng.uniform());
    EXPECT_LE(std::abs(h(a) - h(b)), 0.1 * (a - b).norm() * (1.0 + 1e-12) + 1e-9);
  }
}

// ---- islands ----

/// A square domain 2 x 1 deg at 70 N (76 x 111 km), 8 km spacing, with one small triangular
/// island: 0.04 deg of longitude (1.48 km) by 0.02 deg of latitude (2.2 km), 1.6 km2, diameter
/// 2.3 km, far smaller than a cell.
std::string small_island(const std::string& extra) {
  return std::string(R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "polygon"
outer_lonlat_deg = [[-170.0, 70.0], [-168.0, 70.0], [-168.0, 71.0], [-170.0, 71.0], [-170.0, 70.0]]
islands_lonlat_deg = [[[-169.02, 70.5], [-168.98, 70.5], [-169.0, 70.52], [-169.02, 70.5]]]
)") + extra +
         R"(
[size]
spacing_km = 8.0
)";
}

/// Area on the sphere of the island triangle (Van Oosterom and Strackee's spherical excess).
double island_area_m2() {
  const auto u = [](double lon, double lat) {
    return geom::unit_from_lonlat({geom::deg_to_rad(lon), geom::deg_to_rad(lat)});
  };
  const geom::Vec3 a = u(-169.02, 70.5), b = u(-168.98, 70.5), c = u(-169.0, 70.52);
  const double e =
      2.0 * std::atan2(std::abs(a.dot(b.cross(c))), 1.0 + a.dot(b) + b.dot(c) + c.dot(a));
  return e * geom::kEarthRadius_m * geom::kEarthRadius_m;
}

TEST(Meshgen, AnIslandSmallerThanACellIsKeptAsCoast) {
  const MeshResult m = make(small_island(""));
  EXPECT_EQ(m.islands.kept, 1);
  EXPECT_EQ(m.islands.dropped, 0);
  EXPECT_EQ(m.islands.lost, 0);
  EXPECT_EQ(m.tess.dropped_rings, 0);
  // The island term: a quarter of the island's diameter (2.34 km) on its sides; 1 %: the
  // diameter is measured on the projected, densified ring.
  EXPECT_NEAR(m.islands.smallest_spacing_m / (0.25 * 2.34e3), 1.0, 0.01);
  // The island is a hole: the region is the square minus the island. 1e-3: the plane areas
  // are LAEA (equal-area) images of great-circle polygons drawn as chords of 4 km or less.
  ASSERT_EQ(m.planar.region.rings.size(), 2u);
  EXPECT_NEAR(-shoelace(m.planar.region.rings[1].p) / island_area_m2(), 1.0, 1e-3);
  // No ice element covers any point of the island, and coast elements (the island's three
  // sides are groups 5-7) surround it.
  const PlanarRing& island = m.planar.region.rings[1];
  Vec2 c = Vec2::Zero();
  for (const Vec2& p : island.p) c += p / static_cast<double>(island.p.size());
  int ice_over = 0, coast_around = 0;
  std::map<int, int> by_group;
  for (std::size_t e = 0; e < m.file.records.size(); ++e) {
    PlanarRing poly;
    poly.p = element_polygon(m, e);
    const auto& r = m.file.records[e];
    if (r.kind == model::ElementKind::ice) {
      ice_over += ring_contains(poly, c);
      for (const Vec2& p : island.p) ice_over += ring_contains(poly, p + 1e-3 * (c - p));
    } else if (r.group >= 5) {
      ++coast_around;
      ++by_group[r.group];
    }
  }
  EXPECT_EQ(ice_over, 0);
  EXPECT_GE(coast_around, 6);
  EXPECT_EQ(by_group.size(), 3u);  // every side of the island has a wall
  const QualityReport q = assess(m, geom::kEarthRadius_m);
  EXPECT_EQ(q.overlaps, 0);
  EXPECT_LT(q.coverage_error, 1e-9);  // as in the first test
  // Other seeds and the largest perturbation: still kept.
  for (int seed : {2, 3, 4}) {
    const MeshResult o =
        make(small_island("") + "[elements]\nperturbation = 0.35\nseed = " + std::to_string(seed) +
             "\n");
    EXPECT_EQ(o.islands.kept, 1) << seed;
    EXPECT_EQ(o.islands.lost, 0) << seed;
  }
}

TEST(Meshgen, IslandsBelowTheThresholdAreLeftOutAndReported) {
  const MeshResult m = make(small_island("min_island_area_km2 = 2.0"));
  EXPECT_EQ(m.islands.kept, 0);
  EXPECT_EQ(m.islands.dropped, 1);
  // 1e-3 as above (plane area of the projected ring against the spherical triangle).
  EXPECT_NEAR(m.islands.dropped_area_m2 / island_area_m2(), 1.0, 1e-3);
  ASSERT_EQ(m.planar.region.rings.size(), 1u);  // ice covers where the island was
  const std::string json = report_json(m, assess(m, geom::kEarthRadius_m), "island.toml");
  EXPECT_NE(json.find("\"dropped_below_threshold\": 1"), std::string::npos) << json;
  // The default threshold (1 km2) keeps it.
  EXPECT_EQ(make(small_island("")).islands.kept, 1);
  expect_error(small_island("min_island_area_km2 = -1.0"), {"bad.toml", "min_island_area_km2"});
  expect_error(small_island("") + "[size.islands]\ndiameter_fraction = 0.5\n",
               {"bad.toml", "[size.islands]", "diameter_fraction", "0.3]"});
}

TEST(Meshgen, GshhgIslandsAroundTheDiomedesAreKeptWithCoastElements) {
  // The Bering Strait at 12 km: Big and Little Diomede (about 29 and 7 km2) and Fairway Rock
  // are smaller than a cell; every island in the box at least 1 km2 large is kept, with coast
  // elements of its GSHHS group around it.
  const MeshResult m = make(R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "gshhg"
lon_min_deg = -170.5
lon_max_deg = -167.5
lat_min_deg = 65.3
lat_max_deg = 66.5
resolution = "i"
[size]
spacing_km = 12.0
[boundary]
open = ["south", "east", "north", "west"]
)",
                            "diomede.toml");
  EXPECT_GE(m.islands.kept, 2);
  EXPECT_EQ(m.islands.lost, 0);
  EXPECT_EQ(m.tess.dropped_rings, 0);
  std::map<int, int> coast;
  for (const auto& r : m.file.records) coast[r.group] += r.kind == model::ElementKind::coast;
  for (const PlanarRing& r : m.input_region.rings) {
    if (shoelace(r.p) >= 0.0) continue;
    EXPECT_GE(coast[r.group[0]], 3) << "island group " << r.group[0];
    EXPECT_GE(-shoelace(r.p), 1e6);  // smaller ones were left out
  }
  const QualityReport q = assess(m, geom::kEarthRadius_m);
  EXPECT_EQ(q.overlaps, 0);
  EXPECT_LT(q.coverage_error, 1e-9);
}

// ---- refinement along the coast ----

TEST(Meshgen, CoastRefinementMakesFineElementsAtWallsNotAtOpenSides) {
  // A 2 x 0.5 deg box at 70 N (76 x 56 km), 6 km far away, [size.coast] 1.5 km growing by 0.2,
  // the south side open water: the elements along the walled north side are about hexagons of
  // 1.5-2 km, those along the middle of the open south side (38 km from the walls at its ends
  // and 56 km from the north side) keep the far-field spacing.
  const std::string spec = R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "polygon"
outer_lonlat_deg = [[-170.0, 70.0], [-168.0, 70.0], [-168.0, 70.5], [-170.0, 70.5], [-170.0, 70.0]]
[size]
spacing_km = 6.0
[size.coast]
spacing_km = 1.5
growth = 0.2
[boundary]
open = [1]
)";
  const MeshResult m = make(spec);
  std::string without = spec;
  without.erase(without.find("[size.coast]"),
                without.find("[boundary]") - without.find("[size.coast]"));
  const MeshResult plain = make(without);
  EXPECT_GT(m.coast_refinement_sides, 0);
  EXPECT_EQ(plain.coast_refinement_sides, 0);
  EXPECT_GT(m.planar.ice.size(), 2 * plain.planar.ice.size());
  // Ice elements with a vertex on the north side (lat 70.5) and on the south side's middle
  // third, by their areas' medians.
  const auto median_area = [&](const MeshResult& r, bool north) {
    std::vector<double> a;
    for (std::size_t e = 0; e < r.planar.ice.size(); ++e) {
      const auto& v = r.file.records[e].vertices;
      bool on = false;
      for (const auto& p : v) {
        on |= north
                  ? std::abs(p.lat_deg - 70.5) < 1e-6
                  : std::abs(p.lat_deg - 70.0) < 0.01 && p.lon_deg > -169.33 && p.lon_deg < -168.67;
      }
      if (on) a.push_back(shoelace(element_polygon(r, e)));
    }
    std::sort(a.begin(), a.end());
    return a.empty() ? 0.0 : a[a.size() / 2];
  };
  // Elements on a side are clipped cells with the slivers merged into them: measured at 2 to 3
  // hexagons of the spacing at the side, with or without the term (2.7 x hexagon_area(1.5 km)
  // on the north side, 2.1 x hexagon_area(6 km) on the south side, 2.2 x hexagon_area(6 km) on
  // the north side without the term). So: below 4 hexagons of 1.5 km in the north, above one
  // of 6 km in the south, and the term shrinks the northern ones by more than half the
  // (6 / 1.5)^2 = 16 it aims at.
  const double north = median_area(m, true), south = median_area(m, false);
  EXPECT_LT(north, 4.0 * hexagon_area(1.5e3)) << north;
  EXPECT_GT(south, hexagon_area(6e3)) << south;
  EXPECT_GT(median_area(plain, true), 8.0 * north);
  std::string bad = spec;
  bad.erase(bad.find("spacing_km = 1.5"), 17);
  expect_error(bad, {"bad.toml", "[size.coast]", "spacing_km", "missing"});
  bad = spec;
  bad.replace(bad.find("growth = 0.2"), 12, "grwoth = 0.2");
  expect_error(bad, {"bad.toml", "[size.coast]", "grwoth", "growth"});
}

// ---- landfast ice ----

/// The 2 x 1 deg square at 70 N with a landfast polygon over its western quarter: its edge runs
/// from (-169.5, 69.8) to (-169.6, 71.2), across the south and north sides.
std::string landfast(const std::string& where, const std::string& extra = "") {
  return std::string(R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "polygon"
outer_lonlat_deg = [[-170.0, 70.0], [-168.0, 70.0], [-168.0, 71.0], [-170.0, 71.0], [-170.0, 70.0]]
[[domain.landfast]]
)") + where +
         "\n" + extra + R"(
[size]
spacing_km = 6.0
)";
}

constexpr const char* kFastRing =
    "lonlat_deg = [[-170.5, 69.8], [-169.5, 69.8], [-169.6, 71.2], [-170.5, 71.2], [-170.5, 69.8]]";

TEST(Meshgen, LandfastIceIsSubtractedFromTheWaterAndWalledWithItsOwnGroup) {
  const MeshResult m = make(landfast(kFastRing));
  std::string square = landfast(kFastRing);
  square =
      square.substr(0, square.find("[[domain.landfast]]")) + square.substr(square.find("[size]"));
  const MeshResult w = make(square);
  EXPECT_EQ(m.landfast.polygons, 1);
  // Removed + left = the square's water (1e-6: Boost.Geometry's rescaled overlay moves the
  // new crossings by ~1e-7 of the extent); the edge takes about a quarter of the square
  // (lon -170 to about -169.55 of 2 deg).
  const double all = region_area(w.input_region), left = region_area(m.input_region);
  EXPECT_NEAR((left + m.landfast.removed_area_m2) / all, 1.0, 1e-6);
  EXPECT_GT(m.landfast.removed_area_m2 / all, 0.2);
  EXPECT_LT(m.landfast.removed_area_m2 / all, 0.25);
  // The landfast edge is group 5 (after the square's four sides); its coast elements lie on
  // the edge: their ice-side vertices 0 and 1 are on the great circle of the edge, to the
  // outline's simplification (5 % of the 6 km spacing, 300 m) plus 20 m for the plane chords of
  // the densified arcs. The west side (group 4) is under the landfast ice: no coast there.
  const auto unit = [](double lon, double lat) {
    return geom::unit_from_lonlat({geom::deg_to_rad(lon), geom::deg_to_rad(lat)});
  };
  const geom::Vec3 pole = unit(-169.5, 69.8).cross(unit(-169.6, 71.2)).normalized();
  std::map<int, int> count;
  double off_m = 0.0;
  for (const auto& r : m.file.records) {
    if (r.kind != model::ElementKind::coast) continue;
    ++count[r.group];
    if (r.group != 5) continue;
    EXPECT_TRUE(r.bond);
    for (int k = 0; k < 2; ++k) {
      const auto& p = r.vertices[k];
      off_m = std::max(
          off_m, geom::kEarthRadius_m * std::abs(std::asin(unit(p.lon_deg, p.lat_deg).dot(pole))));
    }
  }
  EXPECT_LT(off_m, 320.0);  // measured: 0.6 m
  EXPECT_GE(count[5], 15);
  EXPECT_EQ(count.count(4), 0u);
  for (int g : {1, 2, 3}) EXPECT_GT(count[g], 0) << g;
  EXPECT_GT(m.landfast.sides, 0);
  const QualityReport q = assess(m, geom::kEarthRadius_m);
  EXPECT_EQ(q.overlaps, 0);
  EXPECT_LT(q.coverage_error, 1e-9);
  EXPECT_EQ(q.bonds, q.shared_sides);
  // Free slip by name or number; another group number.
  for (const char* b : {"free_slip = [\"landfast\"]", "free_slip = [5]"}) {
    const MeshResult f = make(landfast(kFastRing) + "[boundary]\n" + std::string(b) + "\n");
    for (const auto& r : f.file.records) {
      if (r.kind == model::ElementKind::coast) {
        EXPECT_EQ(r.bond, r.group != 5) << b;
      }
    }
  }
  const MeshResult g = make(landfast(kFastRing, "group = 40"));
  int forty = 0;
  for (const auto& r : g.file.records) forty += r.group == 40;
  EXPECT_EQ(forty, count[5]);
}

TEST(Meshgen, LandfastPolygonFromAFileGivesTheSameMesh) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("qusi_landfast_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "fast.txt";
  {
    std::ofstream f(file);
    f << "# landfast edge, lon lat\n-170.5 69.8\n-169.5,69.8\n\n-169.6\t71.2  # north\n"
         "-170.5 71.2\n-170.5 69.8\n";
  }
  const std::string inline_file = model::format_element_file(make(landfast(kFastRing)).file);
  const std::string from_file =
      model::format_element_file(make(landfast("file = \"" + file.string() + "\"")).file);
  // The source line differs only in the name of the spec: compare the elements.
  ASSERT_NE(inline_file.find("[[element]]"), std::string::npos);
  EXPECT_EQ(inline_file.substr(inline_file.find("[[element]]")),
            from_file.substr(from_file.find("[[element]]")));
  // A relative name is taken from the spec's folder.
  {
    std::ofstream s(dir / "spec.toml");
    s << landfast("file = \"fast.txt\"");
  }
  EXPECT_EQ(generate_mesh(read_mesh_spec(dir / "spec.toml")).landfast.polygons, 1);
  // Bad files name the spec, the key, the file and its line.
  {
    std::ofstream f(dir / "bad.txt");
    f << "-170.5 69.8\n-169.5 69.8 3.0\n";
  }
  expect_error(landfast("file = \"" + (dir / "bad.txt").string() + "\""),
               {"bad.toml", "[[domain.landfast]] 0", "file", "bad.txt line 2", "3 numbers"});
  {
    std::ofstream f(dir / "open.txt");
    f << "-170.5 69.8\n-169.5 69.8\n-169.6 71.2\n-170.5 71.2\n";
  }
  expect_error(landfast("file = \"" + (dir / "open.txt").string() + "\""), {"bad.toml", "open"});
  expect_error(landfast("file = \"" + (dir / "none.txt").string() + "\""),
               {"bad.toml", "cannot open", "none.txt"});
  std::filesystem::remove_all(dir);
}

TEST(Meshgen, BadLandfastPolygonsAreRefused) {
  // Self-crossing (a bow tie).
  expect_error(landfast("lonlat_deg = [[-170.5, 69.8], [-169.5, 71.2], [-169.6, 69.8], "
                        "[-170.5, 71.2], [-170.5, 69.8]]"),
               {"bad.toml", "[domain]", "[[domain.landfast]] 0", "self-intersecting"});
  // Outside the domain.
  expect_error(landfast("lonlat_deg = [[-160.0, 69.8], [-159.0, 69.8], [-159.0, 70.2], "
                        "[-160.0, 70.2], [-160.0, 69.8]]"),
               {"bad.toml", "[[domain.landfast]] 0", "does not overlap the water"});
  // All the water.
  expect_error(landfast("lonlat_deg = [[-171.0, 69.5], [-167.0, 69.5], [-167.0, 71.5], "
                        "[-171.0, 71.5], [-171.0, 69.5]]"),
               {"bad.toml", "remove all the water"});
  // Both or neither of lonlat_deg and file; a group of a domain side; a repeated group.
  expect_error(landfast(std::string(kFastRing) + "\nfile = \"x.txt\""),
               {"bad.toml", "[[domain.landfast]] 0", "not both"});
  expect_error(landfast("group = 7"), {"bad.toml", "lonlat_deg", "missing"});
  expect_error(landfast(kFastRing, "group = 3"),
               {"bad.toml", "[[domain.landfast]] 0", "group", "sides are 1-4"});
  expect_error(landfast(kFastRing, std::string("group = 9\n[[domain.landfast]]\n") + kFastRing +
                                       "\ngroup = 9"),
               {"bad.toml", "[[domain.landfast]] 1", "group 9"});
  expect_error(landfast(kFastRing, "colour = 1"), {"bad.toml", "colour"});
}

TEST(Meshgen, QusiMeshReportsIslandsAndLandfastAndRefusesBadLandfast) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("qusi_mesh_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream s(dir / "good.toml");
    s << landfast(kFastRing) << "[quality]\nmin_dt_ratio = 0.0\n";
  }
  {
    std::ofstream s(dir / "bad.toml");
    s << landfast(
        "lonlat_deg = [[-160.0, 69.8], [-159.0, 69.8], [-159.0, 70.2], [-160.0, "
        "70.2], [-160.0, 69.8]]");
  }
  { std::ofstream noop(dir / "noop.py"); }  // no picture: the report's JSON is what is tested
  const auto good =
      qusi::testing::run_qusi("mesh '" + (dir / "good.toml").string() + "' --out '" +
                              (dir / "el.toml").string() + "' --report '" + (dir / "rep").string() +
                              "' --plot-script '" + (dir / "noop.py").string() + "'");
  EXPECT_EQ(good.code, 0) << good.out << good.err;
  EXPECT_NE(good.out.find("landfast ice        1 polygon(s)"), std::string::npos) << good.out;
  EXPECT_NE(good.out.find("islands             0 kept as coast"), std::string::npos) << good.out;
  const std::string json = qusi::testing::slurp(dir / "rep" / "mesh-report.json");
  EXPECT_NE(json.find("\"landfast_ice\""), std::string::npos);
  EXPECT_NE(json.find("\"islands\""), std::string::npos);
  const auto bad = qusi::testing::run_qusi("mesh '" + (dir / "bad.toml").string() + "' --out '" +
                                           (dir / "el2.toml").string() + "'");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("bad.toml: [domain]: [[domain.landfast]] 0 does not overlap the water"),
            std::string::npos)
      << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "el2.toml"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace qusi::meshgen
