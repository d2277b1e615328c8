// The contact check of issue 10 (core/model/contact_check.hpp): it finds an overlapping pair with
// neither a bond nor a candidate (with the right area), accepts bonded, candidate and
// immovable-immovable pairs, and stops a run naming the pair; initial overlaps are refused with a
// message naming both elements, the fraction and the tolerance; and contact memory grows with
// the real contacts (a lattice), not with N² (N identical elements are refused, in little memory).
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "cases/builders.hpp"
#include "cases/lattice.hpp"
#include "core/model/contact_check.hpp"
#include "core/model/errors.hpp"
#include "core/model/world.hpp"
#include "tests/support/cli.hpp"
#include "tests/support/errors.hpp"

namespace qusi::model {
namespace {

constexpr double kSide_m = 1000.0;

WorldSpec hexagon_row(int count, double gap_m) {
  WorldSpec ws;
  const cases::BuilderParams p{
      {"count", count}, {"gap_m", gap_m}, {"lat_deg", 0.0}, {"side_m", kSide_m}};
  ws.elements = make_elements(cases::build_elements("hexagon-row", p, ws.params.planet.radius_m),
                              ws.params.planet.radius_m);
  ws.params.coriolis = false;
  return ws;
}

// Moves element e of the state west along the equator by d metres (a rotation about the polar
// axis: the row lies on the equator, east of longitude 0).
void move_west(const World& w, Vector& y, int e, double d_m) {
  const Quat turn(Eigen::AngleAxisd(-d_m / w.params().planet.radius_m, Vec3::UnitZ()));
  const int k = w.free_index(e);
  ASSERT_GE(k, 0);
  Quat q;
  q.coeffs() = y.segment<4>(4 * k);
  y.segment<4>(4 * k) = (turn * q).normalized().coeffs();
}

// Face-on overlap of two aligned regular hexagons pressed together by δ: s δ + δ²/(2√3).
double hexagon_overlap_m2(double delta_m) {
  return kSide_m * delta_m + delta_m * delta_m / (2.0 * std::sqrt(3.0));
}

TEST(ContactCheck, FindsAnOverlapWithNoCandidateAndMeasuresIt) {
  World w(hexagon_row(2, 10.0));
  Vector y = w.initial_state();
  move_west(w, y, 1, 30.0);              // the 10 m gap closed and 20 m of overlap
  ASSERT_EQ(w.collisions().size(), 1u);  // within the skin at t = 0: a candidate
  EXPECT_TRUE(check_contacts(w, 0.0, y).empty());
  w.collisions().clear();
  const auto v = check_contacts(w, 0.0, y);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].i, 0);
  EXPECT_EQ(v[0].j, 1);
  // The gnomonic plane distorts the 1.7 km pair by O((L/R)²) ≈ 7e-8; 1e-6 leaves a margin and a
  // wrong projection or clipping is off by far more.
  EXPECT_NEAR(v[0].overlap_area_m2 / hexagon_overlap_m2(20.0), 1.0, 1e-6);
  // Apart again: nothing to report, with or without a candidate.
  EXPECT_TRUE(check_contacts(w, 0.0, w.initial_state()).empty());
}

TEST(ContactCheck, ABondCoversThePairAndTwoFixedElementsNeedNothing) {
  World w(hexagon_row(2, 0.0));
  ASSERT_EQ(w.bonds().size(), 1u);
  ASSERT_TRUE(w.collisions().empty());  // a bonded pair is no candidate
  Vector y = w.initial_state();
  move_west(w, y, 1, 5.0);
  EXPECT_TRUE(check_contacts(w, 0.0, y).empty());
  w.bonds().clear();
  ASSERT_EQ(check_contacts(w, 0.0, y).size(), 1u);

  // Two fixed elements that overlap (by half the initial tolerance, the most a world accepts)
  // need no contact; the same pair with a free element does.
  for (Motion second : {Motion::fixed, Motion::free}) {
    WorldSpec ws = hexagon_row(2, 0.0);
    ws.motion = {Motion::fixed, second};
    ws.bondable = {0, 0};
    const double area = 1.5 * std::sqrt(3.0) * kSide_m * kSide_m;
    const double delta = 0.5 * kInitialOverlapTolerance * area / kSide_m;
    const Quat turn(Eigen::AngleAxisd(-delta / ws.params.planet.radius_m, Vec3::UnitZ()));
    ws.elements[1].attitude0 = (turn * ws.elements[1].attitude0).normalized();
    World wf(std::move(ws));
    EXPECT_EQ(wf.collisions().size(), second == Motion::fixed ? 0u : 1u);
    wf.collisions().clear();
    EXPECT_EQ(check_contacts(wf, 0.0, wf.initial_state()).size(),
              second == Motion::fixed ? 0u : 1u);
  }
}

TEST(ContactCheck, RequireContactsStopsNamingThePairTimeAndArea) {
  World w(hexagon_row(2, 10.0));
  Vector y = w.initial_state();
  move_west(w, y, 1, 30.0);
  EXPECT_NO_THROW(require_contacts(w, 12.5, y));
  w.collisions().clear();
  try {
    require_contacts(w, 12.5, y);
    ADD_FAILURE() << "no RunFault";
  } catch (const RunFault& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("element 0 and element 1"), std::string::npos) << m;
    EXPECT_NE(m.find("t = 12.5 s"), std::string::npos) << m;
    EXPECT_NE(m.find("overlap by 20115.5 m2"), std::string::npos) << m;
  }
}

