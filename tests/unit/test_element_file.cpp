// Element files (docs/element-format.md): reading, validation with messages that name the file,
// the element (index and line) and the field, writing and round trip, and `qusi check-elements`
// end to end (exit codes 0 and 2).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/geom/sphere.hpp"
#include "core/model/element_file.hpp"
#include "core/model/errors.hpp"
#include "tests/support/cli.hpp"

#ifndef QUSI_SOURCE_DIR
#error "QUSI_SOURCE_DIR must be defined by tests/CMakeLists.txt"
#endif

namespace qusi::model {
namespace {

namespace fs = std::filesystem;

const std::string kHeader = "format = \"qusi-elements\"\nversion = 1\n";
// A valid triangle about 1 km across, counter-clockwise seen from above.
const std::string kTriangle = "vertices_lonlat_deg = [[0.0, 0.0], [0.01, 0.0], [0.0, 0.01]]\n";

// Two good elements, then `bad` as element 2, whose [[element]] header is on line 11.
std::string with_bad_element(const std::string& bad) {
  return kHeader + "\n[[element]]\nkind = \"ice\"\n" + kTriangle +
         "\n[[element]]\nkind = \"coast\"\n" + kTriangle + "[[element]]\n" + bad;
}
constexpr int kBadElementLine = 11;

std::string error_of(const std::string& text, const std::string& name = "bad.toml") {
  try {
    parse_element_file(text, name);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return {};
}

// Every message names the file, the element (index and header line) and the field, and says
// what is allowed.
void expect_names(const std::string& msg, int element, const std::string& field) {
  EXPECT_NE(msg.find("bad.toml:"), std::string::npos) << msg;
  if (element >= 0) {
    const std::string where =
        "element " + std::to_string(element) + " (line " + std::to_string(kBadElementLine) + ")";
    EXPECT_NE(msg.find(where), std::string::npos) << msg;
  }
  EXPECT_NE(msg.find("field '" + field + "'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("allowed:"), std::string::npos) << msg;
}

TEST(ElementFile, TheBadElementHelperBuildsAValidFileAroundElementTwo) {
  const ElementFile f = parse_element_file(with_bad_element("kind = \"ice\"\n" + kTriangle), "x");
  ASSERT_EQ(f.records.size(), 3u);
  EXPECT_EQ(f.records[2].line, kBadElementLine);
  EXPECT_EQ(f.records[1].kind, ElementKind::coast);
}

TEST(ElementFile, ReadsEveryKeyAndAppliesDefaults) {
  const std::string text = kHeader +
                           "[defaults]\nthickness_m = 2.5\ndensity_kg_m3 = 910\n"
                           "[[element]]\nkind = \"control\"\ngroup = 7\n" +
                           kTriangle +
                           "velocity_en_m_s = [0.1, -0.2]\nspin_rad_s = 1e-4\nbond = false\n"
                           "youngs_modulus_Pa = 5e8\n";
  const ElementFile f = parse_element_file(text, "good.toml");
  ASSERT_EQ(f.records.size(), 1u);
  const ElementRecord& r = f.records[0];
  EXPECT_EQ(r.kind, ElementKind::control);
  EXPECT_EQ(r.group, 7);
  EXPECT_EQ(r.vertices.size(), 3u);
  EXPECT_EQ(r.vertices[1], (LonLatDeg{0.01, 0.0}));
  EXPECT_EQ(r.velocity_en_m_s, Vec2(0.1, -0.2));
  EXPECT_EQ(r.spin_rad_s, 1e-4);
  EXPECT_FALSE(r.bond);
  EXPECT_EQ(r.material.thickness_m, 2.5);        // from [defaults]
  EXPECT_EQ(r.material.density_kg_m3, 910.0);    // an integer is accepted as a number
  EXPECT_EQ(r.material.youngs_modulus_Pa, 5e8);  // the element's own key wins
  EXPECT_EQ(r.material.shear_modulus_Pa, Material{}.shear_modulus_Pa);
  EXPECT_EQ(r.line, 6);
  EXPECT_EQ(bond_flags(f), std::vector<std::uint8_t>{0});
}

// ---- one test per bad-input class --------------------------------------------------------------

TEST(ElementFileBadInput, NonConvex) {
  const std::string msg = error_of(with_bad_element(
      "kind = \"ice\"\nvertices_lonlat_deg = [[0.0, 0.0], [0.01, 0.0], [0.01, 0.01], "
      "[0.005, 0.002], [0.0, 0.01]]\n"));
  expect_names(msg, 2, "vertices_lonlat_deg");
  EXPECT_NE(msg.find("non-convex at vertex 3"), std::string::npos) << msg;
}

TEST(ElementFileBadInput, Clockwise) {
  const std::string msg = error_of(with_bad_element(
      "kind = \"ice\"\nvertices_lonlat_deg = [[0.0, 0.0], [0.0, 0.01], [0.01, 0.0]]\n"));
  expect_names(msg, 2, "vertices_lonlat_deg");
  EXPECT_NE(msg.find("clockwise"), std::string::npos) << msg;
}

TEST(ElementFileBadInput, Degenerate) {
  // Three vertices on the equator: collinear, zero area.
  const std::string msg = error_of(with_bad_element(
      "kind = \"ice\"\nvertices_lonlat_deg = [[0.0, 0.0], [0.01, 0.0], [0.02, 0.0]]\n"));
  expect_names(msg, 2, "vertices_lonlat_deg");
  EXPECT_NE(msg.find("degenerate"), std::string::npos) << msg;
}

TEST(ElementFileBadInput, SelfIntersecting) {
  // A bow-tie with lobes of different size (nonzero signed area).
  const std::string msg = error_of(with_bad_element(
      "kind = \"ice\"\nvertices_lonlat_deg = [[0.0, 0.0], [0.02, 0.01], [0.02, 0.0], "
      "[0.0, 0.02]]\n"));
  expect_names(msg, 2, "vertices_lonlat_deg");
  EXPECT_NE(msg.find("self-intersecting (sides 0 and 2 cross)"), std::string::npos) << msg;
}

TEST(ElementFileBadInput, DuplicateVertices) {
  const std::string msg = error_of(with_bad_element(
      "kind = \"ice\"\nvertices_lonlat_deg = [[0.0, 0.0], [0.01, 0.0], [0.01, 0.01], "
      "[0.01, 0.01], [0.0, 0.01]]\n"));
  expect_names(msg, 2, "vertices_lonlat_deg");
  EXPECT_NE(msg.find("duplicate vertex (vertices 2 and 3 coincide)"), std::string::npos) << msg;
}

TEST(ElementFileBadInput, NaNVertex) {
  const std::string msg = error_of(with_bad_element(
      "kind = \"ice\"\nvertices_lonlat_deg = [[0.0, 0.0], [0.01, nan], [0.0, 0.01]]\n"));
  expect_names(msg, 2, "vertices_lonlat_deg");
  EXPECT_NE(msg.find("vertex 1 is [0.01, nan] (not finite)"), std::string::npos) << msg;
}

TEST(ElementFileBadInput, InfiniteMaterialAndVelocity) {
  std::string msg =
      error_of(with_bad_element("kind = \"ice\"\n" + kTriangle + "thickness_m = inf\n"));
  expect_names(msg, 2, "thickness_m");
  EXPECT_NE(msg.find("not finite"), std::string::npos) << msg;
  msg =
      error_of(with_bad_element("kind = \"ice\"\n" + kTriangle + "velocity_en_m_s = [-inf, 0]\n"));
  expect_names(msg, 2, "velocity_en_m_s");
  msg = error_of(with_bad_element("kind = \"ice\"\n" + kTriangle + "spin_rad_s = nan\n"));
  expect_names(msg, 2, "spin_rad_s");
}

TEST(ElementFileBadInput, MissingFields) {
  std::string msg = error_of(with_bad_element(kTriangle));
  expect_names(msg, 2, "kind");
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
  EXPECT_NE(msg.find("ice, coast, control"), std::string::npos) << msg;
  msg = error_of(with_bad_element("kind = \"ice\"\n"));
  expect_names(msg, 2, "vertices_lonlat_deg");
  msg = error_of("version = 1\n[[element]]\nkind = \"ice\"\n" + kTriangle);
  expect_names(msg, -1, "format");
  msg = error_of(kHeader);
  expect_names(msg, -1, "element");
}

TEST(ElementFileBadInput, WrongTypes) {
  struct Case {
    std::string body, field, says;
  };
  const std::vector<Case> cases = {
      {"kind = 1\n" + kTriangle, "kind", "is an integer, expected a string"},
      {"kind = \"ice\"\ngroup = \"north\"\n" + kTriangle, "group", "is a string"},
      {"kind = \"ice\"\ngroup = 1.5\n" + kTriangle, "group", "is a float"},
      {"kind = \"ice\"\nvertices_lonlat_deg = \"square\"\n", "vertices_lonlat_deg", "is a string"},
      {"kind = \"ice\"\nvertices_lonlat_deg = [[0.0, 0.0, 1.0], [0.01, 0.0], [0.0, 0.01]]\n",
       "vertices_lonlat_deg", "vertex 0 has 3 entries"},
      {"kind = \"ice\"\nvertices_lonlat_deg = [[0.0, 0.0], [\"a\", 0.0], [0.0, 0.01]]\n",
       "vertices_lonlat_deg", "vertex 1 entry 0 is a string"},
      {"kind = \"ice\"\n" + kTriangle + "velocity_en_m_s = [1.0, 2.0, 3.0]\n", "velocity_en_m_s",
       "has 3 entries"},
      {"kind = \"ice\"\n" + kTriangle + "bond = 1\n", "bond", "expected a boolean"},
      {"kind = \"ice\"\n" + kTriangle + "thickness_m = \"thick\"\n", "thickness_m",
       "expected a number"},
  };
  for (const Case& c : cases) {
    const std::string msg = error_of(with_bad_element(c.body));
    expect_names(msg, 2, c.field);
    EXPECT_NE(msg.find(c.says), std::string::npos) << msg;
  }
  const std::string msg = error_of(kHeader + "element = 3\n");
  expect_names(msg, -1, "element");
}

TEST(ElementFileBadInput, EmptyFile) {
  for (const std::string text : {"", "\n\n", "# only a comment\n"}) {
    const std::string msg = error_of(text);
    EXPECT_NE(msg.find("bad.toml: empty element file"), std::string::npos) << msg;
    EXPECT_NE(msg.find("allowed:"), std::string::npos) << msg;
  }
}

// Cut in the middle of element 2's vertex array: a TOML syntax error with a line, and the
// element and field it happened in.
TEST(ElementFileBadInput, TruncatedFile) {
  const std::string full = with_bad_element(
      "kind = \"ice\"\nvertices_lonlat_deg = [\n  [0.0, 0.0],\n  [0.01, 0.0],\n  [0.0, 0.01]]\n");
  // Lines 12-15: kind, "vertices_lonlat_deg = [", "  [0.0, 0.0],", "  [0.01, 0": cut on line 15.
  const std::string cut = full.substr(0, full.rfind("[0.01, 0.0],") + 8);
  const std::string msg = error_of(cut);
  EXPECT_NE(msg.find("bad.toml:15:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("TOML syntax error"), std::string::npos) << msg;
  expect_names(msg, 2, "vertices_lonlat_deg");
}

TEST(ElementFileBadInput, UnknownKeySuggestsTheNearestValidKey) {
  std::string msg = error_of(with_bad_element("kind = \"ice\"\n" + kTriangle + "thicknes_m = 2\n"));
  expect_names(msg, 2, "thicknes_m");
  EXPECT_NE(msg.find("did you mean 'thickness_m'?"), std::string::npos) << msg;
  msg = error_of(with_bad_element("kind = \"ice\"\nvertices_lonlat = [[0.0, 0.0]]\n"));
  EXPECT_NE(msg.find("did you mean 'vertices_lonlat_deg'?"), std::string::npos) << msg;
  msg = error_of(with_bad_element("kind = \"cost\"\n" + kTriangle));
  expect_names(msg, 2, "kind");
  EXPECT_NE(msg.find("did you mean 'coast'?"), std::string::npos) << msg;
  msg = error_of("formt = \"qusi-elements\"\n" + kHeader);
  expect_names(msg, -1, "formt");
  EXPECT_NE(msg.find("did you mean 'format'?"), std::string::npos) << msg;
  msg = error_of(kHeader + "[defaults]\ndensity = 900.0\n");
  EXPECT_NE(msg.find("[defaults]: field 'density'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("did you mean 'density_kg_m3'?"), std::string::npos) << msg;
}

TEST(ElementFileBadInput, OutOfRangeValues) {
  struct Case {
    std::string body, field, says;
  };
  const std::vector<Case> cases = {
      {"kind = \"ice\"\nvertices_lonlat_deg = [[-181.0, 0.0], [-180.99, 0.0], [-181.0, 0.01]]\n",
       "vertices_lonlat_deg", "vertex 0 has lon -181.0 (outside [-180, 360])"},
      {"kind = \"ice\"\nvertices_lonlat_deg = [[0.0, 89.99], [1.0, 90.01], [2.0, 89.99]]\n",
       "vertices_lonlat_deg", "vertex 1 has lat 90.01"},
      {"kind = \"ice\"\nvertices_lonlat_deg = [[0.0, 0.0], [0.01, 0.0]]\n", "vertices_lonlat_deg",
       "fewer than 3"},
      {"kind = \"ice\"\nvertices_lonlat_deg = [[0.0, -10.0], [90.0, -10.0], [180.0, -10.0], "
       "[270.0, -10.0]]\n",
       "vertices_lonlat_deg", "degrees from the element's centre"},
      {"kind = \"ice\"\ngroup = -1\n" + kTriangle, "group", "is -1"},
      {"kind = \"ice\"\n" + kTriangle + "density_kg_m3 = 0.0\n", "density_kg_m3", "not > 0"},
      {"kind = \"ice\"\n" + kTriangle + "shear_modulus_Pa = -3e8\n", "shear_modulus_Pa", "not > 0"},
  };
  for (const Case& c : cases) {
    const std::string msg = error_of(with_bad_element(c.body));
    expect_names(msg, 2, c.field);
    EXPECT_NE(msg.find(c.says), std::string::npos) << msg;
  }
  std::string many = "kind = \"ice\"\nvertices_lonlat_deg = [";
  for (int k = 0; k < 17; ++k) {
    const double t = 2.0 * geom::kPi * k / 17.0;
    many += (k ? ", [" : "[") + std::to_string(0.01 * std::cos(t)) + ", " +
            std::to_string(0.01 * std::sin(t)) + "]";
  }
  const std::string msg = error_of(with_bad_element(many + "]\n"));
  expect_names(msg, 2, "vertices_lonlat_deg");
  EXPECT_NE(msg.find("17 vertices (more than 16)"), std::string::npos) << msg;
  expect_names(error_of("format = \"qusi\"\nversion = 1\n"), -1, "format");
  expect_names(error_of("format = \"qusi-elements\"\nversion = 2\n"), -1, "version");
}

TEST(ElementFileBadInput, MissingFileNamesThePath) {
  try {
    read_element_file("/nonexistent/elements.toml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/elements.toml"), std::string::npos);
  }
}

// ---- conversion, writing and round trip --------------------------------------------------------

TEST(ElementFile, MakeElementsUsesVelocityAndSpin) {
  const std::string text = kHeader + "[[element]]\nkind = \"ice\"\n" +
                           "vertices_lonlat_deg = [[-170.0, 65.0], [-169.98, 65.0], [-169.99, "
                           "65.01]]\nvelocity_en_m_s = [0.1, -0.05]\nspin_rad_s = 2e-4\n";
  const ElementFile f = parse_element_file(text, "v.toml");
  const std::vector<Element> el = make_elements(f, geom::kEarthRadius_m);
  ASSERT_EQ(el.size(), 1u);
  const Vec2 v = velocity_en_from_omega(el[0].attitude0, el[0].omega0_rad_s, geom::kEarthRadius_m);
  // omega_from_velocity and its inverse: a 2-D rotation and a scale, exact to rounding.
  EXPECT_NEAR(v.x(), 0.1, 1e-15);
  EXPECT_NEAR(v.y(), -0.05, 1e-15);
  EXPECT_EQ(el[0].omega0_rad_s.z(), 2e-4);
  EXPECT_GT(el[0].area_m2(), 0.0);
}

TEST(ElementFile, ExamplesRoundTripByteForByte) {
  for (const char* name : {"hex7.toml", "antimeridian.toml"}) {
    const ElementFile f = read_element_file(fs::path(QUSI_SOURCE_DIR) / "cases/elements" / name);
    const std::string text = format_element_file(f);
    const ElementFile g = parse_element_file(text, "again.toml");
    ASSERT_EQ(g.records.size(), f.records.size());
    for (std::size_t i = 0; i < f.records.size(); ++i) {
      EXPECT_EQ(g.records[i].vertices, f.records[i].vertices) << name << " element " << i;
      EXPECT_EQ(g.records[i].kind, f.records[i].kind);
    }
    EXPECT_EQ(format_element_file(g), text) << name;
  }
}

TEST(ElementFile, WriterRefusesWhatTheReaderWouldRefuse) {
  ElementFile f;
  f.source = "generated";
  ElementRecord r;
  r.vertices = {{0.0, 0.0}, {0.0, 0.01}, {0.01, 0.0}};  // clockwise
  f.records.push_back(r);
  EXPECT_THROW(format_element_file(f), InputError);
  f.records[0].vertices = {{0.0, 0.0}, {0.01, 0.0}, {0.0, 0.01}};
  f.records[0].material.thickness_m = -1.0;
  EXPECT_THROW(format_element_file(f), InputError);
}

// ---- the CLI end to end ------------------------------------------------------------------------

using testing::CliRun;
using testing::run_qusi;

fs::path temp_dir() {
  const fs::path d =
      fs::temp_directory_path() / ("qusi_test_element_file_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

TEST(CheckElementsCli, GoodFileExitsZeroAndReports) {
  const CliRun r = run_qusi("check-elements '" QUSI_SOURCE_DIR "/cases/elements/hex7.toml'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("7 (ice 7, coast 0, control 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("bonds               12"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("violations          0"), std::string::npos) << r.out;
  // 7 regular hexagons of side 1 km: 7 · 3√3/2 km² = 18.19 km² (gnomonic areas differ by ~1e-7).
  EXPECT_NE(r.out.find("(18.1865 km2"), std::string::npos) << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST(CheckElementsCli, BadFileExitsTwoAndNamesTheFile) {
  const fs::path bad = temp_dir() / "clockwise.toml";
  std::ofstream(bad) << with_bad_element(
      "kind = \"ice\"\nvertices_lonlat_deg = [[0.0, 0.0], [0.0, 0.01], [0.01, 0.0]]\n");
  const CliRun r = run_qusi("check-elements '" + bad.string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(bad.string() + ":"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("element 2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("vertices_lonlat_deg"), std::string::npos) << r.err;
  const CliRun missing = run_qusi("check-elements /nonexistent/file.toml");
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("/nonexistent/file.toml"), std::string::npos) << missing.err;
  EXPECT_EQ(run_qusi("check-elements").code, 2);                              // FILE is required
  EXPECT_EQ(run_qusi("check-elements --bond-tolerance 0.5 x.toml").code, 2);  // out of range
}

// Bond-restriction violations are warnings (exit 0) unless --strict (exit 2).
TEST(CheckElementsCli, ViolationsWarnOrFailWithStrict) {
  const fs::path f = temp_dir() / "offset.toml";
  // Two squares of 0.01° whose shared meridian sides are offset by half a side.
  std::ofstream(f) << kHeader
                   << "[[element]]\nkind = \"ice\"\nvertices_lonlat_deg = [[0.0, 0.0], [0.01, "
                      "0.0], [0.01, 0.01], [0.0, 0.01]]\n"
                   << "[[element]]\nkind = \"ice\"\nvertices_lonlat_deg = [[0.01, 0.005], [0.02, "
                      "0.005], [0.02, 0.015], [0.01, 0.015]]\n";
  const CliRun r = run_qusi("check-elements '" + f.string() + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("violations          1"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("element 0 (line 3) side 1 and element 1 (line 6) side 3"),
            std::string::npos)
      << r.err;
  const CliRun strict = run_qusi("check-elements --strict '" + f.string() + "'");
  EXPECT_EQ(strict.code, 2);
  EXPECT_NE(strict.err.find(f.string()), std::string::npos) << strict.err;
}

TEST(CheckElementsCli, HelpExitsZero) {
  const CliRun r = run_qusi("check-elements --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("--bond-tolerance"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Exit codes"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace qusi::model
