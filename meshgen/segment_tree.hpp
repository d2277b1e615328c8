// A bounding-volume hierarchy over plane segments, for the two questions the generator asks of
// thousands of coast sides many times over: the smallest graded spacing min_k (s_k + g_k d_k(x))
// over segments k with their own spacing s_k and growth g_k (the coast and island terms of the
// size function, evaluated at every candidate point, smoothing edge and merge test), and the
// nearest segment to a point (labelling the sides of a Boolean difference).
//
// Both are exact branch-and-bound searches: a node is skipped only when the lower bound
// min s + min g x (distance to its box) cannot beat the best value found, so the answer is the
// same as a loop over every segment, at a cost of tens of node visits instead of thousands.
#pragma once

#include <cstddef>
#include <vector>

#include "core/geom/types.hpp"

namespace qusi::meshgen {

struct GradedSegment {
  geom::Vec2 a, b;
  double spacing_m = 0.0;  ///< s_k: the spacing on the segment
  double growth = 0.0;     ///< g_k: spacing increase per metre of distance, > 0
};

class SegmentTree {
 public:
  SegmentTree() = default;
  explicit SegmentTree(std::vector<GradedSegment> segments);

  bool empty() const noexcept { return seg_.empty(); }
  std::size_t size() const noexcept { return seg_.size(); }

  /// min(cap, min_k s_k + g_k |x - segment k|).
  double min_graded(const geom::Vec2& x, double cap) const noexcept;

  /// Index of the segment nearest to x (ties: the lowest index); -1 when empty.
  int nearest(const geom::Vec2& x) const noexcept;

 private:
  struct Node {
    geom::Vec2 lo, hi;
    double min_s = 0.0, min_g = 0.0;
    int left = -1, right = -1;  ///< children; leaves: -1
    int begin = 0, end = 0;     ///< leaves: segments [begin, end) of seg_
  };
  int build(int begin, int end);
  std::vector<GradedSegment> seg_;
  std::vector<int> order_;  ///< seg_ position -> index given to the constructor
  std::vector<Node> node_;
};

}  // namespace qusi::meshgen
