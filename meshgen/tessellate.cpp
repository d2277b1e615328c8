#include "meshgen/tessellate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

#include "core/geom/polygon.hpp"
#include "meshgen/cut.hpp"
#include "meshgen/delaunay.hpp"
#include "meshgen/timestep.hpp"

namespace qusi::meshgen {

namespace {

using geom::cross;

// SplitMix64 (as in cases/lattice.cpp): portable, so a seed gives the same mesh everywhere.
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t x = (s += 0x9e3779b97f4a7c15ULL);
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
};

double orient(const Vec2& a, const Vec2& b, const Vec2& c) {
  return cross(b - a, c - a);
}

double seg_dist2(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((p - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (a + t * d - p).squaredNorm();
}

/// Uniform grid of the rings' sides: distance to the boundary and inside tests.
class SideGrid {
 public:
  SideGrid(const PlanarRegion& r, double cell) : region_(r), cell_(cell) {
    std::tie(lo_, hi_) = bounds(r);
    nx_ = std::max(1, static_cast<int>(std::ceil((hi_.x() - lo_.x()) / cell)) + 1);
    ny_ = std::max(1, static_cast<int>(std::ceil((hi_.y() - lo_.y()) / cell)) + 1);
    cells_.assign(static_cast<std::size_t>(nx_) * ny_, {});
    for (int ri = 0; ri < static_cast<int>(r.rings.size()); ++ri) {
      const auto& p = r.rings[ri].p;
      const int n = static_cast<int>(p.size());
      for (int k = 0; k < n; ++k) {
        const Vec2 a = p[k].cwiseMin(p[(k + 1) % n]), b = p[k].cwiseMax(p[(k + 1) % n]);
        for (int j = iy(a.y()); j <= iy(b.y()); ++j) {
          for (int i = ix(a.x()); i <= ix(b.x()); ++i) cells_[j * nx_ + i].push_back({ri, k});
        }
      }
    }
  }
  /// Whether some side lies within r of p.
  bool near(const Vec2& p, double r) const {
    const double r2 = r * r;
    for (int j = iy(p.y() - r); j <= iy(p.y() + r); ++j) {
      for (int i = ix(p.x() - r); i <= ix(p.x() + r); ++i) {
        for (const auto& [ri, k] : cells_[j * nx_ + i]) {
          const auto& q = region_.rings[ri].p;
          if (seg_dist2(p, q[k], q[(k + 1) % q.size()]) < r2) return true;
        }
      }
    }
    return false;
  }
  /// Inside the region: crossing parity of a ray towards +x, each side counted in the cell
  /// where it meets the ray.
  bool inside(const Vec2& p) const {
    if (p.y() < lo_.y() || p.y() > hi_.y() || p.x() > hi_.x()) return false;
    const int j = iy(p.y());
    bool in = false;
    for (int i = ix(p.x()); i < nx_; ++i) {
      for (const auto& [ri, k] : cells_[j * nx_ + i]) {
        const auto& q = region_.rings[ri].p;
        const Vec2& a = q[k];
        const Vec2& b = q[(k + 1) % q.size()];
        if ((a.y() > p.y()) == (b.y() > p.y())) continue;
        const double x = a.x() + (p.y() - a.y()) / (b.y() - a.y()) * (b.x() - a.x());
        if (x <= p.x()) continue;
        if (ix(x) != i) continue;
        in = !in;
      }
    }
    return in;
  }

 private:
  int ix(double x) const {
    return std::clamp(static_cast<int>(std::floor((x - lo_.x()) / cell_)), 0, nx_ - 1);
  }
  int iy(double y) const {
    return std::clamp(static_cast<int>(std::floor((y - lo_.y()) / cell_)), 0, ny_ - 1);
  }
  const PlanarRegion& region_;
  double cell_;
  Vec2 lo_, hi_;
  int nx_ = 1, ny_ = 1;
  std::vector<std::vector<std::pair<int, int>>> cells_;
};

struct PointSet {
  std::vector<Vec2> p;
  std::vector<char> movable;
};

/// Candidates on hexagonal lattices of the local spacing over quadtree leaves, thinned by the
/// ratio of lattice to target density; kept inside the region and within 3 h of its boundary.
PointSet initial_points(const PlanarRegion& region, const SizeFunction& h, Rng& rng,
                        const SideGrid& grid, Vec2& box_lo, Vec2& box_hi) {
  auto [lo, hi] = bounds(region);
  const double margin = 3.0 * h.max_spacing();
  box_lo = lo - Vec2(margin, margin);
  box_hi = hi + Vec2(margin, margin);
  PointSet out;
  const double lip = h.lipschitz();
  struct Square {
    Vec2 o;
    double s;
  };
  std::vector<Square> stack;
  const double root = 4.0 * h.max_spacing();
  for (double y = box_lo.y(); y < box_hi.y(); y += root) {
    for (double x = box_lo.x(); x < box_hi.x(); x += root) stack.push_back({{x, y}, root});
  }
  std::reverse(stack.begin(), stack.end());
  const double row = 0.5 * std::sqrt(3.0);
  while (!stack.empty()) {
    const Square q = stack.back();
    stack.pop_back();
    const Vec2 c = q.o + Vec2(0.5 * q.s, 0.5 * q.s);
    const double hc = h(c);
    const double spread = lip * q.s * 0.7072;
    if (spread > 0.3 * hc && q.s > 0.5 * hc) {
      const double s = 0.5 * q.s;
      for (int k = 3; k >= 0; --k) stack.push_back({q.o + Vec2((k % 2) * s, (k / 2) * s), s});
      continue;
    }
    const double delta = std::max(h.min_spacing(), hc - spread);
    // The global lattice of this spacing, so that leaves of equal spacing join without seams.
    const long long j0 = static_cast<long long>(std::floor((q.o.y() - box_lo.y()) / (row * delta)));
    const long long j1 =
        static_cast<long long>(std::ceil((q.o.y() + q.s - box_lo.y()) / (row * delta)));
    for (long long j = j0; j <= j1; ++j) {
      const double y = box_lo.y() + static_cast<double>(j) * row * delta;
      if (y < q.o.y() || y >= q.o.y() + q.s || y > box_hi.y()) continue;
      const double shift = (j % 2 != 0) ? 0.5 * delta : 0.0;
      const long long i0 =
          static_cast<long long>(std::floor((q.o.x() - box_lo.x() - shift) / delta));
      for (long long i = i0;; ++i) {
        const double x = box_lo.x() + shift + static_cast<double>(i) * delta;
        if (x >= q.o.x() + q.s || x > box_hi.x()) break;
        if (x < q.o.x()) continue;
        const Vec2 p(x, y);
        const double hp = h(p);
        const double keep = (delta / hp) * (delta / hp);
        if (keep < 1.0 && rng.uniform() >= keep) continue;
        const bool in = grid.inside(p);
        if (!in && !grid.near(p, 3.0 * hp)) continue;
        out.p.push_back(p);
        out.movable.push_back(in || grid.near(p, 1.5 * hp) ? 1 : 0);
      }
    }
  }
  // An outer frame so that every point above has a bounded Voronoi cell.
  const Vec2 f_lo = box_lo - Vec2(margin, margin), f_hi = box_hi + Vec2(margin, margin);
  const double step = h.max_spacing();
  const int nx = static_cast<int>(std::ceil((f_hi.x() - f_lo.x()) / step));
  const int ny = static_cast<int>(std::ceil((f_hi.y() - f_lo.y()) / step));
  for (int i = 0; i < nx; ++i) {
    const double x = f_lo.x() + i * (f_hi.x() - f_lo.x()) / nx;
    out.p.push_back({x, f_lo.y()});
    out.p.push_back({f_hi.x() - (x - f_lo.x()), f_hi.y()});
    out.movable.push_back(0);
    out.movable.push_back(0);
  }
  for (int j = 0; j < ny; ++j) {
    const double y = f_lo.y() + j * (f_hi.y() - f_lo.y()) / ny;
    out.p.push_back({f_hi.x(), y});
    out.p.push_back({f_lo.x(), f_hi.y() - (y - f_lo.y())});
    out.movable.push_back(0);
    out.movable.push_back(0);
  }
  return out;
}

std::vector<std::pair<int, int>> edges_of(const Triangulation& t) {
  std::vector<std::pair<int, int>> e;
  e.reserve(3 * t.tri.size() / 2 + 16);
  for (std::size_t f = 0; f < t.tri.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int g = t.nbr[f][k];
      if (g >= 0 && g < static_cast<int>(f)) continue;
      e.emplace_back(t.tri[f][(k + 1) % 3], t.tri[f][(k + 2) % 3]);
    }
  }
  return e;
}

/// Spring smoothing (Persson and Strang 2004): repulsive springs on Delaunay edges with rest
/// lengths proportional to h, scaled so that the springs are 20 % compressed; frozen points
/// hold the set in place.
void smooth(PointSet& ps, const SizeFunction& h, int iterations, const Vec2& lo, const Vec2& hi) {
  std::vector<Vec2> force(ps.p.size());
  for (int it = 0; it < iterations; ++it) {
    const Triangulation t = delaunay(ps.p);
    const auto e = edges_of(t);
    double sum_l2 = 0.0, sum_h2 = 0.0;
    std::vector<double> len(e.size()), hm(e.size());
    for (std::size_t k = 0; k < e.size(); ++k) {
      const auto [a, b] = e[k];
      len[k] = (ps.p[a] - ps.p[b]).norm();
      if (!ps.movable[a] && !ps.movable[b]) continue;
      hm[k] = h(0.5 * (ps.p[a] + ps.p[b]));
      sum_l2 += len[k] * len[k];
      sum_h2 += hm[k] * hm[k];
    }
    if (sum_h2 == 0.0) return;
    const double scale = 1.2 * std::sqrt(sum_l2 / sum_h2);
    std::fill(force.begin(), force.end(), Vec2::Zero());
    for (std::size_t k = 0; k < e.size(); ++k) {
      const auto [a, b] = e[k];
      if (!ps.movable[a] && !ps.movable[b]) continue;
      const double f = std::max(scale * hm[k] - len[k], 0.0);
      if (f == 0.0 || len[k] == 0.0) continue;
      const Vec2 d = (ps.p[a] - ps.p[b]) * (f / len[k]);
      force[a] += d;
      force[b] -= d;
    }
    for (std::size_t i = 0; i < ps.p.size(); ++i) {
      if (!ps.movable[i]) continue;
      ps.p[i] += 0.2 * force[i];
      ps.p[i] = ps.p[i].cwiseMax(lo).cwiseMin(hi);
    }
  }
}

// ---- the planar mesh being built ----

struct Builder {
  std::vector<Vec2> v;
  std::vector<BoundaryPlace> place;
  int add(const Vec2& p, BoundaryPlace bp = {}) {
    v.push_back(p);
    place.push_back(bp);
    return static_cast<int>(v.size()) - 1;
  }
};

struct Cells {
  std::vector<std::vector<int>> v;   // Voronoi vertex ids, counter-clockwise
  std::vector<std::vector<int>> nb;  // neighbour cell across side k, -1 where none
  std::vector<char> bounded;
};

Cells voronoi(const std::vector<Vec2>& p, const std::vector<char>& real, const SizeFunction& h,
              Builder& b) {
  const Triangulation t = delaunay(p);
  const std::size_t nt = t.tri.size();
  std::vector<Vec2> cc(nt);
  for (std::size_t f = 0; f < nt; ++f) {
    const Vec2& a = p[t.tri[f][0]];
    const Vec2 u = p[t.tri[f][1]] - a, w = p[t.tri[f][2]] - a;
    const double d = 2.0 * cross(u, w);
    const Vec2 c(w.y() * u.squaredNorm() - u.y() * w.squaredNorm(),
                 u.x() * w.squaredNorm() - w.x() * u.squaredNorm());
    cc[f] = a + c / d;
  }
  // Circumcentres of neighbouring triangles that (nearly) coincide are one Voronoi vertex: four
  // (nearly) cocircular points. Union-find over such pairs.
  std::vector<int> parent(nt);
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (std::size_t f = 0; f < nt; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int g = t.nbr[f][k];
      if (g < 0) continue;
      if ((cc[f] - cc[g]).norm() < 1e-6 * h(cc[f])) {
        const int a = find(static_cast<int>(f)), c = find(g);
        if (a != c) parent[std::max(a, c)] = std::min(a, c);
      }
    }
  }
  std::vector<int> vid(nt, -1);
  const auto vertex = [&](int f) {
    const int r = find(f);
    if (vid[r] < 0) vid[r] = b.add(cc[r]);
    return vid[r];
  };
  // One incident triangle per point.
  std::vector<std::pair<int, int>> inc(p.size(), {-1, -1});
  for (std::size_t f = 0; f < nt; ++f) {
    for (int k = 0; k < 3; ++k) inc[t.tri[f][k]] = {static_cast<int>(f), k};
  }
  Cells out;
  out.v.resize(p.size());
  out.nb.resize(p.size());
  out.bounded.assign(p.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!real[i] || inc[i].first < 0) continue;
    // Walk clockwise to the first triangle (or to an open side), then collect counter-clockwise.
    int f = inc[i].first, k = inc[i].second;
    std::vector<int> faces, other;
    bool open = false;
    const int f0 = f;
    do {
      faces.push_back(f);
      other.push_back(t.tri[f][(k + 2) % 3]);  // across the side (i, tri[f][k+2])
      const int g = t.nbr[f][(k + 1) % 3];
      if (g < 0) {
        open = true;
        break;
      }
      int kg = 0;
      while (t.tri[g][kg] != static_cast<int>(i)) ++kg;
      f = g;
      k = kg;
    } while (f != f0);
    if (open) continue;
    std::vector<int> vs, ns;
    for (std::size_t m = 0; m < faces.size(); ++m) {
      const int id = vertex(faces[m]);
      if (!vs.empty() && vs.back() == id) {
        ns.back() = other[m];  // the collapsed side is gone
        continue;
      }
      vs.push_back(id);
      ns.push_back(other[m]);
    }
    while (vs.size() > 1 && vs.front() == vs.back()) {
      vs.pop_back();
      ns.pop_back();
    }
    if (vs.size() < 3) continue;
    out.v[i] = std::move(vs);
    out.nb[i] = std::move(ns);
    out.bounded[i] = 1;
  }
  return out;
}

