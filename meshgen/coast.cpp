#include "meshgen/coast.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <unordered_set>

#include "core/geom/intersection.hpp"
#include "core/geom/polygon.hpp"

namespace qusi::meshgen {

namespace {

std::uint64_t key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}

Vec2 right_normal(const Vec2& d) {
  return Vec2(d.y(), -d.x()).normalized();
}

/// Uniform grid of element bounding boxes.
class BoxGrid {
 public:
  BoxGrid(Vec2 lo, Vec2 hi, double cell) : lo_(lo), cell_(cell) {
    nx_ = std::max(1, static_cast<int>((hi.x() - lo.x()) / cell) + 1);
    ny_ = std::max(1, static_cast<int>((hi.y() - lo.y()) / cell) + 1);
    g_.resize(static_cast<std::size_t>(nx_) * ny_);
  }
  void insert(int id, const std::vector<Vec2>& p) {
    visit(p, [&](std::vector<int>& c) { c.push_back(id); });
  }
  std::vector<int> query(const std::vector<Vec2>& p) const {
    std::vector<int> out;
    const auto [i0, j0, i1, j1] = range(p);
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const auto& c = g_[static_cast<std::size_t>(j) * nx_ + i];
        out.insert(out.end(), c.begin(), c.end());
      }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

 private:
  std::array<int, 4> range(const std::vector<Vec2>& p) const {
    Vec2 a = p[0], b = p[0];
    for (const Vec2& q : p) a = a.cwiseMin(q), b = b.cwiseMax(q);
    const auto cl = [](double v, int n) { return std::clamp(static_cast<int>(v), 0, n - 1); };
    return {cl((a.x() - lo_.x()) / cell_, nx_), cl((a.y() - lo_.y()) / cell_, ny_),
            cl((b.x() - lo_.x()) / cell_, nx_), cl((b.y() - lo_.y()) / cell_, ny_)};
  }
  template <class F>
  void visit(const std::vector<Vec2>& p, F f) {
    const auto [i0, j0, i1, j1] = range(p);
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) f(g_[static_cast<std::size_t>(j) * nx_ + i]);
    }
  }
  Vec2 lo_;
  double cell_;
  int nx_ = 1, ny_ = 1;
  std::vector<std::vector<int>> g_;
};

bool overlap(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  if (geom::separated(a, b)) return false;
  geom::Intersection x;
  geom::intersect_convex(a, b, x);
  // Elements that share a side touch along it: their overlap is rounding-sized.
  const double scale = std::min(std::abs(geom::signed_area(a)), std::abs(geom::signed_area(b)));
  return x.area_m2 > 1e-9 * scale;
}

}  // namespace

int side_group(const PlanarMesh& mesh, int u) {
  const BoundaryPlace& bp = mesh.place[u];
  if (bp.ring < 0) return -1;
  return mesh.region.rings.empty() ? -1 : mesh.region.rings[bp.ring].group[bp.side];
}

