// Space-filling curves on the sphere's 3-D embedding, for ordering elements so that elements near
// each other on the sphere are near each other in the order (docs/scaling.md: the domain
// decomposition of a run over MPI ranks cuts this order into contiguous ranges). A unit vector is
// quantised on a grid of 2^bits cells per axis over the cube [−1, 1]³ and keyed by its cell's
// index along the curve. The Hilbert curve (Skilling, "Programming the Hilbert curve", AIP Conf.
// Proc. 707, 2004) visits the cells so that consecutive cells share a face; the Morton (Z-order)
// curve interleaves the coordinates' bits and jumps at every power-of-two boundary, so its ranges
// have longer boundaries. Pure functions of their arguments: the same input gives the same order on
// every platform (integer arithmetic after one rounding of each coordinate).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/geom/types.hpp"

namespace qusi::geom {

/// Bits per axis of the unit-vector keys: 3 × 21 = 63 bits fill a 64-bit key. A cell is
/// 2/2^21 ≈ 9.5e-7 of the radius, 6 m on the Earth, far below any element.
inline constexpr int kSfcBits = 21;

enum class SfcCurve : std::uint8_t {
  hilbert,  ///< face-adjacent consecutive cells
  morton,   ///< bit interleaving (Z-order)
};

/// Index along the 3-D Hilbert curve of cell (x, y, z) of a 2^bits grid, in [0, 8^bits);
/// bits in [1, 21], every coordinate < 2^bits. Consecutive indices are face-adjacent cells
/// (tests/unit/test_sfc.cpp enumerates small grids).
std::uint64_t hilbert_index(std::array<std::uint32_t, 3> cell, int bits) noexcept;

/// Morton (Z-order) index of the same cell: bit k of x, y, z become bits 3k+2, 3k+1, 3k.
std::uint64_t morton_index(std::array<std::uint32_t, 3> cell, int bits) noexcept;

/// The cell of a point of [−1, 1]³ (a unit vector) on a 2^bits grid: each coordinate mapped
/// linearly onto [0, 2^bits) and floored; points on or beyond the cube's faces clamp to the
/// outermost cells.
std::array<std::uint32_t, 3> sfc_cell(const Vec3& unit, int bits = kSfcBits) noexcept;

/// Curve key of a unit vector: the index of its sfc_cell with kSfcBits bits per axis.
std::uint64_t sfc_key(const Vec3& unit, SfcCurve curve) noexcept;

/// The permutation that orders the points along the curve: order[k] is the index of the k-th
/// point; ties (points in one cell) keep their input order.
std::vector<int> sfc_order(std::span<const Vec3> units, SfcCurve curve);

}  // namespace qusi::geom
