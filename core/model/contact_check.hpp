// Contact checks (issue 10, "no missed contact, ever"), independent of the broad phase they check.
//
// check_contacts finds, by brute force over every pair of elements (a bounding-ball prefilter and
// nothing else), each pair whose outlines overlap with positive area, in the contact plane the
// dynamics uses (e_j projected into e_i's tangent plane, Sect. 4.3, project_into_plane), and
// reports those that are neither bonded nor a collision candidate: a pair like that interpenetrates
// with no force at all. Two immovable elements need no contact. It is O(N²) per call, meant for the
// diagnostic mode `qusi run --check-contacts` and for tests.
//
// find_initial_overlap looks for elements that overlap each other at their initial attitudes by
// more than a fraction of the smaller one's area. Such a set is refused before the world is built:
// N identical elements would make N(N−1)/2 candidate pairs (memory ∝ N²) and N² ambiguous bond
// seeds, and no force law resolves them. It visits the broad phase's pairs one at a time and stops
// at the first offender, so its memory is O(N).
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/model/element.hpp"
#include "core/model/world.hpp"

namespace qusi::model {

/// e_j's local point (metres in e_j's tangent plane) seen in e_i's tangent plane: rotated by
/// r = M_iᵀ M_j and projected gnomonically from the sphere's centre (Sect. 4.3).
inline Vec2 project_into_plane(const Mat3& r, double radius_m, const Vec2& local_j) noexcept {
  const Vec3 x = r * Vec3(local_j.x(), local_j.y(), radius_m);
  return (radius_m / x.z()) * x.head<2>();
}

/// A pair whose outlines overlap while it has neither a bond nor a collision candidate.
struct ContactViolation {
  int i = 0, j = 0;              ///< i < j; the overlap is measured in e_i's plane
  double overlap_area_m2 = 0.0;  ///< intersection area of the two outlines
};

/// Every violation at (t, y), sorted by (i, j).
std::vector<ContactViolation> check_contacts(const World& world, double t, const Vector& y);

/// Throws RunFault naming the first violation at time t (and how many there are), if any.
void require_contacts(const World& world, double t, const Vector& y);

/// Two elements that overlap at their initial attitudes.
struct InitialOverlap {
  int i = 0, j = 0;              ///< i < j
  double overlap_area_m2 = 0.0;  ///< in e_i's tangent plane
  double fraction = 0.0;         ///< of the smaller element's area
};

/// Overlaps larger than this fraction of the smaller element's area are refused at t = 0. Elements
/// that share a side (bonded neighbours, meshes) overlap only through the rounding of their shared
/// vertices, which bond detection accepts up to 1e-6 of a side: an area of order 1e-6 of the
/// element's. 1e-4 leaves a factor 100 over that, and is still far below any overlap a case
/// could mean (a collision pressed in by 1 % of a side overlaps by ~1e-2 of the area).
inline constexpr double kInitialOverlapTolerance = 1e-4;

/// The first pair (in the broad phase's visiting order) whose initial overlap exceeds
/// tolerance × the smaller element's area; nullopt when there is none.
std::optional<InitialOverlap> find_initial_overlap(std::span<const Element> elements,
                                                   double radius_m,
                                                   double tolerance = kInitialOverlapTolerance);

/// "element I and element J overlap at t = 0 by ... of the smaller element's area; allowed: ...",
/// the text of the InputError that refuses such a set.
std::string describe(const InitialOverlap& overlap, double tolerance = kInitialOverlapTolerance);

}  // namespace qusi::model