/// Nearest-point grid over the generators.
class PointGrid {
 public:
  PointGrid(const std::vector<Vec2>& p, const std::vector<char>& use, double cell)
      : p_(p), cell_(cell) {
    lo_ = Vec2(std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
    Vec2 hi = -lo_;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!use[i]) continue;
      lo_ = lo_.cwiseMin(p[i]);
      hi = hi.cwiseMax(p[i]);
    }
    nx_ = static_cast<int>((hi.x() - lo_.x()) / cell) + 1;
    ny_ = static_cast<int>((hi.y() - lo_.y()) / cell) + 1;
    g_.assign(static_cast<std::size_t>(nx_) * ny_, {});
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (use[i]) g_[idx(p[i])].push_back(static_cast<int>(i));
    }
  }
  int nearest(const Vec2& q) const {
    const int ci = std::clamp(static_cast<int>((q.x() - lo_.x()) / cell_), 0, nx_ - 1);
    const int cj = std::clamp(static_cast<int>((q.y() - lo_.y()) / cell_), 0, ny_ - 1);
    int best = -1;
    double bd = std::numeric_limits<double>::infinity();
    for (int r = 0; r < std::max(nx_, ny_); ++r) {
      for (int j = cj - r; j <= cj + r; ++j) {
        for (int i = ci - r; i <= ci + r; ++i) {
          if (i < 0 || j < 0 || i >= nx_ || j >= ny_) continue;
          if (std::max(std::abs(i - ci), std::abs(j - cj)) != r) continue;
          for (int k : g_[j * nx_ + i]) {
            const double d = (p_[k] - q).squaredNorm();
            if (d < bd) bd = d, best = k;
          }
        }
      }
      if (best >= 0 && std::sqrt(bd) < r * cell_) break;
    }
    return best;
  }

 private:
  std::size_t idx(const Vec2& q) const {
    const int i = std::clamp(static_cast<int>((q.x() - lo_.x()) / cell_), 0, nx_ - 1);
    const int j = std::clamp(static_cast<int>((q.y() - lo_.y()) / cell_), 0, ny_ - 1);
    return static_cast<std::size_t>(j) * nx_ + i;
  }
  const std::vector<Vec2>& p_;
  double cell_;
  Vec2 lo_;
  int nx_ = 1, ny_ = 1;
  std::vector<std::vector<int>> g_;
};

