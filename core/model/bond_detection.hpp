// Initial bond detection (Sect. 2.1 step 2): element pairs that share a side whose vertex pairs
// coincide. Sides are numbered by their first vertex: side k runs from vertex k to vertex k+1.
// Counter-clockwise neighbours traverse a shared side in opposite directions, so side k of e_i
// pairs with side l of e_j when e_i.v[k] ~ e_j.v[l+1] and e_i.v[k+1] ~ e_j.v[l].
//
// Coincidence is measured in 3-D between the global vertex positions (metres), within
// rel_tol times the smaller of the two elements' mean side lengths. The text allows bonds only
// between sides "equal in length with initially aligned vertex pairs" (Sect. 2.3); sides that lie
// on one great circle and overlap over a nonzero length without that alignment (T-junctions,
// offset or unequal sides) are reported as violations and not bonded.
//
// Candidate pairs come from bounding balls (radius: the largest centroid-to-vertex distance, in
// 3-D) through the shared broad phase (core/model/broad_phase.hpp). Output is sorted and does not
// depend on anything but the input.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/model/element.hpp"

namespace qusi::model {

struct Bond {
  int i = 0;  ///< i < j
  int j = 0;
  int side_i = 0;           ///< side of e_i: vertex side_i -> side_i + 1
  int side_j = 0;           ///< side of e_j
  double mismatch_m = 0.0;  ///< larger of the two vertex-pair distances
  friend bool operator==(const Bond&, const Bond&) = default;
};

enum class BondViolationKind : std::uint8_t {
  /// Collinear sides traversed in opposite directions overlap over a nonzero length but their
  /// vertex pairs do not coincide (unequal or offset sides, T-junctions).
  unaligned,
  /// Collinear sides traversed in the same direction overlap: the two elements overlap.
  same_direction,
  /// A side whose vertices coincide with those of more than one other side (duplicate or
  /// overlapping elements); none of those pairings is bonded.
  ambiguous,
};

struct BondViolation {
  BondViolationKind kind = BondViolationKind::unaligned;
  int i = 0;  ///< i < j
  int j = 0;
  int side_i = 0;
  int side_j = 0;
  double overlap_m = 0.0;  ///< length along which the sides overlap (0 for `ambiguous`)
  friend bool operator==(const BondViolation&, const BondViolation&) = default;
};

const char* to_string(BondViolationKind kind) noexcept;

enum class CandidateSearch : std::uint8_t {
  cell_list,    ///< sorted uniform grid on the 3-D embedding: O(N log N)
  brute_force,  ///< every pair: O(N²), the reference the tests compare against
};

struct BondDetectionParams {
  /// Vertex coincidence tolerance relative to the smaller element's mean side length; also the
  /// distance (same scale) within which a side counts as lying on another side's great circle.
  double rel_tol = 1e-6;
  CandidateSearch search = CandidateSearch::cell_list;
};

struct BondDetectionResult {
  std::vector<Bond> bonds;                ///< sorted by (i, j, side_i, side_j)
  std::vector<BondViolation> violations;  ///< sorted by (i, j, side_i, side_j, kind)
  double max_mismatch_m = 0.0;            ///< largest Bond::mismatch_m (0 without bonds)
  std::size_t candidate_pairs = 0;        ///< pairs whose bounding balls touch
};

/// Bonds among elements at their initial attitudes on a sphere of radius_m. bondable is empty
/// (every element may bond) or holds one flag per element (0: takes part in no bond, Sect. 2.1
/// step 2 "unless elements are otherwise labeled"). Violations are reported among bondable
/// elements only.
BondDetectionResult detect_bonds(std::span<const Element> elements,
                                 std::span<const std::uint8_t> bondable, double radius_m,
                                 const BondDetectionParams& params = {});

}  // namespace qusi::model
