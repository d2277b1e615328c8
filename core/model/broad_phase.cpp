#include "core/model/broad_phase.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <tuple>

namespace qusi::model {

namespace {

bool touch(const geom::Vec3& a, const geom::Vec3& b, double reach) noexcept {
  return (a - b).squaredNorm() <= reach * reach;
}

// The cell-list scan: every touching pair among the active entries once, as (i < j), in the
// grid's order; stops when visit returns false.
void visit_cells(std::span<const geom::Vec3> centres, std::span<const double> radii,
                 std::span<const std::uint8_t> active, const std::function<bool(int, int)>& visit) {
  const int n = static_cast<int>(centres.size());
  const auto on = [&](int e) { return active.empty() || active[e] != 0; };
  // Cells no smaller than the largest touching distance: a touching pair shares a cell or sits in
  // neighbouring ones.
  double cell = 0.0;
  for (int e = 0; e < n; ++e) {
    if (on(e)) cell = std::max(cell, 2.0 * radii[e]);
  }
  if (!(cell > 0.0) || !std::isfinite(cell)) return;
  using Key = std::array<std::int64_t, 3>;
  struct Entry {
    Key key;
    int e;
  };
  std::vector<Entry> entries;
  entries.reserve(n);
  for (int e = 0; e < n; ++e) {
    if (!on(e)) continue;
    const geom::Vec3 c = centres[e] / cell;
    entries.push_back({{static_cast<std::int64_t>(std::floor(c.x())),
                        static_cast<std::int64_t>(std::floor(c.y())),
                        static_cast<std::int64_t>(std::floor(c.z()))},
                       e});
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return std::tie(a.key, a.e) < std::tie(b.key, b.e);
  });
  // One cursor per neighbouring column (dx, dy): the start of the run of cells (x+dx, y+dy, z-1)
  // only moves forward as the entries are visited in key order (adding a fixed offset to every
  // key keeps their lexicographic order), so the cursors replace a binary search over all
  // entries per entry and column, a cache miss per step at 10^6 elements.
  std::array<std::vector<Entry>::const_iterator, 6> cursor;
  cursor.fill(entries.cbegin());
  for (const Entry& a : entries) {
    int column = 0;
    for (std::int64_t dx = 0; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy, ++column) {
        // Cells (x+dx, y+dy, z-1 .. z+1) are one contiguous run of the sorted order. Scanning
        // dx = 0, 1 from every entry meets a pair in neighbouring x once (from the lower x) and a
        // pair in the same x twice; the second is dropped below.
        const Key lo = {a.key[0] + dx, a.key[1] + dy, a.key[2] - 1};
        const Key hi = {a.key[0] + dx, a.key[1] + dy, a.key[2] + 1};
        auto& start = cursor[static_cast<std::size_t>(column)];
        while (start != entries.cend() && start->key < lo) ++start;
        for (auto it = start; it != entries.cend() && it->key <= hi; ++it) {
          const int b = it->e;
          if (b == a.e) continue;
          if (dx == 0 && b < a.e) continue;  // same x: keep the visit from the smaller index
          if (touch(centres[a.e], centres[b], radii[a.e] + radii[b]) &&
              !visit(std::min(a.e, b), std::max(a.e, b))) {
            return;
          }
        }
      }
    }
  }
}

}  // namespace

std::vector<std::pair<int, int>> touching_balls(std::span<const geom::Vec3> centres,
                                                std::span<const double> radii,
                                                std::span<const std::uint8_t> active,
                                                BroadPhaseMethod method) {
  const int n = static_cast<int>(centres.size());
  const auto on = [&](int e) { return active.empty() || active[e] != 0; };
  std::vector<std::pair<int, int>> out;
  if (method == BroadPhaseMethod::brute_force) {
    for (int a = 0; a < n; ++a) {
      if (!on(a)) continue;
      for (int b = a + 1; b < n; ++b) {
        if (on(b) && touch(centres[a], centres[b], radii[a] + radii[b])) out.emplace_back(a, b);
      }
    }
    return out;
  }
  visit_cells(centres, radii, active, [&](int a, int b) {
    out.emplace_back(a, b);
    return true;
  });
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

void visit_touching_balls(std::span<const geom::Vec3> centres, std::span<const double> radii,
                          const std::function<bool(int, int)>& visit) {
  visit_cells(centres, radii, {}, visit);
}

}  // namespace qusi::model
