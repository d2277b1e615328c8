// Landfast ice edges (Sect. 5: "alternatively, a landfast ice edge can be used" instead of the
// coastline): the planar water region minus landfast-ice polygons, a Boolean difference done by
// Boost.Geometry (only this file's .cpp includes it). Every side of the result keeps the group
// of the input side it lies on: a water side keeps its shoreline, box-edge or domain-side group,
// a side along a landfast polygon gets that polygon's group, so the landfast edge becomes a
// coast of its own (coast elements, free slip by group, refinement along the coast).
//
// Clipping cells along the result is the generator's own exact walk (meshgen/tessellate.hpp);
// the difference only moves the outline, once, before any element exists.
#pragma once

#include <string>
#include <vector>

#include "meshgen/region.hpp"

namespace qusi::meshgen {

struct LandfastPolygon {
  std::vector<Vec2> p;  ///< plane points, either orientation, no repeated closing point
  int group = 0;        ///< group of the result's sides along it
  std::string name;     ///< for messages
};

struct LandfastResult {
  PlanarRegion region;         ///< outer rings counter-clockwise, holes clockwise
  double removed_area_m2 = 0;  ///< water area taken by the polygons
  int landfast_sides = 0;      ///< sides of the result along a landfast polygon
  std::string fault;           ///< non-empty: what is wrong (the region is then unusable)
};

/// water minus the union of the polygons. A fault names the polygon: one that is not a simple
/// ring, one that does not overlap the water (on land or outside the domain), a result without
/// water, or a result that is not a simple region.
LandfastResult subtract_landfast(const PlanarRegion& water,
                                 const std::vector<LandfastPolygon>& polygons);

}  // namespace qusi::meshgen
