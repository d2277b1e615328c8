// Elements of the planar ice region (Sect. 5, Fig. 5b-c): a graded point set over an augmented
// region, smoothed towards equilateral Delaunay triangles (spring smoothing after Persson and
// Strang's DistMesh), displaced at random by a fraction of the local spacing (explicit seed),
// the Voronoi cells of the displaced points, clipped to the region along its rings, non-convex
// pieces split into convex ones, and pieces that are too small or too thin merged into
// neighbours, straightening the interfaces so that every element stays convex.
//
// All vertices live in one table and elements hold indices into it: a vertex shared by several
// elements is computed once, so it maps to one point on the sphere (Sect. 5) and neighbours bond.
#pragma once

#include <cstdint>
#include <vector>

#include "core/model/element.hpp"
#include "meshgen/region.hpp"
#include "meshgen/size_function.hpp"

namespace qusi::meshgen {

struct TessellationParams {
  double perturbation = 0.2;  ///< generator displacement / local spacing
  std::uint64_t seed = 1;
  int smoothing_iterations = 40;
  double min_area_fraction = 0.3;  ///< merge below this x hexagon_area(h)
  double max_aspect_ratio = 4.0;   ///< merge above this diameter / width
  /// Reshape elements whose time-step ratio (meshgen/timestep.hpp) is below this.
  double min_dt_ratio = 0.5;
  model::Material material;      ///< of the ice, for the time-step ratio
  std::vector<int> open_groups;  ///< boundary groups that are open water (no coast)
  double radius_m = 6.371e6;     ///< of the sphere, for the hexagon reference
};

struct TessellationStats {
  int generators = 0;     ///< movable points (inside or near the region)
  int fixed_points = 0;   ///< frozen points and the outer frame
  int clipped_cells = 0;  ///< cells cut by a ring
  int split_pieces = 0;   ///< convex parts made from non-convex pieces
  int merges = 0;         ///< small or thin pieces merged into a neighbour
  int reshapes = 0;       ///< bad elements re-split with a neighbour along a new chord
  int collapses = 0;      ///< sides of bad elements collapsed into a point
  int relocations = 0;    ///< vertices of bad elements moved
  int landfast = 0;       ///< bad elements on a coast made immovable coast elements
  double landfast_area_m2 = 0;
  int dropped_open = 0;  ///< bad elements on open sides left out (open water)
  double dropped_open_area_m2 = 0;
  int unmerged = 0;            ///< small or thin elements left (no convex merge found)
  int dropped_rings = 0;       ///< rings inside one cell (smaller than an element): removed
  double dropped_area_m2 = 0;  ///< their area (positive: islands added to the ice)
};

/// Where a vertex lies on the region's rings (ring -1: interior).
struct BoundaryPlace {
  int ring = -1;
  int side = -1;  ///< the side the vertex is on (a ring point: the side leaving it)
};

struct PlanarMesh {
  std::vector<Vec2> v;
  std::vector<BoundaryPlace> place;   ///< per vertex
  std::vector<std::vector<int>> ice;  ///< ice elements, counter-clockwise vertex ids
  /// Per element of `ice`: made landfast by the clean-up (written as an immovable coast element
  /// of landfast_group; coast elements are still built on its boundary sides behind it).
  std::vector<char> landfast;
  std::vector<int> landfast_group;
  PlanarRegion region;  ///< the region the elements fill (dropped rings removed)
};

PlanarMesh tessellate(const PlanarRegion& region, const SizeFunction& h,
                      const TessellationParams& params, TessellationStats& stats);

/// Diameter / minimum width of a convex polygon (1.15 for a regular hexagon).
double aspect_ratio(const std::vector<Vec2>& poly) noexcept;

/// Strictly convex, counter-clockwise, 3..16 vertices, every turning angle above min_turn_rad.
bool convex_ok(const std::vector<Vec2>& poly, double min_turn_rad) noexcept;

/// Smallest turning angle kept between consecutive sides (radians): far above the element
/// file's 1e-9 and far above the change a turning angle sees when the map projection is
/// inverted (of order element size x distance from the centre / R^2, below 1e-4 for a
/// 1000 km domain), so elements stay strictly convex on the sphere.
inline constexpr double kMinTurn_rad = 2e-3;

}  // namespace qusi::meshgen