/// Side test with a consistent tie rule: p is "left of" the undirected side {a, b} when it is
/// left of min(a,b) -> max(a,b) or on its line; the cell whose directed side agrees owns it.
bool left_of_cell_side(const std::vector<Vec2>& V, int ia, int ib, const Vec2& p) {
  const int lo = std::min(ia, ib), hi = std::max(ia, ib);
  const bool left_canon = orient(V[lo], V[hi], p) >= 0.0;
  return ia < ib ? left_canon : !left_canon;
}

bool in_cell(const std::vector<Vec2>& V, const std::vector<int>& cell, const Vec2& p) {
  const std::size_t n = cell.size();
  for (std::size_t k = 0; k < n; ++k) {
    if (!left_of_cell_side(V, cell[k], cell[(k + 1) % n], p)) return false;
  }
  return true;
}

struct OpenRun {
  bool has_entry = false;
  CutRun run;
};

// ---- convex splitting and merging ----

double turn(const Vec2& a, const Vec2& b, const Vec2& c) {
  const Vec2 u = b - a, w = c - b;
  return std::atan2(cross(u, w), u.dot(w));
}

std::vector<Vec2> positions(const std::vector<Vec2>& V, const std::vector<int>& ids) {
  std::vector<Vec2> out;
  out.reserve(ids.size());
  for (int i : ids) out.push_back(V[i]);
  return out;
}

/// Ear clipping, then Hertel-Mehlhorn: drop diagonals whose removal keeps both sides convex.
std::vector<std::vector<int>> convex_parts(const std::vector<Vec2>& V,
                                           const std::vector<int>& poly) {
  std::vector<int> rest = poly;
  std::vector<std::vector<int>> tris;
  for (int guard = 0; rest.size() > 3 && guard < 100000; ++guard) {
    const std::size_t n = rest.size();
    bool cut = false;
    for (std::size_t k = 0; k < n; ++k) {
      const int a = rest[(k + n - 1) % n], b = rest[k], c = rest[(k + 1) % n];
      if (orient(V[a], V[b], V[c]) <= 0.0) continue;
      bool empty = true;
      for (std::size_t m = 0; m < n && empty; ++m) {
        const int q = rest[m];
        if (q == a || q == b || q == c) continue;
        if (orient(V[a], V[b], V[q]) >= 0.0 && orient(V[b], V[c], V[q]) >= 0.0 &&
            orient(V[c], V[a], V[q]) >= 0.0) {
          empty = false;
        }
      }
      if (!empty) continue;
      tris.push_back({a, b, c});
      rest.erase(rest.begin() + static_cast<long>(k));
      cut = true;
      break;
    }
    if (!cut) break;  // only degenerate ears left: keep the remainder as it is
  }
  tris.push_back(rest);
  // Hertel-Mehlhorn merging.
  bool changed = true;
  while (changed) {
    changed = false;
    for (std::size_t x = 0; x < tris.size() && !changed; ++x) {
      for (std::size_t y = x + 1; y < tris.size() && !changed; ++y) {
        const auto& P = tris[x];
        const auto& Q = tris[y];
        for (std::size_t i = 0; i < P.size() && !changed; ++i) {
          const int u = P[i], w = P[(i + 1) % P.size()];
          for (std::size_t j = 0; j < Q.size(); ++j) {
            if (Q[j] != w || Q[(j + 1) % Q.size()] != u) continue;
            std::vector<int> U;
            for (std::size_t m = 0; m < P.size(); ++m) U.push_back(P[(i + 1 + m) % P.size()]);
            for (std::size_t m = 2; m < Q.size(); ++m) U.push_back(Q[(j + m) % Q.size()]);
            const std::size_t n = U.size();
            bool convex = true;
            for (std::size_t m = 0; m < n && convex; ++m) {
              if (orient(V[U[(m + n - 1) % n]], V[U[m]], V[U[(m + 1) % n]]) < 0.0) convex = false;
            }
            if (convex && n <= static_cast<std::size_t>(geom::kMaxElementVertices)) {
              tris[x] = std::move(U);
              tris.erase(tris.begin() + static_cast<long>(y));
              changed = true;
            }
            break;
          }
        }
      }
    }
  }
  return tris;
}

