// Space-filling curve keys (core/geom/sfc.hpp): the Hilbert index is a bijection of the grid onto
// [0, 8^bits) whose consecutive indices are face-adjacent cells, checked by enumerating every
// cell of small grids; the Morton index interleaves bits; the unit-vector keys order points on
// the sphere so that consecutive points are close.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <numeric>
#include <random>
#include <vector>

#include "core/geom/sfc.hpp"
#include "core/geom/sphere.hpp"

namespace qusi::geom {
namespace {

using Cell = std::array<std::uint32_t, 3>;

// The cells of a 2^bits grid listed by curve index; fails if two cells share an index or an
// index falls outside [0, 8^bits).
std::vector<Cell> cells_by_index(int bits, SfcCurve curve) {
  const std::uint32_t n = std::uint32_t{1} << bits;
  std::vector<Cell> by(std::size_t{n} * n * n, Cell{n, n, n});
  for (std::uint32_t x = 0; x < n; ++x) {
    for (std::uint32_t y = 0; y < n; ++y) {
      for (std::uint32_t z = 0; z < n; ++z) {
        const Cell c{x, y, z};
        const std::uint64_t k =
            curve == SfcCurve::hilbert ? hilbert_index(c, bits) : morton_index(c, bits);
        EXPECT_LT(k, by.size()) << x << " " << y << " " << z;
        if (k >= by.size()) continue;
        EXPECT_EQ(by[k][0], n) << "index " << k << " given twice";
        by[k] = c;
      }
    }
  }
  return by;
}

int manhattan(const Cell& a, const Cell& b) {
  int d = 0;
  for (int i = 0; i < 3; ++i) d += std::abs(static_cast<int>(a[i]) - static_cast<int>(b[i]));
  return d;
}

TEST(Sfc, HilbertIsABijectionWithFaceAdjacentSteps) {
  for (int bits = 1; bits <= 4; ++bits) {
    const std::vector<Cell> by = cells_by_index(bits, SfcCurve::hilbert);
    EXPECT_EQ(by.front(), (Cell{0, 0, 0})) << bits;
    for (std::size_t k = 1; k < by.size(); ++k) {
      ASSERT_EQ(manhattan(by[k - 1], by[k]), 1) << "bits " << bits << " index " << k;
    }
  }
}

TEST(Sfc, HilbertSmallestGridIsTheGrayCode) {
  // 2 × 2 × 2: the curve walks the cube's corners in reflected Gray-code order.
  const std::vector<Cell> by = cells_by_index(1, SfcCurve::hilbert);
  const std::vector<Cell> want = {{0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0},
                                  {1, 1, 0}, {1, 1, 1}, {1, 0, 1}, {1, 0, 0}};
  EXPECT_EQ(by, want);
}

TEST(Sfc, MortonInterleavesBits) {
  EXPECT_EQ(morton_index({1, 0, 0}, 1), 4u);
  EXPECT_EQ(morton_index({0, 1, 0}, 1), 2u);
  EXPECT_EQ(morton_index({0, 0, 1}, 1), 1u);
  EXPECT_EQ(morton_index({3, 0, 0}, 2), 0b100100u);
  EXPECT_EQ(morton_index({2, 1, 3}, 2), 0b101011u);
  const std::vector<Cell> by = cells_by_index(3, SfcCurve::morton);  // a bijection too
  // ... whose steps are not all face-adjacent (the Z jumps): what the Hilbert curve avoids.
  int jumps = 0;
  for (std::size_t k = 1; k < by.size(); ++k) jumps += manhattan(by[k - 1], by[k]) > 1;
  EXPECT_GT(jumps, 0);
}

TEST(Sfc, FullWidthKeysStayInSixtyThreeBits) {
  const std::uint32_t top = (std::uint32_t{1} << kSfcBits) - 1;
  EXPECT_LT(hilbert_index({top, top, top}, kSfcBits), std::uint64_t{1} << 63);
  EXPECT_EQ(morton_index({top, top, top}, kSfcBits), (std::uint64_t{1} << 63) - 1);
}

TEST(Sfc, CellOfAUnitVectorClampsAtTheFaces) {
  const std::uint32_t top = (std::uint32_t{1} << kSfcBits) - 1;
  EXPECT_EQ(sfc_cell(Vec3(1.0, -1.0, 0.0)), (Cell{top, 0, std::uint32_t{1} << (kSfcBits - 1)}));
  EXPECT_EQ(sfc_cell(Vec3(-1.0, 1.0, 0.0), 2), (Cell{0, 3, 2}));
  EXPECT_EQ(sfc_cell(Vec3(-0.49, 0.51, 0.99), 2), (Cell{1, 3, 3}));
  EXPECT_EQ(sfc_cell(Vec3(2.0, -2.0, std::nan("")), 2), (Cell{3, 0, 0}));
}

TEST(Sfc, OrderIsAPermutationWithTiesInInputOrder) {
  const std::vector<Vec3> p = {Vec3::UnitZ(), -Vec3::UnitZ(), Vec3::UnitZ(), Vec3::UnitX()};
  for (SfcCurve curve : {SfcCurve::hilbert, SfcCurve::morton}) {
    const std::vector<int> order = sfc_order(p, curve);
    std::vector<int> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, (std::vector<int>{0, 1, 2, 3}));
    const auto at = [&](int e) { return std::find(order.begin(), order.end(), e) - order.begin(); };
    EXPECT_EQ(at(2), at(0) + 1);  // the same point twice: adjacent, in input order
  }
}

// Points spread over a 200 km patch, ordered along the curve: consecutive points are close. For
// n points uniform on an area A the typical spacing is sqrt(A/n); a curve whose cells are
// face-adjacent keeps the mean step within a few spacings (observed 1.36 for Hilbert, 1.45 for
// Morton), while the input (random) order's mean step is of the order of the patch itself (0.52
// of its side, here 23 spacings). The bound 3 leaves room for the jumps a finite patch adds.
TEST(Sfc, OrderedPointsOnTheSphereAreClose) {
  const Vec3 c = unit_from_lonlat({deg_to_rad(-170.0), deg_to_rad(72.0)});
  const Mat3 enu = east_north_up(c);
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  const double side = 200e3 / kEarthRadius_m;  // patch side in radii
  const int n = 2000;
  std::vector<Vec3> p(n);
  for (Vec3& v : p)
    v = (enu.col(2) + side * (u(rng) * enu.col(0) + u(rng) * enu.col(1))).normalized();
  const double spacing = side / std::sqrt(static_cast<double>(n));
  const auto mean_step = [&](const std::vector<int>& order) {
    double s = 0.0;
    for (int k = 1; k < n; ++k) s += (p[order[k]] - p[order[k - 1]]).norm();
    return s / (n - 1) / spacing;
  };
  std::vector<int> identity(n);
  std::iota(identity.begin(), identity.end(), 0);
  const double random_step = mean_step(identity);
  const double hilbert_step = mean_step(sfc_order(p, SfcCurve::hilbert));
  const double morton_step = mean_step(sfc_order(p, SfcCurve::morton));
  EXPECT_LT(hilbert_step, 3.0);
  EXPECT_LT(morton_step, 3.0 * 2.0);  // Z-order jumps more; still far below a random order
  EXPECT_GT(random_step, 20.0);
  std::cout << "mean step / spacing: hilbert " << hilbert_step << ", morton " << morton_step
            << ", input order " << random_step << "\n";
}

}  // namespace
}  // namespace qusi::geom
