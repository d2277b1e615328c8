// The Delaunay triangulation of a planar point set (Sect. 5, Fig. 5b). Only delaunay.cpp
// includes CGAL: its filtered exact predicates make the triangulation correct for any input,
// including the near-cocircular points of a smoothed lattice, which a floating-point
// implementation gets wrong.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "core/geom/types.hpp"

namespace qusi::meshgen {

struct Triangulation {
  /// Finite triangles, counter-clockwise, as indices into the input points.
  std::vector<std::array<int, 3>> tri;
  /// nbr[t][k]: the triangle across the side opposite tri[t][k]; -1 outside the convex hull.
  std::vector<std::array<int, 3>> nbr;
};

/// Delaunay triangulation of distinct points (duplicates are an error: std::invalid_argument).
Triangulation delaunay(std::span<const geom::Vec2> points);

}  // namespace qusi::meshgen