class Mesh {
 public:
  Mesh(std::vector<Vec2>& V, std::vector<BoundaryPlace>& place) : V_(V), place_(place) {}

  int add(std::vector<int> e) {
    const int id = static_cast<int>(E_.size());
    for (int u : e) users(u).push_back(id);
    E_.push_back(std::move(e));
    alive_.push_back(1);
    fixed_.push_back(0);
    return id;
  }
  std::vector<std::vector<int>>& elements() { return E_; }
  std::vector<char>& alive() { return alive_; }
  /// Elements made landfast (immovable coast): never merged, re-split or counted as ice.
  std::vector<char>& fixed() { return fixed_; }

  /// Neighbours of e across its sides: (side, element).
  std::vector<std::pair<int, int>> neighbours(int e) {
    std::vector<std::pair<int, int>> out;
    const auto& P = E_[e];
    for (std::size_t k = 0; k < P.size(); ++k) {
      const int u = P[k], w = P[(k + 1) % P.size()];
      for (int q : users(u)) {
        if (q == e || !alive_[q]) continue;
        const auto& Q = E_[q];
        for (std::size_t j = 0; j < Q.size(); ++j) {
          if (Q[j] == w && Q[(j + 1) % Q.size()] == u) out.emplace_back(static_cast<int>(k), q);
        }
      }
    }
    return out;
  }

  struct Plan {
    int q = -1;
    std::vector<int> U;
    std::vector<std::pair<int, std::vector<int>>> changed;  // other elements reshaped
    double aspect = 0.0;
  };

  /// The outline of the union of e and q across e's side k (u -> w): P from w round to u, then
  /// Q's vertices between u and w.
  std::vector<int> union_outline(int e, int k, int q) const {
    const auto& P = E_[e];
    const auto& Q = E_[q];
    const int u = P[k], w = P[(k + 1) % P.size()];
    std::size_t j = 0;
    while (!(Q[j] == w && Q[(j + 1) % Q.size()] == u)) ++j;
    std::vector<int> U;
    for (std::size_t m = 0; m < P.size(); ++m) U.push_back(P[(k + 1 + m) % P.size()]);
    for (std::size_t m = 2; m < Q.size(); ++m) U.push_back(Q[(j + m) % Q.size()]);
    return U;
  }

  /// The union of e and q across e's side k, with degree-2 interior bends straightened.
  bool plan_merge(int e, int k, int q, Plan& plan) {
    if (fixed_[e] || fixed_[q]) return false;
    const auto& P = E_[e];
    const int u = P[k], w = P[(k + 1) % P.size()];
    std::vector<int> U = union_outline(e, k, q);
    plan = Plan{};
    plan.q = q;
    for (int x : {u, w}) {
      std::vector<int> others;
      for (int r : users(x)) {
        if (r != e && r != q && alive_[r]) others.push_back(r);
      }
      if (place_[x].ring >= 0) {  // on the region boundary
        if (others.empty()) {
          const auto it = std::find(U.begin(), U.end(), x);
          const std::size_t n = U.size(), m = static_cast<std::size_t>(it - U.begin());
          const Vec2& a = V_[U[(m + n - 1) % n]];
          const Vec2& c = V_[U[(m + 1) % n]];
          // Straight boundary through x (a crossing on a ring side): drop it.
          const double area = std::abs(orient(a, V_[x], c));
          if (area <= 1e-12 * (c - a).squaredNorm()) U.erase(it);
        }
        continue;
      }
      if (others.size() != 1) continue;
      const int r = others[0];
      if (fixed_[r]) return false;
      std::vector<int> R;
      for (const auto& [id, poly] : plan.changed) {
        if (id == r) R = poly;
      }
      if (R.empty()) R = E_[r];
      if (R.size() <= 3) return false;
      U.erase(std::find(U.begin(), U.end(), x));
      R.erase(std::find(R.begin(), R.end(), x));
      bool found = false;
      for (auto& [id, poly] : plan.changed) {
        if (id == r) poly = R, found = true;
      }
      if (!found) plan.changed.emplace_back(r, R);
    }
    if (U.size() > static_cast<std::size_t>(geom::kMaxElementVertices)) return false;
    const auto Up = positions(V_, U);
    if (!convex_ok(Up, kMinTurn_rad)) return false;
    for (const auto& [id, poly] : plan.changed) {
      if (!convex_ok(positions(V_, poly), kMinTurn_rad)) return false;
    }
    plan.U = std::move(U);
    plan.aspect = aspect_ratio(Up);
    return true;
  }

