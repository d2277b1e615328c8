// The ice-arch diagnostics (cases/arch_diagnostics.hpp): the section crossing, the strait
// frame, the formation test, the edge walk, and a whole run whose answer is known from
// kinematics alone: unbonded floes crossing the equator at a constant speed (no forcing, no
// Coriolis: each centroid follows its meridian at 1 m/s), behind which a pack at rest stays.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "app/runner.hpp"
#include "cases/arch_diagnostics.hpp"
#include "cases/case_config.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/h5.hpp"
#include "tests/support/errors.hpp"

namespace qusi::cases {
namespace {

namespace fs = std::filesystem;
namespace h5 = model::h5;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kR = 6.371e6;

#define EXPECT_HAS(msg, part)                               \
  EXPECT_NE(std::string(msg).find(part), std::string::npos) \
      << "'" << (part) << "' not in: " << (msg)

Vec3 at(double lon_deg, double lat_deg) {
  return geom::unit_from_lonlat({lon_deg * kDeg, lat_deg * kDeg});
}

// The equator from 1 W to 1 E, downstream to the south.
ArchDiagnosticsConfig equator_section() {
  ArchDiagnosticsConfig c;
  c.enabled = true;
  c.section_lonlat_deg = {{{-1.0, 0.0}, {1.0, 0.0}}};
  c.downstream_lonlat_deg = {0.0, -1.0};
  return c;
}

TEST(ArchSection, CrossingCountsDirectionAndStaysWithinTheSection) {
  const StraitFrame f = make_strait_frame(equator_section(), kR, "test");
  EXPECT_EQ(section_crossing(f, at(0.2, 0.01), at(0.2, -0.01)), 1);    // north to south
  EXPECT_EQ(section_crossing(f, at(0.2, -0.01), at(0.2, 0.01)), -1);   // back north
  EXPECT_EQ(section_crossing(f, at(0.2, 0.02), at(0.2, 0.01)), 0);     // no crossing
  EXPECT_EQ(section_crossing(f, at(1.5, 0.01), at(1.5, -0.01)), 0);    // east of the section
  EXPECT_EQ(section_crossing(f, at(-1.5, 0.01), at(-1.5, -0.01)), 0);  // west of it
  // Onto the section counts as downstream, so on-then-off is one crossing, not two.
  EXPECT_EQ(section_crossing(f, at(0.0, 0.01), at(0.0, 0.0)), 1);
  EXPECT_EQ(section_crossing(f, at(0.0, 0.0), at(0.0, -0.01)), 0);
}

TEST(ArchSection, StraitCoordinatesAreDistancesAlongAndAcrossTheAxis) {
  const StraitFrame f = make_strait_frame(equator_section(), kR, "test");
  EXPECT_NEAR(f.section_length_m, kR * 2.0 * kDeg, 1e-6);
  // 0.5 deg south of the midpoint: s = R tan(0.5 deg) downstream, w = 0. Gnomonic, so tan.
  const Vec2 sw = strait_coordinates(f, at(0.0, -0.5));
  EXPECT_NEAR(sw.x(), kR * std::tan(0.5 * kDeg), 1e-6);
  EXPECT_NEAR(sw.y(), 0.0, 1e-6);
  // Facing south seen from above, east is on the left: w > 0 there.
  const Vec2 east = strait_coordinates(f, at(0.3, 0.0));
  EXPECT_NEAR(east.x(), 0.0, 1e-6);
  EXPECT_NEAR(east.y(), kR * std::tan(0.3 * kDeg), 1e-6);
}

TEST(ArchSection, AnAxisOriginMovesWhereTheArchIsMeasuredFromButNotTheSection) {
  ArchDiagnosticsConfig c = equator_section();
  c.axis_origin_given = true;
  c.axis_origin_lonlat_deg = {0.0, 0.5};  // 0.5 deg north of the section
  const StraitFrame f = make_strait_frame(c, kR, "test");
  EXPECT_NEAR(strait_coordinates(f, at(0.0, 0.0)).x(), kR * std::tan(0.5 * kDeg), 1e-6);
  EXPECT_NEAR(strait_coordinates(f, at(0.0, 0.5)).x(), 0.0, 1e-6);
  EXPECT_EQ(section_crossing(f, at(0.2, 0.01), at(0.2, -0.01)), 1);  // still the equator
  EXPECT_EQ(section_crossing(f, at(0.2, 0.51), at(0.2, 0.49)), 0);
}

TEST(ArchSection, DegenerateSectionsAreRefusedNamingTheKey) {
  ArchDiagnosticsConfig c = equator_section();
  c.section_lonlat_deg[1] = c.section_lonlat_deg[0];
  EXPECT_HAS(qusi::testing::input_error_of([&] { make_strait_frame(c, kR, "a.toml"); }),
             "a.toml: [diagnostics.arch]: key 'section_lonlat_deg': the two ends coincide");
  c = equator_section();
  c.downstream_lonlat_deg = {20.0, 0.0};  // on the equator's great circle
  EXPECT_HAS(qusi::testing::input_error_of([&] { make_strait_frame(c, kR, "a.toml"); }),
             "key 'downstream_lonlat_deg': the point lies on the section's great circle");
}

TEST(ArchSection, CaseKeysAreCheckedWhereTheTableIsGiven) {
  const std::string head =
      "[case]\nname = \"a\"\n[time]\ndt_s = 1.0\nt_end_s = 2.0\n[elements]\n"
      "source = \"lattice\"\n";
  EXPECT_FALSE(parse_case_file(head, "a.toml", {}).arch.enabled);
  const auto error = [&](const std::string& table) {
    return qusi::testing::input_error_of(
        [&] { parse_case_file(head + "[diagnostics.arch]\n" + table, "a.toml", {}); });
  };
  EXPECT_HAS(error("downstream_lonlat_deg = [0.0, -1.0]\n"),
             "[diagnostics.arch]: key 'section_lonlat_deg': missing (required)");
  EXPECT_HAS(error("section_lonlat_deg = [[0.0, 0.0]]\ndownstream_lonlat_deg = [0.0, -1.0]\n"),
             "key 'section_lonlat_deg': has 1 entries; allowed: an array of 2 [lon, lat] pairs");
  EXPECT_HAS(error("section_lonlat_deg = [[0.0, 0.0], [1.0, 95.0]]\n"
                   "downstream_lonlat_deg = [0.0, -1.0]\n"),
             "[1, 95] is out of range");
  EXPECT_HAS(error("section_lonlat_deg = [[0.0, 0.0], [1.0, 0.0]]\n"
                   "downstream_lonlat_deg = [0.0, -1.0]\nbins = 0\n"),
             "key 'bins': 0 is out of range; allowed: an integer in [1, 1000]");
  const CaseConfig ok = parse_case_file(head +
                                            "[diagnostics.arch]\nsection_lonlat_deg = [[0.0, 0.0], "
                                            "[1.0, 0.0]]\ndownstream_lonlat_deg = [0.5, -1.0]\n",
                                        "a.toml", {});
  EXPECT_TRUE(ok.arch.enabled);
  EXPECT_EQ(ok.arch.section_lonlat_deg[1][0], 1.0);
  EXPECT_EQ(ok.arch.downstream_lonlat_deg[1], -1.0);
}

TEST(ArchFormation, FlowThatStopsFormsAnArchAtTheEndOfTheLastHighWindow) {
  // Hourly samples; 100 m2/s until 10 h, then nothing. With a 6 h window the averaged flux is
  // 100 (10 h - (t - 6 h)) / 6 h after 10 h, below 10 m2/s from t > 15.4 h: the last sample at
  // or above it is 15 h.
  std::vector<double> t, c;
  for (int h = 0; h <= 40; ++h) {
    t.push_back(3600.0 * h);
    c.push_back(100.0 * 3600.0 * std::min(h, 10));
  }
  const ArchFormation a = detect_arch(t, c, 10.0, 6 * 3600.0, 12 * 3600.0, true);
  EXPECT_TRUE(a.formed);
  EXPECT_DOUBLE_EQ(a.time_s, 15 * 3600.0);
  EXPECT_TRUE(std::isnan(a.window_flux_m2_s[5]));  // before one window has passed
  EXPECT_DOUBLE_EQ(a.window_flux_m2_s[6], 100.0);
  EXPECT_DOUBLE_EQ(a.window_flux_m2_s[13], 100.0 * 3.0 / 6.0);

  // No pack left upstream: the flux stopped because the ice has gone.
  EXPECT_FALSE(detect_arch(t, c, 10.0, 6 * 3600.0, 12 * 3600.0, false).formed);
  // The quiet spell (25 h) is shorter than required.
  EXPECT_FALSE(detect_arch(t, c, 10.0, 6 * 3600.0, 30 * 3600.0, true).formed);
  // Never any flow: a pack that never moved has not formed an arch.
  const std::vector<double> still(t.size(), 0.0);
  const ArchFormation none = detect_arch(t, still, 10.0, 6 * 3600.0, 12 * 3600.0, true);
  EXPECT_FALSE(none.formed);
  EXPECT_TRUE(std::isnan(none.time_s));
  // Flow to the end: no arch.
  std::vector<double> always;
  for (double x : t) always.push_back(100.0 * x);
  EXPECT_FALSE(detect_arch(t, always, 10.0, 6 * 3600.0, 12 * 3600.0, true).formed);
}

TEST(ArchEdge, TheWalkStopsAtTheFirstMovingElement) {
  // Three bins over w in [-3, 3) km. Bin 0: stationary at s = -50, -45, -40 km, moving at -38,
  // stationary (stuck beyond the arch) at +10: edge -40 km. Bin 1: the first is moving: NaN.
  // Bin 2: empty: NaN. Upstream of -60 km nothing is seen, so bin 1's -70 km element is not.
  const std::vector<EdgeSample> ice{
      {{-45e3, -2.5e3}, 0.0}, {{-50e3, -2.0e3}, 0.001}, {{10e3, -2.9e3}, 0.0},
      {{-38e3, -2.1e3}, 0.3}, {{-40e3, -1.5e3}, 0.005}, {{-20e3, 0.5e3}, 0.2},
      {{-10e3, 0.9e3}, 0.0},  {{-70e3, 0.2e3}, 0.0},
  };
  const std::vector<double> edge = arch_edge_profile(ice, 3e3, 60e3, 0.01, 3);
  ASSERT_EQ(edge.size(), 3u);
  EXPECT_DOUBLE_EQ(edge[0], -40e3);
  EXPECT_TRUE(std::isnan(edge[1]));
  EXPECT_TRUE(std::isnan(edge[2]));
  EXPECT_DOUBLE_EQ(arch_position(edge), -40e3);
  const std::vector<double> four{-10.0, std::nan(""), -30.0, -20.0, -1000.0};
  EXPECT_DOUBLE_EQ(arch_position(four), -25.0);  // the median, not the mean
}

// ---- a whole run ---------------------------------------------------------------------------

// tests/data/arch/arch-kinematics.toml (its comment says what the floes do).
const fs::path kCase = fs::path(QUSI_SOURCE_DIR) / "tests/data/arch/arch-kinematics.toml";

class ArchRun : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qusi-arch-test-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(ArchRun, FloesCrossingAtConstantSpeedGiveTheKinematicFluxAndTheArchBehindThem) {
  const CaseConfig config = read_case_file(kCase);
  app::RunOptions opt;
  opt.output = dir_ / "run.h5";
  const app::RunSummary s = app::run_case(config, opt);
  ASSERT_FALSE(s.diagnostics.empty());

