// Robust input to `qusi mesh` (issue 13, docs/meshgen.md "Ranges", "Size limits", "Repaired
// shorelines"): self-crossing GSHHG shorelines are repaired and reported (the Ross Sea box at the
// Drygalski Ice Tongue), while a self-crossing polygon is refused naming its sides; boxes reaching
// either pole mesh; absurd requests are refused with the estimate before anything is allocated,
// and the estimate matches the count made; every documented range is the parser's, bounds
// included; degenerate boxes get messages that say what is wrong; a mesh without coast elements
// reports no coast angle. Never exit code 1 on any of them.
#include <gtest/gtest.h>

#include <sys/types.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/model/errors.hpp"
#include "meshgen/estimate.hpp"
#include "meshgen/mesh.hpp"
#include "meshgen/quality.hpp"
#include "meshgen/region.hpp"
#include "meshgen/spec.hpp"
#include "tests/support/cli.hpp"

namespace qusi::meshgen {
namespace {

namespace fs = std::filesystem;
using geom::Vec2;

std::string gshhg_box(double lon0, double lon1, double lat0, double lat1, char res,
                      double spacing_km, const std::string& extra = "") {
  std::ostringstream s;
  s.precision(12);
  s << "format = \"qusi-mesh-spec\"\nversion = 1\n[domain]\nkind = \"gshhg\"\n"
    << "lon_min_deg = " << lon0 << "\nlon_max_deg = " << lon1 << "\nlat_min_deg = " << lat0
    << "\nlat_max_deg = " << lat1 << "\nresolution = \"" << res
    << "\"\n[size]\nspacing_km = " << spacing_km << "\n"
    << extra;
  return s.str();
}

std::string message_of(const std::string& text, const GenerateOptions& opt = {}) {
  try {
    generate_mesh(parse_mesh_spec(text, "bad.toml"), opt);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void expect_sound(const MeshResult& m, const std::string& what) {
  const QualityReport q = assess(m, geom::kEarthRadius_m);
  EXPECT_GT(q.ice, 0) << what;
  EXPECT_EQ(q.overlaps, 0) << what;
  // 1e-9 as in test_meshgen.cpp: the tiling is exact up to the rounding of ~1e4 shoelace sums.
  EXPECT_LT(q.coverage_error, 1e-9) << what;
  EXPECT_EQ(q.bond_violations, 0) << what;
  EXPECT_EQ(q.bonds, q.shared_sides) << what;
}

// ---- self-crossing rings ----

TEST(MeshgenInput, RepairCutsTheTwistedLoopOfAFigureEight) {
  // A figure-eight: (0,0)-(4,4) crosses (4,2)-(0,4) at X = (8/3, 8/3). The loop X-(0,4)-(0,0)
  // runs counter-clockwise (area 16/3), the loop X-(4,4)-(4,2) clockwise (area 4/3, winding -1):
  // that twist is cut out and the ring becomes the triangle X-(0,4)-(0,0).
  PlanarRegion r;
  r.rings.push_back({{{0, 0}, {4, 4}, {4, 2}, {0, 4}}, {7, 7, 7, 7}});
  ASSERT_FALSE(side_crossings(r, 1).empty());
  const std::vector<LoopRepair> rep = repair_self_crossings(r);
  ASSERT_EQ(rep.size(), 1u);
  EXPECT_TRUE(side_crossings(r, 1).empty());
  EXPECT_TRUE(rep[0].reversed);
  EXPECT_FALSE(rep[0].now_inside);  // the twist lay outside the kept loop: now outside the region
  EXPECT_EQ(rep[0].group, 7);
  EXPECT_EQ(rep[0].removed_points, 2);
  // 1e-12: one line intersection and two shoelace sums of numbers of order 1.
  EXPECT_NEAR(rep[0].at.x(), 8.0 / 3.0, 1e-12);
  EXPECT_NEAR(rep[0].at.y(), 8.0 / 3.0, 1e-12);
  EXPECT_NEAR(rep[0].removed_area_m2, 4.0 / 3.0, 1e-12);
  EXPECT_NEAR(signed_area(r.rings[0]), 16.0 / 3.0, 1e-12);
  ASSERT_EQ(r.rings[0].p.size(), 3u);

  // A loop counted twice: a small counter-clockwise loop inside the big one, joined at a
  // crossing. It runs the ring's way, lies inside the kept loop, and its area stays inside.
  PlanarRegion n;
  n.rings.push_back({{{0, 0}, {10, 0}, {10, 10}, {4, 10}, {4, 4}, {6, 4}, {6, 12}, {0, 10}},
                     {1, 1, 1, 1, 1, 1, 1, 1}});
  const std::vector<LoopRepair> nested = repair_self_crossings(n);
  ASSERT_FALSE(nested.empty());
  EXPECT_TRUE(side_crossings(n, 1).empty());
  EXPECT_FALSE(nested[0].reversed);
  EXPECT_TRUE(nested[0].now_inside);
}

TEST(MeshgenInput, RossSeaBoxWithTheSelfCrossingDrygalskiTongueMeshesAndSaysWhatWasRepaired) {
  // The issue's box (160 E to 150 W, 80-72 S) at level i, coarse enough for CI (~0.5 s): the
  // GSHHG ring crosses itself at the Drygalski Ice Tongue (162.7-164.0 E, 75.4-75.5 S).
  // 25 km also checks the straight ring vertices: there DP left a shoreline's dip into the box as
  // two vertices on the east edge, collinear on the sphere (an invalid element before).
  const std::string text = gshhg_box(160.0, -150.0, -80.0, -72.0, 'i', 25.0);
  const MeshResult m = generate_mesh(parse_mesh_spec(text, "ross.toml"));
  expect_sound(m, "ross i");
  ASSERT_FALSE(m.repairs.empty());
  double area = 0.0;
  for (const ShorelineRepair& r : m.repairs) {
    EXPECT_GE(r.at.lon_deg, 162.7);
    EXPECT_LE(r.at.lon_deg, 164.0);
    EXPECT_GE(r.at.lat_deg, -75.5);
    EXPECT_LE(r.at.lat_deg, -75.4);
    EXPECT_EQ(r.group, kShorelineGroupBase + 4);  // GSHHS polygon 4, Antarctica's shoreline
    EXPECT_GT(r.removed_points, 0);
    area += r.removed_area_km2;
  }
  // A loop of tens of km2 (59 km2 here), far below the 8.3e5 km2 of the box's water.
  EXPECT_GT(area, 1.0);
  EXPECT_LT(area, 500.0);
  // The report says so.
  const nlohmann::json j =
      nlohmann::json::parse(report_json(m, assess(m, geom::kEarthRadius_m), "ross.toml"));
  ASSERT_EQ(j["shoreline_repairs"].size(), m.repairs.size());
  EXPECT_EQ(j["shoreline_repairs"][0]["gshhs_id"], 4);
  EXPECT_NEAR(j["shoreline_repairs"][0]["removed_area_km2"].get<double>(),
              m.repairs[0].removed_area_km2, 1e-12);
  // Level l crosses itself elsewhere (162.5 E, 76.1 S) and is repaired too.
  const MeshResult l = generate_mesh(
      parse_mesh_spec(gshhg_box(160.0, -150.0, -80.0, -72.0, 'l', 40.0), "ross-l.toml"));
  expect_sound(l, "ross l");
  EXPECT_FALSE(l.repairs.empty());
}

TEST(MeshgenInput, SelfCrossingPolygonIsRefusedNamingItsSidesAndWhereTheyCross) {
  // A bow tie: spec side 0 ([-170, 70] to [-168, 71]) crosses side 2 ([-168, 70] to [-170, 71]).
  const std::string m = message_of(R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "polygon"
outer_lonlat_deg = [[-170.0, 70.0], [-168.0, 71.0], [-168.0, 70.0], [-170.0, 71.0], [-170.0, 70.0]]
[size]
spacing_km = 5.0
)");
  for (const char* part :
       {"bad.toml", "[domain]", "outer ring (outer_lonlat_deg) is self-intersecting",
        "side 0 ([-170, 70] to [-168, 71])", "side 2 ([-168, 70] to [-170, 71])", " at [-169, 70.",
        "allowed"}) {
    EXPECT_NE(m.find(part), std::string::npos) << part << " in: " << m;
  }
  // An island crossing the outer ring: both rings and sides named.
  const std::string i = message_of(R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "polygon"
outer_lonlat_deg = [[-170.0, 70.0], [-168.0, 70.0], [-168.0, 71.0], [-170.0, 71.0], [-170.0, 70.0]]
islands_lonlat_deg = [[[-168.5, 70.4], [-167.5, 70.5], [-168.5, 70.6], [-168.5, 70.4]]]
[size]
spacing_km = 5.0
)");
  for (const char* part : {"island 0 (islands_lonlat_deg)", "outer ring (outer_lonlat_deg)",
                           "side 1 ([-168, 70] to [-168, 71])", "crosses"}) {
    EXPECT_NE(i.find(part), std::string::npos) << part << " in: " << i;
  }
}

// ---- the poles ----

TEST(MeshgenInput, BoxesReachingEitherPoleMeshWithThePoleAsOneVertex) {
  for (const auto& [text, pole] : std::vector<std::pair<std::string, double>>{
           {gshhg_box(-20.0, 20.0, 85.0, 90.0, 'l', 20.0), 90.0},
           {gshhg_box(100.0, -80.0, 85.0, 90.0, 'l', 30.0), 90.0},  // 180 deg wide
           {gshhg_box(160.0, -150.0, -90.0, -72.0, 'l', 40.0), -90.0}}) {
    MeshResult m;
    ASSERT_NO_THROW(m = generate_mesh(parse_mesh_spec(text, "pole.toml"))) << text;
    expect_sound(m, text);
    if (pole > 0.0) {  // the Arctic Ocean reaches the north pole: a vertex there
      int at_pole = 0;
      for (const auto& r : m.file.records) {
        for (const auto& v : r.vertices) at_pole += v.lat_deg == 90.0;
      }
      EXPECT_GT(at_pole, 0) << text;
    }
  }
}

// ---- size limits and the estimate ----

// A box from the equator to the pole at 200 km: 5,800 km from the projection's centre, where
// inverting the projection changes turning angles by 0.03 rad, far above the 2e-3 rad every
// plane element keeps. It used to exit 1 ("a generated element is invalid"); it is the domain's
// size, and the message says so and what would do.
TEST(MeshgenInput, ABoxTooLargeForOnePlaneIsRefusedAsSuch) {
  const std::string m = message_of(gshhg_box(-30.0, -20.0, 0.0, 90.0, 'c', 200.0,
                                             "[boundary]\nopen = [\"south\", \"east\", "
                                             "\"north\", \"west\"]\n"));
  EXPECT_NE(m.find("too far for one plane"), std::string::npos) << m;
  EXPECT_NE(m.find("[domain]"), std::string::npos) << m;
  EXPECT_NE(m.find("a smaller domain"), std::string::npos) << m;
}

std::string square(double spacing_km, double side_deg = 2.6) {
  // About 98 x 100 km at 70 N for the default side (2.6 deg of longitude, 0.9 of latitude).
  std::ostringstream s;
  s << "format = \"qusi-mesh-spec\"\nversion = 1\n[domain]\nkind = \"polygon\"\n"
    << "outer_lonlat_deg = [[-170.0, 70.0], [" << -170.0 + side_deg << ", 70.0], ["
    << -170.0 + side_deg
    << ", 70.9], [-170.0, 70.9], [-170.0, 70.0]]\n[size]\nspacing_km = " << spacing_km << "\n";
  return s.str();
}

TEST(MeshgenInput, AbsurdRequestsAreRefusedWithTheEstimateBeforeAllocating) {
  for (const double spacing_km : {0.01, 0.0011, 0.001}) {
    // Refused from the estimate, before generating (the 10 m request ran 300 s before and the
    // 1.1 m one ended in std::bad_alloc): the message is the estimate's. No wall-clock bound
    // here (speed is measured by benchmarks, not unit tests); a runaway hits ctest's timeout.
    const std::string m = message_of(square(spacing_km));
    for (const char* part : {"bad.toml", "[size]", "elements", "GB", "above the limit of 2e+06",
                             "--max-elements", "allowed"}) {
      EXPECT_NE(m.find(part), std::string::npos) << part << " in: " << m;
    }
  }
  // 10 m over the 9.73e9 m2 box (98 x 99.5 km, to 0.5 %): 9.73e9 / (sqrt(3)/2 x 100 m2) =
  // 1.12e8 elements.
  EXPECT_NE(message_of(square(0.01)).find("about 1.12e+08 elements"), std::string::npos)
      << message_of(square(0.01));
  // The memory limit, on its own.
  GenerateOptions small;
  small.max_memory_bytes = 1e6;
  const std::string mem = message_of(square(5.0), small);
  EXPECT_NE(mem.find("GB of memory available"), std::string::npos) << mem;
  // And the element limit is the option's.
  GenerateOptions few;
  few.max_elements = 10.0;
  EXPECT_NE(message_of(square(5.0), few).find("above the limit of 10 elements"), std::string::npos);
}

TEST(MeshgenInput, EstimateMatchesTheCountMade) {
  // Uniform spacing: the count made is the estimate up to the clipped cells along the outline
  // (a few % at 3 km over 100 km) and merging: 15 %.
  const MeshResult u = generate_mesh(parse_mesh_spec(square(3.0), "u.toml"));
  EXPECT_NEAR(u.estimate.ice_elements / static_cast<double>(u.planar.ice.size()), 1.0, 0.15);
  // Graded: a point refinement from 0.5 km growing at 0.2 km/km; the documented factor 1.5.
  const MeshResult g = generate_mesh(parse_mesh_spec(square(4.0) + R"([[size.refine]]
kind = "point"
lonlat_deg = [-168.7, 70.45]
spacing_km = 0.5
growth = 0.2
)",
                                                     "g.toml"));
  const double ratio = g.estimate.ice_elements / static_cast<double>(g.planar.ice.size());
  EXPECT_GT(ratio, 1.0 / 1.5);
  EXPECT_LT(ratio, 1.5);
  EXPECT_GT(g.estimate.memory_bytes, 0.0);
}

TEST(MeshgenInput, ProgressNamesEveryStageWithItsCounts) {
  std::vector<std::string> lines;
  GenerateOptions opt;
  opt.progress = [&](const std::string& l) { lines.push_back(l); };
  generate_mesh(parse_mesh_spec(square(8.0), "p.toml"), opt);
  std::string all;
  for (const auto& l : lines) all += l + "\n";
  for (const char* stage :
       {"domain: 1 rings", "estimate: about", "tessellate:", "coast: ", "sphere: "}) {
    EXPECT_NE(all.find(stage), std::string::npos) << stage << " in:\n" << all;
  }
}

// ---- documented ranges ----

struct RangeRow {
  std::string table, key, range;
};

std::vector<RangeRow> documented_ranges() {
  std::ifstream in(std::string(QUSI_SOURCE_DIR) + "/docs/meshgen.md");
  std::string line;
  std::vector<RangeRow> rows;
  bool in_section = false;
  const std::regex row(R"(^\| `([^`]+)` \| `([^`]+)` \| ([^|]+?) \|)");
  while (std::getline(in, line)) {
    if (line.rfind("### ", 0) == 0) in_section = line == "### Ranges";
    std::smatch m;
    if (in_section && std::regex_search(line, m, row)) rows.push_back({m[1], m[2], m[3]});
  }
  return rows;
}

/// A spec with every numeric key at a valid value, key = value replaced for one (table, key).
std::string spec_with(const std::string& table, const std::string& key, const std::string& value) {
  const std::vector<std::pair<std::string, std::vector<std::pair<std::string, std::string>>>>
      tables = {{"[domain]",
                 {{"kind", "\"gshhg\""},
                  {"lon_min_deg", "10.0"},
                  {"lon_max_deg", "20.0"},
                  {"lat_min_deg", "60.0"},
                  {"lat_max_deg", "61.0"},
                  {"min_island_area_km2", "0.0"}}},
                {"[size]", {{"spacing_km", "5.0"}}},
                {"[[size.refine]]",
                 {{"kind", "\"point\""},
                  {"lonlat_deg", "[15.0, 60.5]"},
                  {"spacing_km", "2.0"},
                  {"growth", "0.2"}}},
                {"[size.coast]", {{"spacing_km", "2.0"}, {"growth", "0.2"}}},
                {"[size.islands]", {{"diameter_fraction", "0.25"}, {"growth", "0.1"}}},
                {"[elements]",
                 {{"perturbation", "0.2"},
                  {"seed", "1"},
                  {"smoothing_iterations", "40"},
                  {"min_area_fraction", "0.3"},
                  {"max_aspect_ratio", "4.0"},
                  {"simplify_fraction", "0.05"},
                  {"group", "0"}}},
                {"[boundary]", {{"depth_factor", "1.0"}, {"open", "[1]"}, {"free_slip", "[2]"}}},
                {"[material]",
                 {{"thickness_m", "1.0"},
                  {"density_kg_m3", "900.0"},
                  {"youngs_modulus_Pa", "1e9"},
                  {"shear_modulus_Pa", "4e8"}}},
                {"[sphere]", {{"radius_m", "6.371e6"}}},
                {"[quality]", {{"min_dt_ratio", "0.5"}}}};
  std::string out = "format = \"qusi-mesh-spec\"\nversion = 1\n";
  bool found = false;
  for (const auto& [t, keys] : tables) {
    out += t + "\n";
    for (const auto& [k, v] : keys) {
      const bool it = t == table && k == key;
      found |= it;
      out += k + " = " + (it ? value : v) + "\n";
    }
  }
  EXPECT_TRUE(found) << table << " " << key << " has no place in the test's spec";
  return out;
}

std::string parse_message(const std::string& text) {
  try {
    parse_mesh_spec(text, "range.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string toml_number(double v, bool integer) {
  if (integer) return std::to_string(static_cast<long long>(v));
  std::ostringstream s;
  s.precision(17);
  s << std::scientific << v;
  return s.str();
}

TEST(MeshgenInput, DocumentedRangesAreTheParsers) {
  const std::vector<RangeRow> rows = documented_ranges();
  ASSERT_GE(rows.size(), 20u) << "docs/meshgen.md \"Ranges\" table not found";
  const std::regex interval(R"(^(integer )?([\[(])([^,]+), ([^\])]+)([\])])$)");
  for (const RangeRow& r : rows) {
    const bool array = r.key == "open" || r.key == "free_slip";
    const auto wrap = [&](const std::string& v) { return array ? "[" + v + "]" : v; };
    const std::string what = r.table + " " + r.key + " " + r.range;
    if (r.range == "integer >= 0") {
      EXPECT_EQ(parse_message(spec_with(r.table, r.key, wrap("0"))), "") << what;
      const std::string m = parse_message(spec_with(r.table, r.key, wrap("-1")));
      EXPECT_NE(m.find(r.key), std::string::npos) << what << ": " << m;
      EXPECT_NE(m.find(">= 0"), std::string::npos) << what << ": " << m;
      continue;
    }
    std::smatch m;
    ASSERT_TRUE(std::regex_match(r.range, m, interval)) << what;
    const bool integer = m[1].matched;
    const bool lo_in = m[2] == "[", hi_in = m[5] == "]";
    const double lo = std::stod(m[3]), hi = std::stod(m[4]);
    const std::string printed =
        std::string(m[2]) + std::string(m[3]) + ", " + std::string(m[4]) + std::string(m[5]);
    // Just beyond a bound: one unit for integers, 1e-9 relative (far above rounding of the
    // printed value, far below any meaningful step) for numbers.
    const auto beyond = [&](double b, double dir) {
      return integer ? b + dir : b + dir * std::max(std::abs(b), 1.0) * 1e-9;
    };
    for (const auto& [value, inside] : std::vector<std::pair<double, bool>>{
             {lo, lo_in}, {hi, hi_in}, {beyond(lo, -1.0), false}, {beyond(hi, 1.0), false}}) {
      const std::string text = spec_with(r.table, r.key, wrap(toml_number(value, integer)));
      const std::string msg = parse_message(text);
      // The range complaint names the key and prints the documented range as what is allowed.
      const std::size_t allowed = msg.find("; allowed: ");
      const std::string rest = allowed == std::string::npos ? "" : msg.substr(allowed + 11);
      bool range_error = msg.find("key '" + r.key + "'") != std::string::npos;
      range_error &= rest.rfind("a number in " + printed, 0) == 0 ||
                     rest.rfind("an integer in " + printed, 0) == 0 ||
                     rest.rfind("an array of group numbers in " + printed, 0) == 0;
      if (inside) {
        // A bound inside the range may still break a rule between keys (lat_min_deg = 90 is
        // never below lat_max_deg), but never this key's range.
        EXPECT_FALSE(range_error) << what << " at " << value << ": " << msg;
      } else {
        EXPECT_TRUE(range_error) << what << " at " << value << ": " << msg;
      }
    }
  }
}

// ---- degenerate boxes ----

TEST(MeshgenInput, DegenerateBoxesGetAccurateMessages) {
  const auto msg = [](double lon0, double lon1, double lat0, double lat1) {
    return parse_message(gshhg_box(lon0, lon1, lat0, lat1, 'l', 5.0));
  };
  struct Case {
    std::string m;
    std::vector<std::string> parts;
  };
  for (const Case& c : std::vector<Case>{
           {msg(10.0, 10.0, 60.0, 61.0),
            {"lon_max_deg", "equal to lon_min_deg", "no width", "at most 180 deg"}},
           {msg(-180.0, 180.0, 60.0, 61.0), {"lon_max_deg", "full circle of longitude"}},
           {msg(10.0, 10.000001, 60.0, 61.0), {"lon_max_deg", "deg wide", "at least 1e-05"}},
           {msg(10.0, -170.5, 60.0, 61.0), {"lon_max_deg", "179.5 deg wide"}},  // accepted below
           {msg(10.0, -160.0, 60.0, 61.0), {"lon_max_deg", "190 deg wide", "at most 180"}},
           {msg(10.0, 11.0, 61.0, 61.0), {"lat_max_deg", "equals lat_min_deg (61)", "no height"}},
           {msg(10.0, 11.0, 61.0, 60.0), {"lat_max_deg", "south of lat_min_deg (61)", "empty"}},
           {msg(10.0, 11.0, 61.0, 61.000001), {"lat_max_deg", "deg high", "at least 1e-05"}}}) {
    if (c.parts[1] == "179.5 deg wide") {
      EXPECT_EQ(c.m, "");  // 179.5 deg eastwards across the antimeridian is a box
      continue;
    }
    for (const std::string& p : c.parts)
      EXPECT_NE(c.m.find(p), std::string::npos) << p << ": " << c.m;
    EXPECT_EQ(c.m.find("360 deg wide"), std::string::npos) << c.m;
  }
}

// ---- the command ----

class MeshCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qusi_mesh_input_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return "mesh '" + (dir_ / name).string() + "' --out '" + (dir_ / "out.toml").string() + "'";
  }
  fs::path dir_;
};

TEST_F(MeshCli, TheIssuesRequestsGiveAMeshOrExitTwoNeverOne) {
  // 1 m spacing (the documented minimum) over a 70 x 33 m box: a mesh.
  std::ofstream(dir_ / "no-plot.py") << "\n";  // the picture is not under test here
  auto r = testing::run_qusi(write("one-metre.toml", R"(format = "qusi-mesh-spec"
version = 1
[domain]
kind = "polygon"
outer_lonlat_deg = [[-170.0, 70.0], [-169.998, 70.0], [-169.998, 70.0003], [-170.0, 70.0003], [-170.0, 70.0]]
[size]
spacing_km = 0.001
[boundary]
open = [1, 2, 3, 4]
)") + " --quiet --report '" + (dir_ / "report").string() +
                             "' --plot-script '" + (dir_ / "no-plot.py").string() + "'");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_EQ(r.err, "");  // --quiet: no progress lines
  // Every side open: no coast elements, and the report says so rather than "180 deg".
  EXPECT_NE(r.out.find("no coast elements"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("180 deg (coast)"), std::string::npos) << r.out;
  const nlohmann::json j =
      nlohmann::json::parse(testing::slurp(dir_ / "report" / "mesh-report.json"));
  EXPECT_TRUE(j["smallest_angle_deg"]["coast"].is_null()) << j["smallest_angle_deg"];
  EXPECT_EQ(j["elements"]["coast"], 0);

  // The oversized request: exit 2 with the estimate, at once.
  r = testing::run_qusi(write("huge.toml", square(0.01)));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("about 1.12e+08 elements"), std::string::npos) << r.err;
  // The 90 N box: a mesh, with progress lines on stderr.
  // The time-step target ([quality] min_dt_ratio, default 0.5) is not under test here: it is
  // set to 0 so that these check the domain alone.
  const std::string no_dt_target = "[quality]\nmin_dt_ratio = 0.0\n";
  r = testing::run_qusi(
      write("pole.toml", gshhg_box(-20.0, 20.0, 85.0, 90.0, 'l', 25.0, no_dt_target)));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("qusi mesh: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("estimate: about"), std::string::npos) << r.err;
  // The Ross Sea box: a mesh, and the repair in the text report.
  r = testing::run_qusi(
      write("ross.toml", gshhg_box(160.0, -150.0, -80.0, -72.0, 'i', 30.0, no_dt_target)) +
      " --quiet");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("repaired            GSHHS polygon 4 crosses itself at [162.8"),
            std::string::npos)
      << r.out;
  // A degenerate box: exit 2 naming the file, line and key.
  r = testing::run_qusi(write("flat.toml", gshhg_box(10.0, 10.0, 60.0, 61.0, 'l', 5.0)));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("flat.toml:6: [domain]: key 'lon_max_deg'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace qusi::meshgen