  /// Re-split the union of e and q (across e's side k) along another chord into two convex
  /// elements, the better pair by `score` (the smaller of the two parts' scores): the text's
  /// "reshaping those surrounding elements" where the union itself is not convex.
  template <class Score>
  bool plan_resplit(int e, int k, int q, const Score& score, std::vector<int>& A,
                    std::vector<int>& B, double& best) {
    if (fixed_[e] || fixed_[q]) return false;
    const auto& P = E_[e];
    const int u = P[k], w = P[(k + 1) % P.size()];
    const std::vector<int> U = union_outline(e, k, q);
    const std::size_t n = U.size();
    bool found = false;
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t c = a + 2; c < n; ++c) {
        if (a == 0 && c == n - 1) continue;                                  // adjacent
        if ((U[a] == u && U[c] == w) || (U[a] == w && U[c] == u)) continue;  // the present pair
        std::vector<int> X(U.begin() + static_cast<long>(a), U.begin() + static_cast<long>(c) + 1);
        std::vector<int> Y(U.begin() + static_cast<long>(c), U.end());
        Y.insert(Y.end(), U.begin(), U.begin() + static_cast<long>(a) + 1);
        if (X.size() > static_cast<std::size_t>(geom::kMaxElementVertices) ||
            Y.size() > static_cast<std::size_t>(geom::kMaxElementVertices)) {
          continue;
        }
        const auto Xp = positions(V_, X), Yp = positions(V_, Y);
        if (!convex_ok(Xp, kMinTurn_rad) || !convex_ok(Yp, kMinTurn_rad)) continue;
        const double sc = std::min(score(Xp), score(Yp));
        if (sc > best) {
          best = sc;
          A = std::move(X);
          B = std::move(Y);
          found = true;
        }
      }
    }
    return found;
  }

  void apply_resplit(int e, int q, std::vector<int> A, std::vector<int> B) {
    kill(e);
    kill(q);
    add(std::move(A));
    add(std::move(B));
  }

  /// Collapse e's side k (u -> w) into one vertex: a boundary end keeps its place (the region
  /// stays exactly covered), two interior ends meet at the midpoint; elements that had the side
  /// lose a vertex (a triangle on it disappears). Valid when every element left is convex.
  struct Collapse {
    int keep = -1, drop = -1;
    Vec2 at = Vec2::Zero();
    std::vector<std::pair<int, std::vector<int>>> changed;  // empty polygon: element removed
  };
  bool plan_collapse(int e, int k, Collapse& plan) {
    const auto& P = E_[e];
    const int u = P[k], w = P[(k + 1) % P.size()];
    const bool bu = place_[u].ring >= 0, bw = place_[w].ring >= 0;
    if (bu && bw) return false;
    plan = Collapse{};
    plan.keep = bw ? w : u;
    plan.drop = bw ? u : w;
    plan.at = bu ? V_[u] : bw ? V_[w] : 0.5 * (V_[u] + V_[w]);
    std::vector<int> touched = users(u);
    for (int r : users(w)) {
      if (std::find(touched.begin(), touched.end(), r) == touched.end()) touched.push_back(r);
    }
    const Vec2 old_keep = V_[plan.keep];
    V_[plan.keep] = plan.at;  // trial position, restored below
    bool ok = true;
    for (int r : touched) {
      if (!alive_[r]) continue;
      if (fixed_[r]) {
        ok = false;
        break;
      }
      std::vector<int> R;
      for (int x : E_[r]) {
        const int y = x == plan.drop ? plan.keep : x;
        if (R.empty() || R.back() != y) R.push_back(y);
      }
      while (R.size() > 1 && R.front() == R.back()) R.pop_back();
      if (R.size() < 3) {
        R.clear();
      } else if (!convex_ok(positions(V_, R), kMinTurn_rad)) {
        ok = false;
        break;
      }
      plan.changed.emplace_back(r, std::move(R));
    }
    V_[plan.keep] = old_keep;
    return ok;
  }

  void apply_collapse(const Collapse& plan) {
    V_[plan.keep] = plan.at;
    for (const auto& [id, poly] : plan.changed) {
      for (int x : E_[id]) remove_user(x, id);
      E_[id] = poly;
      if (poly.empty()) {
        alive_[id] = 0;
        continue;
      }
      for (int x : poly) users(x).push_back(id);
    }
  }

  /// Elements that have vertex u.
  const std::vector<int>& users_of(int u) { return users(u); }

  /// Remove e from the mesh (a bad piece on an open boundary: open water instead).
  void drop(int e) { kill(e); }

  void apply(int e, const Plan& plan) {
    kill(e);
    kill(plan.q);
    for (const auto& [id, poly] : plan.changed) {
      for (int u : E_[id]) remove_user(u, id);
      E_[id] = poly;
      for (int u : poly) users(u).push_back(id);
    }
    add(plan.U);
  }

 private:
  std::vector<int>& users(int u) {
    if (static_cast<std::size_t>(u) >= users_.size()) users_.resize(u + 1);
    return users_[u];
  }
  void remove_user(int u, int e) {
    auto& l = users(u);
    l.erase(std::remove(l.begin(), l.end(), e), l.end());
  }
  void kill(int e) {
    alive_[e] = 0;
    for (int u : E_[e]) remove_user(u, e);
  }
  std::vector<Vec2>& V_;
  std::vector<BoundaryPlace>& place_;
  std::vector<std::vector<int>> E_;
  std::vector<char> alive_;
  std::vector<char> fixed_;
  std::vector<std::vector<int>> users_;
};

double polygon_area(const std::vector<Vec2>& p) {
  return geom::signed_area(p);
}

}  // namespace

namespace {

// A merge may make an element up to this many local hexagon areas: two whole cells and a
// sliver. Larger unions would trade a short time step for a coarse spot in the ice.
constexpr double kMaxMergedAreaFraction = 2.5;

// The time-step ratio element e is responsible for (meshgen/timestep.hpp own_rate2): 1/ω over
// that of regular hexagons at the spacing at its centroid. Sides shared with free elements are
// ice contacts, sides shared with landfast pieces and sides on a coast are walls, sides on open
// boundaries have no contact.
double dt_ratio(Mesh& mesh, const std::vector<Vec2>& V, int e, const SizeFunction& h,
                const model::Material& mat, const HexagonReference& ref,
                const std::vector<int>& open_sorted, const PlanarRegion& region,
                const std::vector<BoundaryPlace>& place) {
  auto& E = mesh.elements();
  if (mesh.fixed()[e]) return std::numeric_limits<double>::infinity();
  const auto pos = positions(V, E[e]);
  std::vector<SideContact> sides(pos.size(), SideContact::wall);
  for (std::size_t k = 0; k < pos.size(); ++k) {
    const int u = E[e][k];
    if (place[u].ring < 0 || place[E[e][(k + 1) % pos.size()]].ring < 0) continue;
    const int g = region.rings[place[u].ring].group[place[u].side];
    if (std::binary_search(open_sorted.begin(), open_sorted.end(), g)) {
      sides[k] = SideContact::none;
    }
  }
  for (const auto& [k, q] : mesh.neighbours(e)) {
    sides[k] = mesh.fixed()[q] ? SideContact::wall : SideContact::ice;
  }
  const model::Element me = plane_element(pos, mat);
  const double he = h(geom::area_moments(pos).centroid_m);
  // Coast elements (meshgen/coast.hpp) back about 1.5 spacings of coast and are up to one
  // deep: their mean side is about 1.25 spacings.
  const double w2 = own_rate2(me, sides, 1.25 * he);
  return w2 > 0.0 ? 1.0 / std::sqrt(w2) / ref.dt_s(he) : std::numeric_limits<double>::infinity();
}

}  // namespace

double aspect_ratio(const std::vector<Vec2>& poly) noexcept {
  const std::size_t n = poly.size();
  double diam2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j)
      diam2 = std::max(diam2, (poly[i] - poly[j]).squaredNorm());
  }
  double width = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 a = poly[k], d = poly[(k + 1) % n] - a;
    const double l = d.norm();
    if (l == 0.0) continue;
    double w = 0.0;
    for (std::size_t m = 0; m < n; ++m) w = std::max(w, std::abs(cross(d, poly[m] - a)) / l);
    width = std::min(width, w);
  }
  return width > 0.0 ? std::sqrt(diam2) / width : std::numeric_limits<double>::infinity();
}

bool convex_ok(const std::vector<Vec2>& poly, double min_turn_rad) noexcept {
  const std::size_t n = poly.size();
  if (n < 3 || n > static_cast<std::size_t>(geom::kMaxElementVertices)) return false;
  double total = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = turn(poly[(k + n - 1) % n], poly[k], poly[(k + 1) % n]);
    if (!(t > min_turn_rad)) return false;
    total += t;
  }
  return std::abs(total - 2.0 * geom::kPi) < 1e-6;
}

