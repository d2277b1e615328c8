// Broad phase (Sect. 2.1 step 4): pairs of elements whose bounding balls touch, found on the 3-D
// embedding of the sphere. The text sorts by longitude and sweeps; on the embedding a sorted
// uniform grid does the same job with no antimeridian or pole special cases and O(N log N) cost:
// elements are sorted by cell, and each scans its own and the neighbouring cells, which are
// contiguous runs of the sorted order. A spherical cap is geodesically convex, so the ball about
// the centroid through the farthest vertex contains the whole outline. Output is sorted (i < j)
// and depends on nothing but the input.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <utility>
#include <vector>

#include "core/geom/types.hpp"

namespace qusi::model {

enum class BroadPhaseMethod : std::uint8_t {
  cell_list,    ///< sorted uniform grid: O(N log N)
  brute_force,  ///< every pair: O(N²), the reference the tests compare against
};

/// Pairs (i < j) with |c_i − c_j| ≤ r_i + r_j among the active entries (active may be empty:
/// all active). Centres and radii in metres.
std::vector<std::pair<int, int>> touching_balls(
    std::span<const geom::Vec3> centres_m, std::span<const double> radii_m,
    std::span<const std::uint8_t> active = {},
    BroadPhaseMethod method = BroadPhaseMethod::cell_list);

/// The cell-list pairs of touching_balls (every element active), each visited once as (i < j)
/// in the grid's order without being stored; visiting stops when visit returns false. Memory is
/// O(N) however many pairs touch (used where a caller stops at the first pair of interest).
void visit_touching_balls(std::span<const geom::Vec3> centres_m, std::span<const double> radii_m,
                          const std::function<bool(int, int)>& visit);

}  // namespace qusi::model
