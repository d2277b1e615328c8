// Initial bond detection (Sect. 2.1 step 2) on hand-built element sets: lattices, the text's
// restriction (Sect. 2.3: equal sides, aligned vertex pairs), bond = false, tolerance, scale.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/geom/sphere.hpp"
#include "core/model/bond_detection.hpp"
#include "core/model/element.hpp"
#include "core/model/element_file.hpp"

#ifndef QUSI_SOURCE_DIR
#error "QUSI_SOURCE_DIR must be defined by tests/CMakeLists.txt"
#endif

namespace qusi::model {
namespace {

constexpr double kR = geom::kEarthRadius_m;

// Elements from polygons drawn on the tangent plane at (lon, lat) (metres), mapped to the sphere
// by the inverse gnomonic projection so that equal plane points give equal unit vectors.
struct Plane {
  Mat3 enu;
  explicit Plane(double lon_deg = 20.0, double lat_deg = 60.0)
      : enu(geom::east_north_up(
            geom::unit_from_lonlat({geom::deg_to_rad(lon_deg), geom::deg_to_rad(lat_deg)}))) {}
  Vec3 unit(const Vec2& x) const {
    return (x.x() * enu.col(0) + x.y() * enu.col(1) + kR * enu.col(2)).normalized();
  }
  Element element(const std::vector<Vec2>& poly) const {
    std::vector<Vec3> u;
    for (const Vec2& v : poly) u.push_back(unit(v));
    return make_element(u, kR, ElementKind::ice, 0, {});
  }
};

std::vector<Vec2> box(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

// nx x ny squares of side s; element (ix, iy) = iy * nx + ix; sides 0 bottom, 1 right, 2 top,
// 3 left.
std::vector<Element> grid(const Plane& plane, int nx, int ny, double s) {
  std::vector<Element> out;
  out.reserve(static_cast<std::size_t>(nx * ny));
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      const double x0 = (ix - 0.5 * nx) * s, y0 = (iy - 0.5 * ny) * s;
      out.push_back(plane.element(box(x0, y0, x0 + s, y0 + s)));
    }
  }
  return out;
}

TEST(BondDetection, SquareGridBondsEveryInteriorSide) {
  const std::vector<Element> el = grid(Plane(), 3, 2, 1000.0);
  const BondDetectionResult r = detect_bonds(el, {}, kR);
  // 3 x 2 lattice: 2 horizontal neighbours per row (x2 rows) + 3 vertical = 7.
  const std::vector<std::tuple<int, int, int, int>> expected = {
      {0, 1, 1, 3}, {0, 3, 2, 0}, {1, 2, 1, 3}, {1, 4, 2, 0},
      {2, 5, 2, 0}, {3, 4, 1, 3}, {4, 5, 1, 3}};
  ASSERT_EQ(r.bonds.size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    const Bond& b = r.bonds[k];
    EXPECT_EQ(std::make_tuple(b.i, b.j, b.side_i, b.side_j), expected[k]) << "bond " << k;
  }
  EXPECT_TRUE(r.violations.empty());
  // Shared corners are identical unit vectors; each element's own gnomonic round trip adds a few
  // R eps = 7e-10 m (the bound the property tests use: 64 R eps).
  EXPECT_LT(r.max_mismatch_m, 64 * kR * std::numeric_limits<double>::epsilon());
  EXPECT_GT(r.max_mismatch_m, 0.0);  // rounding is there: the mismatch is measured, not assumed
}

TEST(BondDetection, Hex7ExampleHasTwelveBonds) {
  const ElementFile f = read_element_file(QUSI_SOURCE_DIR "/cases/elements/hex7.toml");
  const std::vector<Element> el = make_elements(f, kR);
  const BondDetectionResult r = detect_bonds(el, bond_flags(f), kR);
  EXPECT_EQ(r.bonds.size(), 12u);  // 6 spokes from the centre + 6 around the ring
  int centre = 0;
  for (const Bond& b : r.bonds) centre += b.i == 0;
  EXPECT_EQ(centre, 6);
  EXPECT_TRUE(r.violations.empty());
}

TEST(BondDetection, AntimeridianExampleBondsAcrossTheDateLine) {
  const ElementFile f = read_element_file(QUSI_SOURCE_DIR "/cases/elements/antimeridian.toml");
  const BondDetectionResult r = detect_bonds(make_elements(f, kR), bond_flags(f), kR);
  EXPECT_EQ(r.bonds.size(), 7u);  // 3 x 2 squares
  EXPECT_TRUE(r.violations.empty());
}

// A T-junction: one square of side 2 next to two squares of side 1. The big square's side is
// collinear with both small sides and overlaps each over length 1, but no vertex pair matches
// on either: reported, not bonded. The two small squares share a full side: bonded.
TEST(BondDetection, TJunctionIsAViolation) {
  const Plane plane;
  const double s = 500.0;
  const std::vector<Element> el = {plane.element(box(-2 * s, 0, 0, 2 * s)),
                                   plane.element(box(0, 0, s, s)),
                                   plane.element(box(0, s, s, 2 * s))};
  const BondDetectionResult r = detect_bonds(el, {}, kR);
  ASSERT_EQ(r.bonds.size(), 1u);
  EXPECT_EQ(std::make_tuple(r.bonds[0].i, r.bonds[0].j, r.bonds[0].side_i, r.bonds[0].side_j),
            std::make_tuple(1, 2, 2, 0));
  ASSERT_EQ(r.violations.size(), 2u);
  for (const BondViolation& v : r.violations) {
    EXPECT_EQ(v.kind, BondViolationKind::unaligned);
    EXPECT_EQ(v.i, 0);
    EXPECT_EQ(v.side_i, 1);  // the big square's right side
    EXPECT_EQ(v.side_j, 3);  // each small square's left side
    // Overlap along the chord of 500 m sides: the arc/chord difference is ~(L/R)² L ~ 1e-6 m.
    EXPECT_NEAR(v.overlap_m, s, 1e-3);
  }
}

// Equal sides offset by a quarter of their length: collinear, overlapping over 3/4 of a side.
TEST(BondDetection, OffsetSidesAreAViolation) {
  const Plane plane;
  const double s = 1000.0;
  const std::vector<Element> el = {plane.element(box(-s, 0, 0, s)),
                                   plane.element(box(0, 0.25 * s, s, 1.25 * s))};
  const BondDetectionResult r = detect_bonds(el, {}, kR);
  EXPECT_TRUE(r.bonds.empty());
  ASSERT_EQ(r.violations.size(), 1u);
  EXPECT_EQ(r.violations[0].kind, BondViolationKind::unaligned);
  EXPECT_NEAR(r.violations[0].overlap_m, 0.75 * s, 1e-3);  // chord vs arc, as above
}

// Unequal sides with one common vertex: one vertex pair coincides, the other does not.
TEST(BondDetection, UnequalSidesAreAViolation) {
  const Plane plane;
  const double s = 1000.0;
  const std::vector<Element> el = {plane.element(box(-s, 0, 0, s)),
                                   plane.element(box(0, 0, 0.6 * s, 0.6 * s))};
  const BondDetectionResult r = detect_bonds(el, {}, kR);
  EXPECT_TRUE(r.bonds.empty());
  ASSERT_EQ(r.violations.size(), 1u);
  EXPECT_NEAR(r.violations[0].overlap_m, 0.6 * s, 1e-3);
}

// Squares that only touch at a corner, or sit side by side with a gap: nothing to report.
TEST(BondDetection, CornerContactAndGapsAreNeitherBondsNorViolations) {
  const Plane plane;
  const double s = 1000.0;
  const std::vector<Element> el = {plane.element(box(0, 0, s, s)),
                                   plane.element(box(s, s, 2 * s, 2 * s)),
                                   plane.element(box(-s - 1.0, 0, -1.0, s))};
  const BondDetectionResult r = detect_bonds(el, {}, kR);
  EXPECT_TRUE(r.bonds.empty());
  EXPECT_TRUE(r.violations.empty());
}

// An element labelled bond = false takes part in no bond (Sect. 2.1 step 2).
TEST(BondDetection, UnbondableElementsAreSkipped) {
  const std::vector<Element> el = grid(Plane(), 3, 1, 1000.0);
  const std::vector<std::uint8_t> flags = {1, 0, 1};
  EXPECT_EQ(detect_bonds(el, {}, kR).bonds.size(), 2u);
  EXPECT_TRUE(detect_bonds(el, flags, kR).bonds.empty());
  EXPECT_THROW(detect_bonds(el, std::vector<std::uint8_t>{1, 1}, kR), std::invalid_argument);
}

// The coincidence tolerance is rel_tol times the smaller mean side: a corner moved by half of it
// still bonds (with that mismatch), one moved by twice that does not.
TEST(BondDetection, ToleranceIsRelativeToTheSmallerElement) {
  const Plane plane;
  const double s = 1000.0;
  const double tol = 1e-6 * s;  // both mean sides are s (to O((s/R)²))
  for (const double factor : {0.5, 2.0}) {
    // Move the right square's bottom-left corner along the side (keeps the sides collinear).
    const std::vector<Vec2> right = {{0, factor * tol}, {s, 0}, {s, s}, {0, s}};
    const std::vector<Element> el = {plane.element(box(-s, 0, 0, s)), plane.element(right)};
    const BondDetectionResult r = detect_bonds(el, {}, kR);
    if (factor < 1.0) {
      ASSERT_EQ(r.bonds.size(), 1u);
      // The mismatch is the displacement, to the gnomonic scale (1 + O((s/R)²)) and rounding.
      EXPECT_NEAR(r.max_mismatch_m, factor * tol, 1e-3 * tol);
    } else {
      EXPECT_TRUE(r.bonds.empty());
      ASSERT_EQ(r.violations.size(), 1u);
      EXPECT_EQ(r.violations[0].kind, BondViolationKind::unaligned);
    }
  }
}

// Duplicate elements: the copy and the original overlap (same-direction collinear sides), and
// the neighbour's shared side now matches two sides (ambiguous): none of those is bonded.
TEST(BondDetection, DuplicateElementsAreReported) {
  const Plane plane;
  const double s = 1000.0;
  const std::vector<Element> el = {plane.element(box(-s, 0, 0, s)), plane.element(box(0, 0, s, s)),
                                   plane.element(box(0, 0, s, s))};
  const BondDetectionResult r = detect_bonds(el, {}, kR);
  EXPECT_TRUE(r.bonds.empty());
  int ambiguous = 0, same = 0;
  for (const BondViolation& v : r.violations) {
    ambiguous += v.kind == BondViolationKind::ambiguous;
    same += v.kind == BondViolationKind::same_direction;
  }
  EXPECT_EQ(ambiguous, 2);  // element 0 side 1 with element 1 and with element 2
  EXPECT_EQ(same, 4);       // elements 1 and 2: each of the four sides on itself
}

// The cell list finds the same candidates as the O(N²) search, on a set with holes, unbondable
// elements and a shifted row (violations), across the antimeridian.
TEST(BondDetection, CellListMatchesBruteForce) {
  const Plane plane(180.0, -30.0);
  const double s = 200.0;
  std::vector<Element> el;
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::uint8_t> flags;
  for (int iy = 0; iy < 30; ++iy) {
    const double shift = iy == 10 ? 0.3 * s : 0.0;
    for (int ix = 0; ix < 40; ++ix) {
      if (u(rng) < 0.1) continue;  // holes
      const double x0 = (ix - 20) * s + shift, y0 = (iy - 15) * s;
      el.push_back(plane.element(box(x0, y0, x0 + s, y0 + s)));
      flags.push_back(u(rng) < 0.9 ? 1 : 0);
    }
  }
  BondDetectionParams brute;
  brute.search = CandidateSearch::brute_force;
  const BondDetectionResult a = detect_bonds(el, flags, kR);
  const BondDetectionResult b = detect_bonds(el, flags, kR, brute);
  EXPECT_GT(a.bonds.size(), 1000u);
  EXPECT_GT(a.violations.size(), 10u);
  EXPECT_EQ(a.bonds, b.bonds);
  EXPECT_EQ(a.violations, b.violations);
  EXPECT_EQ(a.candidate_pairs, b.candidate_pairs);
  EXPECT_EQ(a.max_mismatch_m, b.max_mismatch_m);
}

// 102 400 elements: the exact lattice bond count, and a candidate count linear in N (an O(N²)
// candidate search would report ~5e9). The time is recorded for the report, not asserted.
TEST(BondDetection, HundredThousandElements) {
  const int n = 320;
  const std::vector<Element> el = grid(Plane(-60.0, 75.0), n, n, 1000.0);
  const auto t0 = std::chrono::steady_clock::now();
  const BondDetectionResult r = detect_bonds(el, {}, kR);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  RecordProperty("detect_bonds_seconds", std::to_string(seconds));
  std::printf("detect_bonds on %d elements: %.3f s, %zu candidate pairs\n", n * n, seconds,
              r.candidate_pairs);
  EXPECT_EQ(r.bonds.size(), static_cast<std::size_t>(2 * n * (n - 1)));
  EXPECT_TRUE(r.violations.empty());
  // Squares: the 8 lattice neighbours touch bounding balls (diagonals at distance √2 s = 2 r).
  EXPECT_LE(r.candidate_pairs, static_cast<std::size_t>(4 * n * n));
}

// Deterministic: two runs give identical results.
TEST(BondDetection, Deterministic) {
  const std::vector<Element> el = grid(Plane(10.0, -80.0), 20, 20, 50.0);
  const BondDetectionResult a = detect_bonds(el, {}, kR);
  const BondDetectionResult b = detect_bonds(el, {}, kR);
  EXPECT_EQ(a.bonds, b.bonds);
  EXPECT_EQ(a.violations, b.violations);
}

}  // namespace
}  // namespace qusi::model
