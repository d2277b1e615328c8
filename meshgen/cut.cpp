#include "meshgen/cut.hpp"

#include <algorithm>
#include <stdexcept>

namespace qusi::meshgen {

CutResult cut_convex(std::span<const int> polygon, std::span<const CutRun> runs) {
  struct Event {
    int edge;
    double t;
    int run;
    bool entry;
  };
  const int n = static_cast<int>(polygon.size());
  std::vector<Event> ev;
  ev.reserve(2 * runs.size());
  for (int r = 0; r < static_cast<int>(runs.size()); ++r) {
    ev.push_back({runs[r].entry_edge, runs[r].entry_t, r, true});
    ev.push_back({runs[r].exit_edge, runs[r].exit_t, r, false});
  }
  std::sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) {
    if (a.edge != b.edge) return a.edge < b.edge;
    if (a.t != b.t) return a.t < b.t;
    return a.entry < b.entry;  // an exit before an entry at the same place keeps pieces apart
  });
  std::vector<int> exit_pos(runs.size());
  for (int i = 0; i < static_cast<int>(ev.size()); ++i) {
    if (!ev[i].entry) exit_pos[ev[i].run] = i;
  }
  CutResult out;
  std::vector<char> edge_walked(n, 0);
  std::vector<char> used(runs.size(), 0);
  const int ne = static_cast<int>(ev.size());
  for (int r0 = 0; r0 < static_cast<int>(runs.size()); ++r0) {
    if (used[r0]) continue;
    CutPiece piece;
    int r = r0;
    for (int guard = 0;; ++guard) {
      if (guard > ne) throw std::runtime_error("cut_convex: runs do not close");
      used[r] = 1;
      const CutRun& run = runs[r];
      for (std::size_t k = 0; k + 1 < run.points.size(); ++k) {
        piece.v.push_back(run.points[k]);
        piece.run.push_back(r);
        piece.edge.push_back(-1);
      }
      const int j = exit_pos[r];
      const int k = (j + 1) % ne;
      if (!ev[k].entry) throw std::runtime_error("cut_convex: two exits in a row");
      // Boundary from exit (edge ej) to the next entry (edge ek), counter-clockwise.
      piece.v.push_back(run.points.back());
      const int ej = ev[j].edge;
      const int ek = ev[k].edge;
      const bool same_edge_forward = ej == ek && (k > j) && ev[k].t >= ev[j].t;
      if (same_edge_forward || (ne == 2 && ej == ek && ev[k].t >= ev[j].t)) {
        piece.run.push_back(-1);
        piece.edge.push_back(ej);
      } else {
        int e = ej;
        do {
          piece.run.push_back(-1);
          piece.edge.push_back(e);
          e = (e + 1) % n;
          piece.v.push_back(polygon[e]);
          if (e != ek) edge_walked[e] = 1;
        } while (e != ek);
        piece.run.push_back(-1);
        piece.edge.push_back(ek);
      }
      r = ev[k].run;
      if (r == r0) break;
      if (used[r]) throw std::runtime_error("cut_convex: runs do not close");
    }
    // The entry point of r0 is piece.v[0]; the last pushed boundary side ends there.
    out.pieces.push_back(std::move(piece));
  }
  for (int e = 0; e < n; ++e) {
    if (edge_walked[e]) out.kept_edges.push_back(e);
  }
  return out;
}

}  // namespace qusi::meshgen