TEST(InitialOverlap, RefusedAboveTheToleranceNamingBothElements) {
  const double radius = WorldSpec{}.params.planet.radius_m;
  const double area = 1.5 * std::sqrt(3.0) * kSide_m * kSide_m;
  // Overlaps of 10× below and 10× above the tolerance, as fractions of an element's area.
  for (double fraction : {0.1 * kInitialOverlapTolerance, 10.0 * kInitialOverlapTolerance}) {
    WorldSpec ws = hexagon_row(3, 0.0);
    const double delta = fraction * area / kSide_m;
    const Quat turn(Eigen::AngleAxisd(-delta / radius, Vec3::UnitZ()));
    ws.elements[2].attitude0 = (turn * ws.elements[2].attitude0).normalized();
    const auto found = find_initial_overlap(ws.elements, radius);
    if (fraction < kInitialOverlapTolerance) {
      EXPECT_FALSE(found.has_value());
      EXPECT_NO_THROW(World{std::move(ws)});
      continue;
    }
    ASSERT_TRUE(found.has_value());
    EXPECT_EQ(found->i, 1);
    EXPECT_EQ(found->j, 2);
    // The gnomonic plane distorts the pair by O((L/R)²) ≈ 7e-8.
    EXPECT_NEAR(found->fraction / (hexagon_overlap_m2(delta) / area), 1.0, 1e-6);
    const std::string m = testing::input_error_of([&] { World w(std::move(ws)); });
    EXPECT_NE(m.find("element 1 and element 2 overlap at t = 0"), std::string::npos) << m;
    EXPECT_NE(m.find("0.001001 of the smaller element's area"), std::string::npos) << m;
    EXPECT_NE(m.find("allowed: at most 0.0001"), std::string::npos) << m;
  }
  // Bonded neighbours share sides and do not overlap.
  cases::HexLatticeSpec lattice;
  lattice.rows = 6;
  lattice.cols = 6;
  lattice.perturbation = 0.1;
  const auto elements = make_elements(cases::hex_lattice(lattice), radius);
  EXPECT_FALSE(find_initial_overlap(elements, radius).has_value());
}

// Candidates and bonds per element stay bounded as a lattice grows (memory ∝ contacts, not N²):
// a hexagon has six neighbours, so an unbonded lattice has fewer than 3 N candidate pairs.
TEST(ContactMemory, CandidatesGrowWithTheContactsNotWithNSquared) {
  for (int rows : {6, 24}) {
    cases::HexLatticeSpec lattice;
    lattice.rows = rows;
    lattice.cols = rows;
    WorldSpec ws;
    ws.elements = make_elements(cases::hex_lattice(lattice), ws.params.planet.radius_m);
    const int n = static_cast<int>(ws.elements.size());
    ws.bondable.assign(n, 0);
    World w(std::move(ws));
    EXPECT_TRUE(w.bonds().empty());
    EXPECT_LT(w.collisions().size(), 3u * static_cast<std::size_t>(n)) << rows;
    EXPECT_GT(w.collisions().size(), 2u * static_cast<std::size_t>(n) - 4u * rows) << rows;
  }
}

// The tester's case: 3,000 identical overlapping elements. Before the refusal the world held one
// candidate pair per element pair (4.5e6 of them, ~610 MB); now `qusi check-elements` and `qusi
// run` refuse the file as bad input, and the child's peak memory stays far below that.
TEST(ContactMemory, IdenticalOverlappingElementsAreRefusedInLittleMemory) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("qusi_overlap_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto elements = dir / "same.toml";
  {
    std::ofstream f(elements);
    f << "format = \"qusi-elements\"\nversion = 1\n";
    for (int k = 0; k < 3000; ++k) {
      f << "[[element]]\nkind = \"ice\"\nvertices_lonlat_deg = [[0.0, 0.0], [0.01, 0.0], [0.01, "
           "0.01], [0.0, "
           "0.01]]\n";
    }
  }
  const auto case_file = dir / "same-case.toml";
  {
    std::ofstream f(case_file);
    f << "[case]\nname = \"same\"\n[time]\ndt_s = 1.0\nt_end_s = 10.0\n[elements]\nsource = "
         "\"file\"\nfile = \""
      << elements.string() << "\"\n";
  }
  for (const std::string& args :
       {"check-elements '" + elements.string() + "'",
        "run '" + case_file.string() + "' --quiet --out '" + (dir / "out.h5").string() + "'"}) {
    const qusi::testing::CliRun r = qusi::testing::run_qusi(args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("element 0 and element 1 overlap at t = 0"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("(lines 3 and 6)"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out.h5"));
  // Peak resident memory of the largest child so far (kB on Linux): the program itself with its
  // libraries takes ~20 MB; 150 MB is a quarter of what the candidate list used to need.
  rusage usage{};
  ASSERT_EQ(getrusage(RUSAGE_CHILDREN, &usage), 0);
  EXPECT_LT(usage.ru_maxrss, 150 * 1024) << "peak RSS " << usage.ru_maxrss << " kB";
  std::filesystem::remove_all(dir);
}

// The flag reaches the run: the issue-10 case passes it (exit 0; its pair meets again 184 s in),
// and `qusi run --help` documents it.
TEST(ContactCheckCli, RunWithCheckContactsPassesTheTensionThenCollisionCase) {
  const auto out = std::filesystem::temp_directory_path() /
                   ("qusi_check_contacts_" + std::to_string(::getpid()) + ".h5");
  const qusi::testing::CliRun r = qusi::testing::run_qusi(
      "run sect3.3-tension-then-collision --check-contacts --quiet --overwrite --out '" +
      out.string() + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  std::filesystem::remove(out);
  const qusi::testing::CliRun help = qusi::testing::run_qusi("run --help");
  EXPECT_NE(help.out.find("--check-contacts"), std::string::npos) << help.out;
}

}  // namespace
}  // namespace qusi::model