  const h5::File f = h5::File::open_read_only(dir_ / "run.h5");
  const auto area = f.read<double>("elements/area_m2").values;
  const auto lonlat = f.open_dataset("frames/lonlat_deg").read_rows<double>(0, 1).values;
  const auto velocity = f.open_dataset("frames/velocity_en_m_s").read_rows<double>(0, 1).values;
  const h5::Group g = f.open_group("diagnostics/arch");
  const auto t = g.read<double>("time").values;
  const auto cumulative = g.read<double>("cumulative_area_m2").values;

  // Expected from the initial state alone: element e crosses at R lat_e / (1 m/s), counted in
  // the first frame at or after it.
  double moving_area = 0.0, last_crossing = 0.0, south_of_pack = -1e300;
  std::size_t moving = 0;
  for (std::size_t e = 0; e < area.size(); ++e) {
    const double lat = lonlat[2 * e + 1] * kDeg;
    if (velocity[2 * e + 1] < -0.5) {
      ++moving;
      moving_area += area[e];
      last_crossing = std::max(last_crossing, kR * lat);
    } else {
      south_of_pack = std::max(south_of_pack, -kR * std::tan(lat));  // s of the pack's edge
    }
  }
  ASSERT_EQ(moving, 24u);
  for (std::size_t k = 0; k < t.size(); ++k) {
    double expected = 0.0;
    for (std::size_t e = 0; e < area.size(); ++e) {
      // The margin of 1 s keeps away from a crossing that falls within a step of a frame; none
      // of these 24 crossings does (checked by the equality holding at every frame).
      const double crossing = kR * lonlat[2 * e + 1] * kDeg;
      if (velocity[2 * e + 1] < -0.5 && crossing <= t[k] - 1.0) expected += area[e];
    }
    EXPECT_NEAR(cumulative[k], expected, 1e-6 * moving_area) << "frame " << k;
  }
  EXPECT_NEAR(cumulative.back(), moving_area, 1e-9 * moving_area);

  // The last crossing is seen in the first frame at or after it; the 30 min window then holds
  // flux until one frame before it has passed entirely.
  const double seen = 60.0 * std::ceil(last_crossing / 60.0);
  EXPECT_EQ(g.read_attribute<std::int64_t>("arch_formed"), 1);
  EXPECT_DOUBLE_EQ(g.read_attribute<double>("arch_formation_time_s"), seen + 1800.0 - 60.0);
  // The pack's southern edge: its southernmost row, R tan(lat) upstream of the section (the
  // pack does not move: no force acts on it). 1 m: the pack's centroids are exact to rounding.
  EXPECT_NEAR(g.read_attribute<double>("arch_position_m"), south_of_pack, 1.0);
  EXPECT_LT(g.read_attribute<double>("arch_position_m"), 0.0);  // upstream of the section
  // The run summary carries the same numbers.
  EXPECT_EQ(s.diagnostics.front().first, "arch_formed");
  EXPECT_EQ(s.diagnostics.front().second, 1.0);
}

}  // namespace
}  // namespace qusi::cases