PlanarMesh tessellate(const PlanarRegion& region, const SizeFunction& h,
                      const TessellationParams& params, TessellationStats& stats) {
  Rng rng{params.seed};
  const SideGrid grid(region, h.min_spacing());
  Vec2 box_lo, box_hi;
  PointSet ps = initial_points(region, h, rng, grid, box_lo, box_hi);
  smooth(ps, h, params.smoothing_iterations, box_lo, box_hi);
  // Sect. 5: "the vertices output from the triangulation are randomly displaced by a fraction
  // of their separation distance".
  for (std::size_t i = 0; i < ps.p.size(); ++i) {
    if (!ps.movable[i]) continue;
    // At least 1e-6 of the spacing, so that no ring meets a Voronoi vertex of an exact lattice.
    const double r = std::max(params.perturbation, 1e-6) * h(ps.p[i]) * std::sqrt(rng.uniform());
    const double a = 2.0 * geom::kPi * rng.uniform();
    ps.p[i] += Vec2(r * std::cos(a), r * std::sin(a));
  }
  for (char m : ps.movable) (m ? stats.generators : stats.fixed_points)++;
  // Frame points have no cells of their own.
  std::vector<char> real(ps.p.size(), 1);
  for (std::size_t i = 0; i < ps.p.size(); ++i) {
    const Vec2& p = ps.p[i];
    if (!ps.movable[i] &&
        (p.x() < box_lo.x() || p.y() < box_lo.y() || p.x() > box_hi.x() || p.y() > box_hi.y())) {
      real[i] = 0;
    }
  }

  Builder b;
  Cells cells = voronoi(ps.p, real, h, b);
  const std::size_t n_cells = ps.p.size();
  const PointGrid pgrid(ps.p, cells.bounded, h.min_spacing());

  // ---- walk every ring through the cells (Fig. 5c: trim to the domain polygon) ----
  std::vector<std::vector<CutRun>> runs(n_cells);
  std::map<std::tuple<int, int, int, int>, std::pair<int, double>> crossings;
  PlanarMesh out;
  std::vector<int> ring_index(region.rings.size(), -1);  // dropped rings: -1
  for (int ri = 0; ri < static_cast<int>(region.rings.size()); ++ri) {
    const PlanarRing& ring = region.rings[ri];
    const int n = static_cast<int>(ring.p.size());
    std::vector<int> ids(n);
    for (int k = 0; k < n; ++k) ids[k] = b.add(ring.p[k], {ri, k});
    int c = pgrid.nearest(ring.p[0]);
    if (c < 0 || !in_cell(b.v, cells.v[c], ring.p[0])) {
      bool found = false;
      for (const int nb : cells.nb[c]) {
        if (nb >= 0 && cells.bounded[nb] && in_cell(b.v, cells.v[nb], ring.p[0])) {
          c = nb;
          found = true;
          break;
        }
      }
      if (!found) throw std::runtime_error("tessellate: ring point outside every cell");
    }
    // Runs: the first (from ring point 0 to the first exit) is joined to the last.
    std::vector<std::pair<int, CutRun>> ring_runs;
    CutRun first;
    bool first_open = true;
    std::size_t first_index = 0;
    first.points.push_back(ids[0]);
    CutRun cur;
    bool have_entry = false;
    int entry_edge = -1;
    const auto cur_points = [&]() -> std::vector<int>& {
      return have_entry ? cur.points : first.points;
    };
    for (int k = 0; k < n; ++k) {
      const Vec2& a = ring.p[k];
      const Vec2& bq = ring.p[(k + 1) % n];
      for (int guard = 0;; ++guard) {
        if (guard > 100000) throw std::runtime_error("tessellate: ring walk does not end");
        const auto& cv = cells.v[c];
        const int m = static_cast<int>(cv.size());
        int e = -1;
        for (int s = 0; s < m; ++s) {
          const bool l0 = orient(a, bq, b.v[cv[s]]) >= 0.0;
          const bool l1 = orient(a, bq, b.v[cv[(s + 1) % m]]) >= 0.0;
          if (!l0 && l1 && s != entry_edge) {
            e = s;
            break;
          }
        }
        if (e < 0) throw std::runtime_error("tessellate: no exit side");
        const int ia = cv[e], ib = cv[(e + 1) % m];
        if (left_of_cell_side(b.v, ia, ib, bq)) break;  // the side ends in this cell
        // Crossing of ring side k with cell side {ia, ib}, computed once.
        const int lo = std::min(ia, ib), hi = std::max(ia, ib);
        const auto key = std::make_tuple(lo, hi, ri, k);
        auto it = crossings.find(key);
        if (it == crossings.end()) {
          const double o_lo = orient(a, bq, b.v[lo]), o_hi = orient(a, bq, b.v[hi]);
          double t = o_lo / (o_lo - o_hi);
          t = std::clamp(t, 0.0, 1.0);
          const int id = b.add(b.v[lo] + t * (b.v[hi] - b.v[lo]), {ri, k});
          it = crossings.emplace(key, std::make_pair(id, t)).first;
        }
        const int xid = it->second.first;
        const double t_cell = ia < ib ? it->second.second : 1.0 - it->second.second;
        // Leave the cell.
        cur_points().push_back(xid);
        if (have_entry) {
          cur.exit_edge = e;
          cur.exit_t = t_cell;
          ring_runs.emplace_back(c, std::move(cur));
        } else {
          first.exit_edge = e;
          first.exit_t = t_cell;
          first_open = false;
          first_index = ring_runs.size();
          ring_runs.emplace_back(c, CutRun{});  // completed when the ring closes
        }
        // Enter the neighbour.
        const int nc = cells.nb[c][e];
        if (nc < 0 || !cells.bounded[nc]) {
          throw std::runtime_error(
              "tessellate: ring leaves the point set (augmented box too small)");
        }
        const auto& nv = cells.v[nc];
        const int nm = static_cast<int>(nv.size());
        int ne = -1;
        for (int s = 0; s < nm; ++s) {
          if (nv[s] == ib && nv[(s + 1) % nm] == ia) ne = s;
        }
        if (ne < 0) throw std::runtime_error("tessellate: cells do not match");
        cur = CutRun{};
        cur.entry_edge = ne;
        cur.entry_t = 1.0 - t_cell;
        cur.points.push_back(xid);
        have_entry = true;
        entry_edge = ne;
        c = nc;
      }
      entry_edge = -1;
      if (k + 1 < n) cur_points().push_back(ids[k + 1]);
    }
    if (first_open) {  // the ring lies inside one cell: it is smaller than an element
      ++stats.dropped_rings;
      stats.dropped_area_m2 -= signed_area(ring);
      continue;
    }
    // Close: the last partial run continues into the first.
    for (int id : first.points) cur.points.push_back(id);
    cur.exit_edge = first.exit_edge;
    cur.exit_t = first.exit_t;
    if (ring_runs[first_index].first != c) throw std::runtime_error("tessellate: ring not closed");
    ring_runs[first_index].second = std::move(cur);
    for (auto& [cell, r] : ring_runs) runs[cell].push_back(std::move(r));
    ring_index[ri] = static_cast<int>(out.region.rings.size());
    out.region.rings.push_back(ring);
  }
  for (BoundaryPlace& bp : b.place) {
    if (bp.ring >= 0) bp.ring = ring_index[bp.ring];
    if (bp.ring < 0) bp.side = -1;
  }

  // ---- pieces: cut cells, then flood-fill the cells no ring crosses ----
  Mesh mesh(b.v, b.place);
  std::vector<std::vector<int>> pieces;
  std::vector<char> water(n_cells, 0);
  std::vector<int> queue;
  for (std::size_t c = 0; c < n_cells; ++c) {
    if (runs[c].empty()) continue;
    ++stats.clipped_cells;
    CutResult cut;
    try {
      cut = cut_convex(cells.v[c], runs[c]);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(std::string("tessellate: clipping a cell: ") + e.what());
    }
    for (auto& pc : cut.pieces) pieces.push_back(std::move(pc.v));
    for (int e : cut.kept_edges) {
      const int nb = cells.nb[c][e];
      if (nb >= 0 && runs[nb].empty() && !water[nb]) {
        water[nb] = 1;
        queue.push_back(nb);
      }
    }
  }
  while (!queue.empty()) {
    const int c = queue.back();
    queue.pop_back();
    if (!cells.bounded[c]) throw std::runtime_error("tessellate: ice reaches the outer frame");
    for (int nb : cells.nb[c]) {
      if (nb >= 0 && runs[nb].empty() && !water[nb]) {
        water[nb] = 1;
        queue.push_back(nb);
      }
    }
  }
  for (std::size_t c = 0; c < n_cells; ++c) {
    if (water[c]) pieces.push_back(cells.v[c]);
  }

  // ---- convex parts (Fig. 5c "clip, merge, reshape") ----
  for (auto& pc : pieces) {
    const auto pos = positions(b.v, pc);
    if (geom::signed_area(pos) <= 0.0) continue;  // degenerate sliver of zero area
    bool convex = pc.size() <= static_cast<std::size_t>(geom::kMaxElementVertices);
    for (std::size_t k = 0; k < pc.size() && convex; ++k) {
      const std::size_t n = pc.size();
      if (orient(pos[(k + n - 1) % n], pos[k], pos[(k + 1) % n]) < 0.0) convex = false;
    }
    if (convex) {
      mesh.add(pc);
      continue;
    }
    for (auto& part : convex_parts(b.v, pc)) {
      ++stats.split_pieces;
      mesh.add(std::move(part));
    }
  }

  // ---- merge, reshape or collapse elements that limit the time step (Sect. 5, last
  // paragraph) ----
  // An element is bad when it is small, thin, not convex enough, or sets a time step below
  // min_dt_ratio of the regular-hexagon limit at its spacing (meshgen/timestep.hpp). Smallest
  // first, each bad element is merged into the neighbour that gives the best-shaped convex union;
  // failing that, it and a neighbour are re-split along another chord into two convex elements
  // (the better the worse of the two); failing that, one of its sides is collapsed into a point.
  // A pass changes the neighbourhood of later elements, so passes repeat until one changes
  // nothing.
  auto& E = mesh.elements();
  auto& alive = mesh.alive();
  const HexagonReference hex_ref(params.material, params.radius_m);
  std::vector<int> open_groups = params.open_groups;
  std::sort(open_groups.begin(), open_groups.end());
  const auto area_fraction = [&](const std::vector<Vec2>& pos) {
    return polygon_area(pos) / hexagon_area(h(geom::area_moments(pos).centroid_m));
  };
  const auto is_bad = [&](int e) {
    const auto pos = positions(b.v, E[e]);
    return area_fraction(pos) < params.min_area_fraction ||
           aspect_ratio(pos) > params.max_aspect_ratio || !convex_ok(pos, kMinTurn_rad) ||
           dt_ratio(mesh, b.v, e, h, params.material, hex_ref, open_groups, out.region, b.place) <
               params.min_dt_ratio;
  };
  // Shape score of a re-split part: its area fraction (capped at 1: bigger is not better) over
  // its aspect ratio, which is what its own time-step ratio grows with.
  const auto score = [&](const std::vector<Vec2>& pos) {
    return std::min(area_fraction(pos), 1.0) / aspect_ratio(pos);
  };
  // The worst shape score among the elements a collapse leaves (with the collapsed position):
  // a collapse is only worth it if that beats the bad element's own.
  const auto collapse_gain = [&](const Mesh::Collapse& col) {
    const Vec2 old = b.v[col.keep];
    b.v[col.keep] = col.at;
    double worst = std::numeric_limits<double>::infinity();
    for (const auto& [id, poly] : col.changed) {
      if (!poly.empty()) worst = std::min(worst, score(positions(b.v, poly)));
    }
    b.v[col.keep] = old;
    return worst;
  };
  const auto relocate = [&](int e) {
    const auto pos_e = positions(b.v, E[e]);
    const Vec2 cen = geom::area_moments(pos_e).centroid_m;
    const double he = h(cen);
    int best_x = -1;
    Vec2 best_p = Vec2::Zero();
    double best_worst = -1.0;
    for (int x : E[e]) {
      if (b.place[x].ring >= 0) continue;
      const std::vector<int> around = mesh.users_of(x);
      bool movable = true;
      for (int r : around) movable = movable && !mesh.fixed()[r];
      if (!movable) continue;
      const auto worst_score = [&]() {
        double w = std::numeric_limits<double>::infinity();
        for (int r : around) {
          const auto pr = positions(b.v, E[r]);
          if (!convex_ok(pr, kMinTurn_rad)) return -1.0;
          w = std::min(w, score(pr));
        }
        return w;
      };
      const Vec2 old = b.v[x];
      const double before = worst_score();
      if (best_worst < before) best_worst = before;
      // Candidates: the mean of the other vertices of the elements around x, and steps away
      // from e's centroid.
      std::vector<Vec2> cand;
      Vec2 mean = Vec2::Zero();
      int count = 0;
      for (int r : around) {
        for (int y : E[r]) {
          if (y != x) mean += b.v[y], ++count;
        }
      }
      if (count > 0) cand.push_back(mean / count);
      Vec2 away = old - cen;
      if (away.norm() > 0.0) {
        away.normalize();
        for (const double f : {0.05, 0.1, 0.2, 0.3, 0.5}) cand.push_back(old + f * he * away);
      }
      for (const Vec2& p : cand) {
        b.v[x] = p;
        const double w = worst_score();
        if (w > best_worst) {
          best_worst = w;
          best_x = x;
          best_p = p;
        }
      }
      b.v[x] = old;
    }
    if (best_x < 0) return false;
    b.v[best_x] = best_p;
    return true;
  };
  std::unordered_map<int, int> landfast_group;  // element id -> group of its coast side
  for (int pass = 0; pass < 30; ++pass) {
    std::vector<std::pair<double, int>> to_fix;
    for (int e = 0; e < static_cast<int>(E.size()); ++e) {
      if (alive[e] && is_bad(e)) to_fix.emplace_back(polygon_area(positions(b.v, E[e])), e);
    }
    std::sort(to_fix.begin(), to_fix.end());
    int changed = 0;
    for (const auto& [area, e] : to_fix) {
      if (!alive[e] || !is_bad(e)) continue;
      Mesh::Plan best, plan;
      for (const auto& [k, q] : mesh.neighbours(e)) {
        if (mesh.plan_merge(e, k, q, plan) && (best.q < 0 || plan.aspect < best.aspect) &&
            area_fraction(positions(b.v, plan.U)) <= kMaxMergedAreaFraction) {
          best = plan;
        }
      }
      if (best.q >= 0) {
        mesh.apply(e, best);
        ++stats.merges;
        ++changed;
        continue;
      }
      const double own = score(positions(b.v, E[e]));
      double best_score = own;
      std::vector<int> A, B;
      int partner = -1;
      for (const auto& [k, q] : mesh.neighbours(e)) {
        const double before = std::min(own, score(positions(b.v, E[q])));
        double sc = std::max(before, best_score);
        if (mesh.plan_resplit(e, k, q, score, A, B, sc) && sc > best_score) {
          best_score = sc;
          partner = q;
        }
      }
      if (partner >= 0) {
        mesh.apply_resplit(e, partner, A, B);
        ++stats.reshapes;
        ++changed;
        continue;
      }
      // Move one of its interior vertices to where the worst of the elements around it is
      // best shaped (the vertex's neighbours' mean, or away from e's centroid by up to half a
      // spacing): a Voronoi vertex that ended up close to a ring side makes a thin piece.
      if (relocate(e)) {
        ++stats.relocations;
        ++changed;
        continue;
      }
      // Shortest side first.
      const auto pos = positions(b.v, E[e]);
      std::vector<std::pair<double, int>> sides;
      for (std::size_t k = 0; k < pos.size(); ++k) {
        sides.emplace_back((pos[(k + 1) % pos.size()] - pos[k]).norm(), static_cast<int>(k));
      }
      std::sort(sides.begin(), sides.end());
      Mesh::Collapse col;
      for (const auto& [len, k] : sides) {
        if (mesh.plan_collapse(e, k, col) && collapse_gain(col) > own) {
          mesh.apply_collapse(col);
          ++stats.collapses;
          ++changed;
          break;
        }
      }
    }
    // A pass that still changes a few elements after many is working on elements that will not
    // come right (each fix makes another elsewhere): from pass 12 on, replace what is left.
    if (changed != 0 && pass < 12) continue;
    // Sect. 5's last resort, "replace": a bad element that none of the above could fix and that
    // lies on the region's boundary becomes part of it. On a coast it is made landfast (an
    // immovable coast element, as ice in an inlet narrower than the elements would be); on open
    // sides only, it is left out (open water). Its neighbours are then looked at again.
    std::vector<int> open = params.open_groups;
    std::sort(open.begin(), open.end());
    for (int e = 0; e < static_cast<int>(E.size()); ++e) {
      if (!alive[e] || mesh.fixed()[e] || !is_bad(e)) continue;
      std::vector<char> shared(E[e].size(), 0);
      for (const auto& [k, q] : mesh.neighbours(e)) shared[k] = 1;
      int coast_group = -1;
      bool on_boundary = false;
      for (std::size_t k = 0; k < E[e].size(); ++k) {
        const int u = E[e][k], w = E[e][(k + 1) % E[e].size()];
        if (shared[k] || b.place[u].ring < 0 || b.place[w].ring < 0) continue;
        on_boundary = true;
        const int g = out.region.rings[b.place[u].ring].group[b.place[u].side];
        if (!std::binary_search(open.begin(), open.end(), g) && coast_group < 0) coast_group = g;
      }
      if (!on_boundary) {
        // A piece bridging water narrower than itself, between two or more coast points (its
        // sides all shared): landfast too, as the ice of such a passage would be.
        int on_coast = 0;
        for (int x : E[e]) {
          if (b.place[x].ring < 0) continue;
          const int g = out.region.rings[b.place[x].ring].group[b.place[x].side];
          if (std::binary_search(open.begin(), open.end(), g)) continue;
          ++on_coast;
          if (coast_group < 0) coast_group = g;
        }
        if (on_coast < 2) continue;
      }
      const double a = polygon_area(positions(b.v, E[e]));
      if (coast_group >= 0) {
        mesh.fixed()[e] = 1;
        landfast_group[e] = coast_group;
        ++stats.landfast;
        stats.landfast_area_m2 += a;
      } else if (on_boundary) {
        mesh.drop(e);
        ++stats.dropped_open;
        stats.dropped_open_area_m2 += a;
      }
      ++changed;
    }
    if (changed == 0) break;
  }

  // ---- collinear clean-up and the final check ----
  out.v = b.v;
  out.place = b.place;
  std::vector<int> use_count(b.v.size(), 0);
  for (int e = 0; e < static_cast<int>(E.size()); ++e) {
    if (!alive[e]) continue;
    for (int x : E[e]) ++use_count[x];
  }
  for (int e = 0; e < static_cast<int>(E.size()); ++e) {
    if (!alive[e]) continue;
    std::vector<int> poly = E[e];
    // A boundary vertex on a straight ring side used by this element alone is not a corner.
    for (bool again = true; again && poly.size() > 3;) {
      again = false;
      for (std::size_t k = 0; k < poly.size(); ++k) {
        const std::size_t n = poly.size();
        const int x = poly[k];
        if (b.place[x].ring < 0) continue;
        const Vec2& a = b.v[poly[(k + n - 1) % n]];
        const Vec2& c = b.v[poly[(k + 1) % n]];
        if (std::abs(orient(a, b.v[x], c)) <= 1e-12 * (c - a).squaredNorm() &&
            (c - a).dot(b.v[x] - a) > 0.0) {
          if (use_count[x] != 1) continue;  // another element has it as a corner
          poly.erase(poly.begin() + static_cast<long>(k));
          again = true;
          break;
        }
      }
    }
    const bool landfast = mesh.fixed()[e] != 0;
    if (!landfast && is_bad(e)) ++stats.unmerged;
    const int group = landfast ? landfast_group.at(e) : -1;
    out.ice.push_back(std::move(poly));
    out.landfast.push_back(landfast ? 1 : 0);
    out.landfast_group.push_back(group);
  }
  return out;
}

}  // namespace qusi::meshgen
