// Coastal boundary elements (Sect. 5, Fig. 5d): one immovable quadrilateral per boundary side
// of the ice, sharing that side's two vertices so that it can bond to the ice element (or be
// left free, Sect. 2.6), extending landward along the bisectors of the boundary corners (the two
// quadrilaterals at a corner share the bisector side, so they neither overlap nor leave a gap).
// Depth: depth_factor x the local spacing, so that the wall is at least as thick as the ice
// elements next to it; where a quadrilateral would be non-convex or overlap another element
// (narrow spits, small islands) the depth is halved at its corners until it fits.
#pragma once

#include <vector>

#include "meshgen/size_function.hpp"
#include "meshgen/tessellate.hpp"

namespace qusi::meshgen {

struct CoastParams {
  double depth_factor = 1.0;
  std::vector<int> open_groups;  ///< boundary groups without coast elements
};

struct CoastElement {
  std::vector<int> v;  ///< counter-clockwise vertex ids (new landward vertices are appended)
  int group = 0;
  /// Mean depth (area / length of the ice sides it backs) over the local spacing there.
  double depth_fraction = 0.0;
  /// Shallower than asked because at full depth it would reach ice beyond the land (a spit, an
  /// island or a landfast piece narrower than the wall).
  bool land_limited = false;
  /// Shallower than asked because the walls from other sides of the land meet it first (a cape
  /// sharper than the wall is deep, an island smaller than two walls).
  bool shape_limited = false;
};

struct CoastStats {
  int elements = 0;
  int shrunk = 0;   ///< elements shallower than depth_factor x the local spacing
  int dropped = 0;  ///< coast sides left without a coast element (no valid shape found)
  int open_sides = 0;
  int triangles = 0;  ///< sides that got a triangle because no run shape fitted
  /// Sides on land too thin for any element whose other side is a landfast piece or a coast
  /// element (immovable): walled by it, not holes.
  int backed_by_landfast = 0;
  /// Ice elements made landfast because a side of theirs faced free ice across land of no
  /// width, where no coast element fits: the element is the wall there.
  int landfast_walls = 0;
};

/// Group of the boundary side that starts at vertex u (its BoundaryPlace).
int side_group(const PlanarMesh& mesh, int u);

std::vector<CoastElement> coast_elements(PlanarMesh& mesh, const SizeFunction& h,
                                         const CoastParams& params, CoastStats& stats);

}  // namespace qusi::meshgen
