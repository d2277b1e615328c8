#include "meshgen/coast.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <unordered_set>

#include "core/geom/intersection.hpp"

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
  std::vector<std::pair<int, int>> boundary;
  std::unordered_map<int, int> next, prev;
  for (const auto& e : mesh.ice) {
    for (std::size_t k = 0; k < e.size(); ++k) {
      const int u = e[k], v = e[(k + 1) % e.size()];
      if (sides.count(key(v, u))) continue;
      boundary.emplace_back(u, v);
      next[u] = v;
      prev[v] = u;
    }
  }
  std::sort(boundary.begin(), boundary.end());
  // Landward bisector at every boundary corner.
  std::unordered_map<int, Vec2> dir;
  std::unordered_map<int, double> depth;
  for (const auto& [u, v] : boundary) {
    const int w = prev.count(u) ? prev[u] : -1;
    const Vec2 n2 = right_normal(mesh.v[v] - mesh.v[u]);
    Vec2 n1 = w >= 0 ? right_normal(mesh.v[u] - mesh.v[w]) : n2;
    Vec2 b = n1 + n2;
    if (b.norm() < 1e-6) b = (mesh.v[u] - mesh.v[w]).normalized();  // a 180-degree spike
    b.normalize();
    // Depth measured perpendicular to the sides: t / cos(half the turn), capped for sharp turns.
    const double c = std::max(b.dot(n2), 0.3);
    dir[u] = b / c;
    depth[u] = params.depth_factor * h(mesh.v[u]);
  }
  std::vector<int> open = params.open_groups;
  std::sort(open.begin(), open.end());
  struct Quad {
    int u, v, group;
  };
  std::vector<Quad> quads;
  for (const auto& [u, v] : boundary) {
    const int g = side_group(mesh, u);
    // A side off the rings (g < 0) borders a piece the clean-up left out on an open side: open
    // water too.
    if (g < 0 || std::binary_search(open.begin(), open.end(), g)) {
      ++stats.open_sides;
      continue;
    }
    quads.push_back({u, v, g});
  }
  const auto shape = [&](const Quad& q) {
    return std::vector<Vec2>{mesh.v[q.v], mesh.v[q.u], mesh.v[q.u] + depth[q.u] * dir[q.u],
                             mesh.v[q.v] + depth[q.v] * dir[q.v]};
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
  std::vector<char> ok(quads.size(), 0), shrunk(quads.size(), 0);
  for (int round = 0; round < 16; ++round) {
    std::vector<std::vector<Vec2>> qs(quads.size());
    BoxGrid qgrid(lo, hi, cell);
    for (std::size_t i = 0; i < quads.size(); ++i) {
      qs[i] = shape(quads[i]);
      qgrid.insert(static_cast<int>(i), qs[i]);
    }
    std::vector<int> bad;
    for (std::size_t i = 0; i < quads.size(); ++i) {
      bool good = convex_ok(qs[i], kMinTurn_rad);
      if (good) {
        for (int e : ice_grid.query(qs[i])) {
          if (overlap(qs[i], ice_pos[e])) {
            good = false;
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
      if (!good) bad.push_back(static_cast<int>(i));
    }
    if (bad.empty() || round == 15) break;
    for (int i : bad) {
      depth[quads[i].u] *= 0.5;
      depth[quads[i].v] *= 0.5;
      shrunk[i] = 1;
    }
  }
  std::unordered_map<int, int> landward;  // boundary vertex -> its landward vertex id
  std::vector<CoastElement> out;
  for (std::size_t i = 0; i < quads.size(); ++i) {
    if (!ok[i]) {
      ++stats.dropped;
      continue;
    }
    const Quad& q = quads[i];
    const auto land = [&](int u) {
      auto it = landward.find(u);
      if (it != landward.end()) return it->second;
      mesh.v.push_back(mesh.v[u] + depth[u] * dir[u]);
      mesh.place.push_back({});
      const int id = static_cast<int>(mesh.v.size()) - 1;
      landward.emplace(u, id);
      return id;
    };
    const int lu = land(q.u);
    const int lv = land(q.v);
    out.push_back({{q.v, q.u, lu, lv}, q.group});
    stats.shrunk += shrunk[i];
  }
  stats.elements = static_cast<int>(out.size());
  return out;
}

}  // namespace qusi::meshgen
