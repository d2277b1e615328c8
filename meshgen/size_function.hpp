// The target element spacing h(x) in the projection plane (Sect. 5, Fig. 5b: "mesh refinement
// may be used to specify enhanced resolution in desired regions or much lower resolution in
// others"). h is the distance between neighbouring element centres; a hexagon of spacing h has
// area (sqrt 3 / 2) h^2.
//
// h(x) = min(h_far, min over features f of (h_f + g_f d_f(x)), min over graded segments k of
// (s_k + g_k d_k(x))), with d_f the distance to a point, a polyline, or a polygon (0 inside it)
// and d_k the distance to segment k. The features are the spec's few [[size.refine]] entries;
// the graded segments are the many coast sides ([size.coast]) and the sides of kept islands,
// searched through a bounding-volume hierarchy (meshgen/segment_tree.hpp) because h is
// evaluated for every candidate point, smoothing edge and merge test. h is Lipschitz with
// constant max(g_f, g_k), which bounds how fast neighbouring elements change size.
#pragma once

#include <vector>

#include "core/geom/types.hpp"
#include "meshgen/segment_tree.hpp"

namespace qusi::meshgen {

struct SizeFeature {
  enum class Kind { point, line, polygon };
  Kind kind = Kind::point;
  std::vector<geom::Vec2> p;  ///< plane points; polygon: closed ring without repeat
  double spacing_m = 0.0;
  double growth = 0.2;
};

class SizeFunction {
 public:
  SizeFunction(double far_spacing_m, std::vector<SizeFeature> features,
               std::vector<GradedSegment> graded = {});
  double operator()(const geom::Vec2& x) const noexcept;
  double min_spacing() const noexcept { return min_; }
  double max_spacing() const noexcept { return far_; }
  double lipschitz() const noexcept { return lip_; }

 private:
  double far_;
  double min_;
  double lip_ = 0.0;
  std::vector<SizeFeature> f_;
  SegmentTree graded_;
};

/// Area of a regular hexagon whose centre spacing is h: the target element area.
inline double hexagon_area(double spacing_m) noexcept {
  return 0.8660254037844386 * spacing_m * spacing_m;
}

}  // namespace qusi::meshgen
