// Cutting a convex polygon by polylines that cross it (used for GSHHG boxes and Voronoi cells).
//
// A run enters the polygon's boundary at (entry_edge, entry_t), passes through interior points
// and leaves at (exit_edge, exit_t); edge k runs from polygon vertex k to k+1 and t in [0, 1]
// is the position along it. The kept side of every run is on its left. The kept pieces are
// traced as in GMT's shore assembly: follow a run to its exit, walk counter-clockwise along the
// boundary to the next entry, follow that run, and so on until the first run comes round again.
// Everything is combinatorial on vertex ids: positions are looked up by the caller, so shared
// points stay shared.
#pragma once

#include <span>
#include <vector>

namespace qusi::meshgen {

struct CutRun {
  int entry_edge = 0;
  double entry_t = 0.0;
  int exit_edge = 0;
  double exit_t = 0.0;
  std::vector<int> points;  ///< vertex ids from the entry point to the exit point, inclusive
};

struct CutPiece {
  std::vector<int> v;     ///< vertex ids, counter-clockwise
  std::vector<int> run;   ///< side k (v[k] -> v[k+1]): the run it lies on, or -1
  std::vector<int> edge;  ///< side k: the polygon edge it lies on (run == -1), or -1
};

struct CutResult {
  std::vector<CutPiece> pieces;
  /// Polygon edges walked over from end to end (wholly kept); for flood-filling neighbours.
  std::vector<int> kept_edges;
};

/// Pieces of the convex polygon (vertex ids, counter-clockwise) kept by the runs. Throws
/// std::runtime_error when the runs are inconsistent (an exit followed by an exit).
CutResult cut_convex(std::span<const int> polygon, std::span<const CutRun> runs);

}  // namespace qusi::meshgen