std::vector<CoastElement> coast_elements(PlanarMesh& mesh, const SizeFunction& h,
                                         const CoastParams& params, CoastStats& stats) {
  // Boundary sides: element sides that no other element traverses the other way.
  std::unordered_set<std::uint64_t> sides;
  for (const auto& e : mesh.ice) {
    for (std::size_t k = 0; k < e.size(); ++k) sides.insert(key(e[k], e[(k + 1) % e.size()]));
  }
  std::vector<int> open = params.open_groups;
  std::sort(open.begin(), open.end());
  std::unordered_map<int, int> next;  // coast side u -> v, by its first vertex
  std::unordered_map<int, int> prev;
  std::vector<int> starts;
  for (const auto& e : mesh.ice) {
    for (std::size_t k = 0; k < e.size(); ++k) {
      const int u = e[k], v = e[(k + 1) % e.size()];
      if (sides.count(key(v, u))) continue;
      const int g = side_group(mesh, u);
      // A side off the rings (g < 0) borders a piece the clean-up left out on an open side:
      // open water too.
      if (g < 0 || std::binary_search(open.begin(), open.end(), g)) {
        ++stats.open_sides;
        continue;
      }
      next[u] = v;
      prev[v] = u;
      starts.push_back(u);
    }
  }
  std::sort(starts.begin(), starts.end());

  // Chains of consecutive coast sides: open chains from a vertex no coast side ends at, then
  // closed loops (started at their smallest vertex id, so the result does not depend on hashing).
  std::vector<std::vector<int>> chains;  // vertex ids c_0 .. c_m (closed: c_m == c_0)
  std::unordered_set<int> used;
  const auto walk = [&](int u0) {
    std::vector<int> c{u0};
    for (int u = u0; next.count(u) && !used.count(u);) {
      used.insert(u);
      u = next[u];
      c.push_back(u);
      if (u == u0) break;
    }
    chains.push_back(std::move(c));
  };
  for (int u : starts) {
    if (!prev.count(u) && !used.count(u)) walk(u);
  }
  for (int u : starts) {
    if (!used.count(u)) walk(u);
  }

  // Runs: consecutive sides of one group that one convex coast element can cover, about one
  // local spacing long, so that coast elements are about as long as they are deep (one per side
  // would make a finely drawn coast a row of slivers). Greedy along each chain.
  struct Run {
    std::vector<int> c;  // the run's boundary vertices in ice order (ice on the left)
    int group = 0;
    int chain = 0;
    bool land_limited = false;   // its depth was reduced because it reached ice beyond the land
    bool shape_limited = false;  // ... because walls from other sides of the land met it
  };
  const auto run_shape = [&](const std::vector<int>& c, const Vec2& du, const Vec2& dv, double tu,
                             double tv) {
    std::vector<Vec2> p;
    for (auto it = c.rbegin(); it != c.rend(); ++it) p.push_back(mesh.v[*it]);
    p.push_back(mesh.v[c.front()] + tu * du);
    p.push_back(mesh.v[c.back()] + tv * dv);
    return p;
  };
  const auto chord_normal = [&](const std::vector<int>& c) {
    return right_normal(mesh.v[c.back()] - mesh.v[c.front()]);
  };
  std::vector<Run> runs;
  for (int ci = 0; ci < static_cast<int>(chains.size()); ++ci) {
    const auto& c = chains[ci];
    const std::size_t m = c.size() - 1;  // sides
    std::size_t i = 0;
    while (i < m) {
      Run r{{c[i], c[i + 1]}, side_group(mesh, c[i]), ci, false, false};
      double length = (mesh.v[c[i + 1]] - mesh.v[c[i]]).norm();
      const double target = 1.5 * h(mesh.v[c[i]]);
      std::size_t j = i + 1;
      while (j < m && side_group(mesh, c[j]) == r.group) {
        const double add = (mesh.v[c[j + 1]] - mesh.v[c[j]]).norm();
        if (length + add > target) break;
        std::vector<int> trial = r.c;
        trial.push_back(c[j + 1]);
        const Vec2 n = chord_normal(trial);
        const double d = params.depth_factor * h(mesh.v[c[i]]);
        if (!convex_ok(run_shape(trial, n, n, d, d), kMinTurn_rad)) break;
        r.c = std::move(trial);
        length += add;
        ++j;
      }
      runs.push_back(std::move(r));
      i = j;
    }
  }

  // Landward direction at each run end: the bisector of the two runs' chord normals, scaled so
  // that the depth is measured perpendicular to them (capped for sharp turns); at a chain end,
  // the run's own normal.
  std::unordered_map<int, Vec2> dir;
  std::unordered_map<int, double> depth;
  const auto set_ends = [&]() {
    dir.clear();
    std::unordered_map<int, std::vector<Vec2>> normals;
    for (const Run& r : runs) {
      const Vec2 n = chord_normal(r.c);
      normals[r.c.front()].push_back(n);
      normals[r.c.back()].push_back(n);
    }
    for (auto& [u, ns] : normals) {
      Vec2 b = Vec2::Zero();
      for (const Vec2& n : ns) b += n;
      if (b.norm() < 1e-6) b = ns.front();  // a 180-degree spike
      b.normalize();
      double c = 1.0;
      for (const Vec2& n : ns) c = std::min(c, b.dot(n));
      // Stretched by 1/cos so that the depth is perpendicular to both runs, at most by 1/0.7:
      // farther sideways the corner would reach over the next lobe of a winding coast.
      dir[u] = b / std::max(c, 0.7);
      if (!depth.count(u)) depth[u] = params.depth_factor * h(mesh.v[u]);
    }
  };
  set_ends();
  const auto shape = [&](const Run& r) {
    return run_shape(r.c, dir[r.c.front()], dir[r.c.back()], depth[r.c.front()], depth[r.c.back()]);
  };

  // Ice elements in a grid for the overlap tests.
  Vec2 lo = mesh.v[0], hi = mesh.v[0];
  for (const Vec2& p : mesh.v) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const double margin = 4.0 * params.depth_factor * h.max_spacing();
  lo -= Vec2(margin, margin);
  hi += Vec2(margin, margin);
  const double cell =
      std::max(2.0 * h.min_spacing(), std::max(hi.x() - lo.x(), hi.y() - lo.y()) / 4096.0);
  BoxGrid ice_grid(lo, hi, cell);
  std::vector<std::vector<Vec2>> ice_pos(mesh.ice.size());
  for (std::size_t e = 0; e < mesh.ice.size(); ++e) {
    for (int id : mesh.ice[e]) ice_pos[e].push_back(mesh.v[id]);
    ice_grid.insert(static_cast<int>(e), ice_pos[e]);
  }
  // A coast element must be convex and overlap no ice element and no other coast element.
  // Where one does not fit (a cape whose bisectors cross, a spit narrower than the wall, the
  // opposite shore of a narrow channel), a run of several sides is split in two first; a single
  // side has the depth at its ends reduced by 0.7 a round, down to 1/64 of the target.
  std::vector<char> ok;
  for (int round = 0; round < 24; ++round) {
    std::vector<std::vector<Vec2>> qs(runs.size());
    BoxGrid qgrid(lo, hi, cell);
    for (std::size_t i = 0; i < runs.size(); ++i) {
      qs[i] = shape(runs[i]);
      qgrid.insert(static_cast<int>(i), qs[i]);
    }
    ok.assign(runs.size(), 0);
    std::vector<int> bad;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      bool good = convex_ok(qs[i], kMinTurn_rad);
      if (good) {
        for (int e : ice_grid.query(qs[i])) {
          if (overlap(qs[i], ice_pos[e])) {
            good = false;
            runs[i].land_limited = true;
            break;
          }
        }
      }
      if (good) {
        for (int j : qgrid.query(qs[i])) {
          if (j != static_cast<int>(i) && overlap(qs[i], qs[j])) {
            good = false;
            break;
          }
        }
      }
      ok[i] = good;
      if (!good && !runs[i].land_limited) runs[i].shape_limited = true;
      if (!good) bad.push_back(static_cast<int>(i));
    }
    if (bad.empty()) break;
    std::vector<Run> split;
    std::vector<char> was_bad(runs.size(), 0);
    for (int i : bad) was_bad[i] = 1;
    bool any_split = false;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const Run& r = runs[i];
      if (was_bad[i] && r.c.size() > 2) {
        const std::size_t mid = r.c.size() / 2;
        split.push_back({std::vector<int>(r.c.begin(), r.c.begin() + mid + 1), r.group, r.chain,
                         r.land_limited, r.shape_limited});
        split.push_back({std::vector<int>(r.c.begin() + mid, r.c.end()), r.group, r.chain,
                         r.land_limited, r.shape_limited});
        any_split = true;
      } else {
        if (was_bad[i]) {
          for (int u : {r.c.front(), r.c.back()}) {
            depth[u] = std::max(depth[u] * 0.7, params.depth_factor * h(mesh.v[u]) / 64.0);
          }
        }
        split.push_back(r);
      }
    }
    runs = std::move(split);
    if (any_split) set_ends();
  }

  // Regrow: a reduced depth at a run end also made the run on its other side shallower, and so
  // on along the coast; each end is deepened again (by 1/0.7 a round, up to the target) where
  // both runs at it stay convex and clear of the ice and of the other coast elements.
  {
    std::unordered_map<int, std::vector<int>> at;  // run end vertex -> the valid runs there
    for (std::size_t i = 0; i < runs.size(); ++i) {
      if (!ok[i]) continue;
      at[runs[i].c.front()].push_back(static_cast<int>(i));
      at[runs[i].c.back()].push_back(static_cast<int>(i));
    }
    std::vector<int> ends;
    for (const auto& [u, list] : at) ends.push_back(u);
    std::sort(ends.begin(), ends.end());
    std::vector<std::vector<Vec2>> qs(runs.size());
    BoxGrid qgrid(lo, hi, cell);
    for (std::size_t i = 0; i < runs.size(); ++i) {
      if (!ok[i]) continue;
      qs[i] = shape(runs[i]);
      qgrid.insert(static_cast<int>(i), qs[i]);
    }
    const auto fits = [&](int i, const std::vector<Vec2>& p) {
      if (!convex_ok(p, kMinTurn_rad)) return false;
      for (int e : ice_grid.query(p)) {
        if (overlap(p, ice_pos[e])) {
          runs[i].land_limited = true;
          return false;
        }
      }
      for (int j : qgrid.query(p)) {
        if (j != i && ok[j] && overlap(p, qs[j])) return false;
      }
      return true;
    };
    for (int round = 0; round < 16; ++round) {
      int grown = 0;
      for (int u : ends) {
        const double target = params.depth_factor * h(mesh.v[u]);
        if (depth[u] >= target) continue;
        const double old = depth[u];
        depth[u] = std::min(target, old / 0.7);
        bool good = true;
        std::vector<std::vector<Vec2>> trial;
        for (int i : at[u]) {
          trial.push_back(shape(runs[i]));
          good = good && fits(i, trial.back());
        }
        if (!good) {
          depth[u] = old;
          continue;
        }
        // The grown shapes replace the old ones (the grid keeps the union of their boxes).
        for (std::size_t k = 0; k < at[u].size(); ++k) {
          qs[at[u][k]] = trial[k];
          qgrid.insert(at[u][k], trial[k]);
        }
        ++grown;
      }
      if (grown == 0) break;
    }
  }

  // No hole in the wall: a side whose run found no shape even at 1/64 of the depth gets a
  // triangle on it, its apex on the side's landward normal at the deepest of depth_factor x
  // the spacing x 2^-k (k = 0 .. 12) that fits between the elements already placed.
  std::vector<std::vector<Vec2>> placed;
  BoxGrid pgrid(lo, hi, cell);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (!ok[i]) continue;
    placed.push_back(shape(runs[i]));
    pgrid.insert(static_cast<int>(placed.size()) - 1, placed.back());
  }
  struct Triangle {
    int u, v, group;
    Vec2 apex;
    bool land_limited;
  };
  std::vector<Triangle> triangles;
  std::vector<std::pair<int, int>> hole_sides;
  std::vector<int> hole_groups;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (ok[i]) continue;
    const Run& r = runs[i];
    for (std::size_t k = 0; k + 1 < r.c.size(); ++k) {
      const int u = r.c[k], v = r.c[k + 1];
      const Vec2 mid = 0.5 * (mesh.v[u] + mesh.v[v]);
      const Vec2 n = right_normal(mesh.v[v] - mesh.v[u]);
      bool placed_one = false;
      bool limited = r.land_limited;
      // The smallest triangle reaches a landfast piece or a coast element.
      bool landfast_behind = false;
      for (int halving = 0; halving <= 12 && !placed_one; ++halving) {
        const Vec2 apex = mid + params.depth_factor * h(mid) * std::ldexp(1.0, -halving) * n;
        const std::vector<Vec2> t{mesh.v[v], mesh.v[u], apex};
        bool good = convex_ok(t, kMinTurn_rad);
        for (int e : good ? ice_grid.query(t) : std::vector<int>{}) {
          if (overlap(t, ice_pos[e])) {
            good = false;
            limited = true;
            landfast_behind = e < static_cast<int>(mesh.landfast.size()) && mesh.landfast[e];
            break;
          }
        }
        for (int j : good ? pgrid.query(t) : std::vector<int>{}) {
          if (overlap(t, placed[j])) {
            good = false;
            landfast_behind = true;  // a coast element across: walled as well
            break;
          }
        }
        if (!good) continue;
        placed.push_back(t);
        pgrid.insert(static_cast<int>(placed.size()) - 1, t);
        triangles.push_back({u, v, r.group, apex, limited});
        placed_one = true;
      }
      // A side whose land is too thin for any triangle, with a landfast piece or a coast
      // element right across it, is walled by that immovable element; any other is a hole.
      if (!placed_one) {
        if (landfast_behind) {
          ++stats.backed_by_landfast;
        } else {
          hole_sides.emplace_back(u, v);
          hole_groups.push_back(r.group);
        }
      }
    }
  }

  // A side with free ice right across land too thin for any element (a spit of no width in the
  // data): the ice element it belongs to becomes landfast, so that it is the wall.
  if (!hole_sides.empty()) {
    std::unordered_map<std::uint64_t, int> owner;
    for (std::size_t e = 0; e < mesh.ice.size(); ++e) {
      const auto& p = mesh.ice[e];
      for (std::size_t k = 0; k < p.size(); ++k) {
        owner[key(p[k], p[(k + 1) % p.size()])] = static_cast<int>(e);
      }
    }
    for (std::size_t i = 0; i < hole_sides.size(); ++i) {
      const int e = owner.at(key(hole_sides[i].first, hole_sides[i].second));
      if (mesh.landfast[e]) {  // already immovable: it is the wall
        ++stats.backed_by_landfast;
        continue;
      }
      mesh.landfast[e] = 1;
      mesh.landfast_group[e] = hole_groups[i];
      ++stats.landfast_walls;
    }
  }

  std::unordered_map<int, int> landward;  // boundary vertex -> its landward vertex id
  std::vector<CoastElement> out;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const Run& r = runs[i];
    if (!ok[i]) continue;
    const auto land = [&](int u) {
      auto it = landward.find(u);
      if (it != landward.end()) return it->second;
      mesh.v.push_back(mesh.v[u] + depth[u] * dir[u]);
      mesh.place.push_back({});
      const int id = static_cast<int>(mesh.v.size()) - 1;
      landward.emplace(u, id);
      return id;
    };
    CoastElement ce;
    for (auto it = r.c.rbegin(); it != r.c.rend(); ++it) ce.v.push_back(*it);
    ce.v.push_back(land(r.c.front()));
    ce.v.push_back(land(r.c.back()));
    ce.group = r.group;
    // Mean depth: area over the length of the ice sides it backs, per local spacing there.
    std::vector<Vec2> p;
    for (int id : ce.v) p.push_back(mesh.v[id]);
    double length = 0.0;
    for (std::size_t k = 0; k + 1 < r.c.size(); ++k) {
      length += (mesh.v[r.c[k + 1]] - mesh.v[r.c[k]]).norm();
    }
    const Vec2 mid = 0.5 * (mesh.v[r.c.front()] + mesh.v[r.c.back()]);
    ce.depth_fraction = std::abs(geom::signed_area(p)) / length / h(mid);
    ce.land_limited = r.land_limited;
    ce.shape_limited = r.shape_limited;
    stats.shrunk += ce.depth_fraction < params.depth_factor * 0.999 ? 1 : 0;
    out.push_back(std::move(ce));
  }
  for (const Triangle& t : triangles) {
    CoastElement ce;
    mesh.v.push_back(t.apex);
    mesh.place.push_back({});
    ce.v = {t.v, t.u, static_cast<int>(mesh.v.size()) - 1};
    ce.group = t.group;
    const Vec2 mid = 0.5 * (mesh.v[t.u] + mesh.v[t.v]);
    ce.depth_fraction = 0.5 * (t.apex - mid).norm() / h(mid);
    ce.land_limited = t.land_limited;
    ce.shape_limited = !t.land_limited;
    ++stats.triangles;
    ++stats.shrunk;
    out.push_back(std::move(ce));
  }
  stats.elements = static_cast<int>(out.size());
  return out;
}

}  // namespace qusi::meshgen
