// The planar ice region: closed rings in the projection plane (metres) with the ice on their
// left (outer boundaries counter-clockwise, islands clockwise), each side carrying the group of
// the domain side it came from (docs/meshgen.md "Labels").
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/geom/types.hpp"

namespace qusi::meshgen {

using geom::Vec2;

struct PlanarRing {
  std::vector<Vec2> p;     ///< no repeated closing point
  std::vector<int> group;  ///< group[k]: side p[k] -> p[k+1]
};

struct PlanarRegion {
  std::vector<PlanarRing> rings;
};

double signed_area(const PlanarRing& ring) noexcept;
/// Sum of the rings' signed areas: the ice area.
double region_area(const PlanarRegion& region) noexcept;
/// Smallest axis-aligned box holding every ring point: {min, max}.
std::pair<Vec2, Vec2> bounds(const PlanarRegion& region);

/// Douglas-Peucker simplification of each ring, run separately between the points where the side
/// group changes (those points, the domain's corners, are kept) with a tolerance that may vary
/// along the ring (tolerance(p) in metres at point p). Sides no longer than `min_keep` are never
/// merged away from a group change. Rings that would self-intersect or cross another ring after
/// simplification are simplified again with half the tolerance (up to 8 times, then kept as
/// they were).
PlanarRegion simplify(const PlanarRegion& region,
                      const std::function<double(const Vec2&)>& tolerance);

/// What is wrong with a region, if anything: a ring with fewer than 3 points, repeated points,
/// two sides that cross, or an empty (zero-area) region. Empty string when fine. `what` names the
/// source in messages; `ring_name(i)` describes ring i.
std::string region_fault(const PlanarRegion& region,
                         const std::function<std::string(int)>& ring_name);

/// Whether p lies inside the ring (crossing parity).
bool ring_contains(const PlanarRing& ring, const Vec2& p) noexcept;

/// Intersections between sides of the rings, as (ring, side, ring, side); adjacent sides of one
/// ring that only share their common point are not reported. At most max_report.
struct SideCrossing {
  int ring_a, side_a, ring_b, side_b;
};
std::vector<SideCrossing> side_crossings(const PlanarRegion& region, std::size_t max_report = 1);

}  // namespace qusi::meshgen

namespace qusi::meshgen {

/// One loop cut out of a ring at a self-crossing by repair_self_crossings.
struct LoopRepair {
  int ring = -1;                 ///< ring index in the region
  int group = 0;                 ///< group of the first of the two crossing sides
  Vec2 at;                       ///< the crossing point (plane)
  double removed_area_m2 = 0.0;  ///< |signed area| of the loop removed
  int removed_points = 0;        ///< ring points in that loop
  bool reversed = false;         ///< the loop ran the opposite way (a twist), not a second lobe
  bool now_inside = false;       ///< the loop's inside now belongs to the region (it lies inside
                                 ///< the kept loop of an outer ring, or outside that of a hole)
};

/// Makes every ring simple by cutting it at each of its self-crossings into its two loops and
/// keeping the loop that runs the way the whole ring does (the ice, or water, side on its left);
/// the other loop is removed. A twisted loop (winding the opposite way, its inside neither ice
/// nor land) is always the one removed; where both loops run the same way (two lobes touching,
/// or a loop counted twice inside the other) the smaller one is removed. Crossings between
/// different rings are left alone. Repairs at most max_repairs crossings; returns what was removed,
/// in the order it was done.
std::vector<LoopRepair> repair_self_crossings(PlanarRegion& region, std::size_t max_repairs = 256);

/// A point where the two sides of a crossing meet (their crossing, or for touching or collinear
/// sides an endpoint of one lying on the other).
Vec2 crossing_point(const PlanarRegion& region, const SideCrossing& c);

}  // namespace qusi::meshgen
