#include "meshgen/region.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace qusi::meshgen {

double signed_area(const PlanarRing& ring) noexcept {
  const std::size_t n = ring.p.size();
  if (n < 3) return 0.0;
  // Shoelace about the first point for accuracy far from the origin.
  const Vec2 o = ring.p[0];
  double a = 0.0;
  for (std::size_t k = 1; k + 1 < n; ++k) a += geom::cross(ring.p[k] - o, ring.p[k + 1] - o);
  return 0.5 * a;
}

double region_area(const PlanarRegion& region) noexcept {
  double a = 0.0;
  for (const PlanarRing& r : region.rings) a += signed_area(r);
  return a;
}

std::pair<Vec2, Vec2> bounds(const PlanarRegion& region) {
  Vec2 lo(std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
  Vec2 hi = -lo;
  for (const PlanarRing& r : region.rings) {
    for (const Vec2& p : r.p) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  return {lo, hi};
}

bool ring_contains(const PlanarRing& ring, const Vec2& p) noexcept {
  bool in = false;
  const std::size_t n = ring.p.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2& a = ring.p[i];
    const Vec2& b = ring.p[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) / (b.y() - a.y()) * (b.x() - a.x());
      if (p.x() < x) in = !in;
    }
  }
  return in;
}

namespace {

double orient(const Vec2& a, const Vec2& b, const Vec2& c) {
  return geom::cross(b - a, c - a);
}

bool segments_cross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double o1 = orient(a, b, c), o2 = orient(a, b, d);
  const double o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) {
    return true;
  }
  // Touching or collinear overlap counts as a crossing (a ring must be simple).
  const auto on = [](const Vec2& p, const Vec2& q, const Vec2& r, double o) {
    return o == 0.0 && std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) &&
           std::min(p.y(), q.y()) <= r.y() && r.y() <= std::max(p.y(), q.y());
  };
  return on(a, b, c, o1) || on(a, b, d, o2) || on(c, d, a, o3) || on(c, d, b, o4);
}

double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double l2 = d.squaredNorm();
  double t = l2 > 0.0 ? (p - a).dot(d) / l2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (a + t * d - p).norm();
}

void dp(const std::vector<Vec2>& p, std::size_t i, std::size_t j,
        const std::function<double(const Vec2&)>& tol, double scale, std::vector<char>& keep) {
  if (j <= i + 1) return;
  double dmax = -1.0;
  std::size_t kmax = i;
  for (std::size_t k = i + 1; k < j; ++k) {
    const double d = point_segment_distance(p[k], p[i], p[j]) - scale * tol(p[k]);
    if (d > dmax) dmax = d, kmax = k;
  }
  if (dmax > 0.0) {
    keep[kmax] = 1;
    dp(p, i, kmax, tol, scale, keep);
    dp(p, kmax, j, tol, scale, keep);
  }
}

/// Smallest turning angle kept at a simplified ring's vertices (radians), the same as every
/// element's (kMinTurn_rad, meshgen/tessellate.hpp). Group changes are kept by Douglas-Peucker
/// however straight the ring is there: where a GSHHG shoreline dips into the box by less than
/// the tolerance, DP leaves its entry and exit as two vertices on the box edge, and the elements
/// along that edge get turns of ~1e-6 in the plane and 0 on the sphere (a meridian is a great
/// circle), which the element file refuses. Such a vertex moves the outline by at most its
/// shorter side x 1e-3 when removed; the side then keeps the group of the side before it.
constexpr double kMinRingTurn_rad = 2e-3;

void drop_straight_vertices(PlanarRing& r) {
  bool changed = true;
  while (changed && r.p.size() > 3) {
    changed = false;
    for (std::size_t k = 0; k < r.p.size() && r.p.size() > 3; ++k) {
      const std::size_t n = r.p.size();
      const Vec2 a = r.p[k] - r.p[(k + n - 1) % n], b = r.p[(k + 1) % n] - r.p[k];
      const double turn = std::atan2(std::abs(geom::cross(a, b)), a.dot(b));
      if (turn < kMinRingTurn_rad) {
        r.p.erase(r.p.begin() + static_cast<std::ptrdiff_t>(k));
        r.group.erase(r.group.begin() + static_cast<std::ptrdiff_t>(k));
        changed = true;
      }
    }
  }
}

PlanarRing simplify_ring(const PlanarRing& r, const std::function<double(const Vec2&)>& tol,
                         double scale) {
  const std::size_t n = r.p.size();
  std::vector<char> keep(n, 0);
  std::vector<std::size_t> anchors;
  for (std::size_t k = 0; k < n; ++k) {
    if (r.group[k] != r.group[(k + n - 1) % n]) anchors.push_back(k);
  }
  if (anchors.empty()) {  // one group all round: anchor at the first point and the farthest one
    std::size_t far = 0;
    for (std::size_t k = 1; k < n; ++k) {
      if ((r.p[k] - r.p[0]).squaredNorm() > (r.p[far] - r.p[0]).squaredNorm()) far = k;
    }
    anchors = {0, far};
  }
  for (std::size_t a : anchors) keep[a] = 1;
  // Unroll the ring so that each stretch between anchors is contiguous.
  for (std::size_t m = 0; m < anchors.size(); ++m) {
    const std::size_t i = anchors[m];
    const std::size_t j = anchors[(m + 1) % anchors.size()];
    const std::size_t len = (j + n - i) % n == 0 ? n : (j + n - i) % n;
    std::vector<Vec2> stretch;
    for (std::size_t k = 0; k <= len; ++k) stretch.push_back(r.p[(i + k) % n]);
    std::vector<char> ks(stretch.size(), 0);
    dp(stretch, 0, stretch.size() - 1, tol, scale, ks);
    for (std::size_t k = 1; k + 1 < stretch.size(); ++k) {
      if (ks[k]) keep[(i + k) % n] = 1;
    }
  }
  PlanarRing out;
  for (std::size_t k = 0; k < n; ++k) {
    if (!keep[k]) continue;
    out.p.push_back(r.p[k]);
    out.group.push_back(r.group[k]);
  }
  // A side keeps the group of the side leaving its first point: DP keeps group changes, so each
  // merged side lies within one group.
  drop_straight_vertices(out);
  return out;
}

}  // namespace

std::vector<SideCrossing> side_crossings(const PlanarRegion& region, std::size_t max_report) {
  std::vector<SideCrossing> out;
  struct Side {
    int ring, side;
    Vec2 a, b;
  };
  std::vector<Side> sides;
  double total = 0.0;
  for (int r = 0; r < static_cast<int>(region.rings.size()); ++r) {
    const auto& p = region.rings[r].p;
    const int n = static_cast<int>(p.size());
    for (int k = 0; k < n; ++k) {
      sides.push_back({r, k, p[k], p[(k + 1) % n]});
      total += (p[(k + 1) % n] - p[k]).norm();
    }
  }
  if (sides.empty()) return out;
  const auto [lo, hi] = bounds(region);
  const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  const double cell = std::max(2.0 * total / static_cast<double>(sides.size()), extent / 4096.0);
  std::unordered_map<long long, std::vector<int>> grid;
  const auto key = [&](long long i, long long j) { return i * 1000003LL + j; };
  for (int s = 0; s < static_cast<int>(sides.size()); ++s) {
    const Vec2 a = sides[s].a.cwiseMin(sides[s].b), b = sides[s].a.cwiseMax(sides[s].b);
    const long long i0 = static_cast<long long>(std::floor((a.x() - lo.x()) / cell));
    const long long i1 = static_cast<long long>(std::floor((b.x() - lo.x()) / cell));
    const long long j0 = static_cast<long long>(std::floor((a.y() - lo.y()) / cell));
    const long long j1 = static_cast<long long>(std::floor((b.y() - lo.y()) / cell));
    for (long long i = i0; i <= i1; ++i) {
      for (long long j = j0; j <= j1; ++j) grid[key(i, j)].push_back(s);
    }
  }
  std::vector<std::pair<int, int>> found;
  for (auto& [k, list] : grid) {
    for (std::size_t x = 0; x < list.size(); ++x) {
      for (std::size_t y = x + 1; y < list.size(); ++y) {
        const Side& s = sides[list[x]];
        const Side& t = sides[list[y]];
        if (s.ring == t.ring) {
          const int n = static_cast<int>(region.rings[s.ring].p.size());
          if ((s.side + 1) % n == t.side || (t.side + 1) % n == s.side) {
            // Adjacent sides share a point; they cross only if collinear and overlapping.
            const Vec2& shared = (s.side + 1) % n == t.side ? s.b : s.a;
            const Vec2 u = (s.side + 1) % n == t.side ? s.a : s.b;
            const Vec2 w = (s.side + 1) % n == t.side ? t.b : t.a;
            if (orient(shared, u, w) == 0.0 && (u - shared).dot(w - shared) > 0.0) {
              found.emplace_back(std::min(list[x], list[y]), std::max(list[x], list[y]));
            }
            continue;
          }
        }
        if (segments_cross(s.a, s.b, t.a, t.b)) {
          found.emplace_back(std::min(list[x], list[y]), std::max(list[x], list[y]));
        }
      }
    }
  }
  std::sort(found.begin(), found.end());
  found.erase(std::unique(found.begin(), found.end()), found.end());
  for (const auto& [x, y] : found) {
    if (out.size() == max_report) break;
    out.push_back({sides[x].ring, sides[x].side, sides[y].ring, sides[y].side});
  }
  return out;
}

PlanarRegion simplify(const PlanarRegion& region,
                      const std::function<double(const Vec2&)>& tolerance) {
  PlanarRegion out = region;
  double scale = 1.0;
  for (int attempt = 0; attempt <= 8; ++attempt) {
    PlanarRegion s;
    for (const PlanarRing& r : region.rings) {
      PlanarRing q = scale > 0.0 ? simplify_ring(r, tolerance, scale) : r;
      if (q.p.size() >= 3) s.rings.push_back(std::move(q));
    }
    if (side_crossings(s, 1).empty()) return s;
    scale = attempt == 7 ? 0.0 : 0.5 * scale;
  }
  return out;
}

std::string region_fault(const PlanarRegion& region,
                         const std::function<std::string(int)>& ring_name) {
  for (int r = 0; r < static_cast<int>(region.rings.size()); ++r) {
    const auto& p = region.rings[r].p;
    if (p.size() < 3) return ring_name(r) + " has fewer than 3 distinct vertices";
    for (std::size_t k = 0; k < p.size(); ++k) {
      if (p[k] == p[(k + 1) % p.size()]) {
        return ring_name(r) + " repeats vertex " + std::to_string(k) + " (consecutive duplicates)";
      }
    }
    if (signed_area(region.rings[r]) == 0.0) return ring_name(r) + " has zero area";
  }
  const auto x = side_crossings(region, 1);
  if (!x.empty()) {
    const auto& c = x.front();
    if (c.ring_a == c.ring_b) {
      return ring_name(c.ring_a) + " is self-intersecting: side " + std::to_string(c.side_a) +
             " crosses side " + std::to_string(c.side_b);
    }
    return ring_name(c.ring_a) + " side " + std::to_string(c.side_a) + " crosses " +
           ring_name(c.ring_b) + " side " + std::to_string(c.side_b);
  }
  if (!(region_area(region) > 0.0)) return "the region is empty (zero area)";
  return "";
}

}  // namespace qusi::meshgen

namespace qusi::meshgen {

namespace {

/// Where sides a0-a1 and b0-b1 meet: their crossing or, for touching or collinear sides, an
/// endpoint of one lying on the other.
Vec2 meeting_point(const Vec2& a0, const Vec2& a1, const Vec2& b0, const Vec2& b1) {
  const Vec2 r = a1 - a0, s = b1 - b0;
  const double den = geom::cross(r, s);
  if (den != 0.0) {
    const double t = std::clamp(geom::cross(b0 - a0, s) / den, 0.0, 1.0);
    return a0 + t * r;
  }
  // Parallel: the first endpoint lying on the other side (segments_cross found one).
  const auto on = [](const Vec2& p, const Vec2& q, const Vec2& x) {
    return std::min(p.x(), q.x()) <= x.x() && x.x() <= std::max(p.x(), q.x()) &&
           std::min(p.y(), q.y()) <= x.y() && x.y() <= std::max(p.y(), q.y());
  };
  if (on(a0, a1, b0)) return b0;
  if (on(a0, a1, b1)) return b1;
  if (on(b0, b1, a0)) return a0;
  return a1;
}

/// A loop of a ring: the crossing point x, then the ring points from..to (inclusive, cyclic),
/// without consecutive duplicates. groups: x gets gx (the side leaving it).
PlanarRing loop_of(const PlanarRing& r, const Vec2& x, int gx, std::size_t from, std::size_t to) {
  const std::size_t n = r.p.size();
  PlanarRing out;
  out.p.push_back(x);
  out.group.push_back(gx);
  for (std::size_t k = from;; k = (k + 1) % n) {
    if (r.p[k] == out.p.back()) {
      out.group.back() = r.group[k];
    } else {
      out.p.push_back(r.p[k]);
      out.group.push_back(r.group[k]);
    }
    if (k == to) break;
  }
  while (out.p.size() > 1 && out.p.back() == out.p.front()) {
    out.p.pop_back();
    out.group.pop_back();
  }
  return out;
}

}  // namespace

Vec2 crossing_point(const PlanarRegion& region, const SideCrossing& c) {
  const auto& a = region.rings[c.ring_a].p;
  const auto& b = region.rings[c.ring_b].p;
  return meeting_point(a[c.side_a], a[(c.side_a + 1) % a.size()], b[c.side_b],
                       b[(c.side_b + 1) % b.size()]);
}

std::vector<LoopRepair> repair_self_crossings(PlanarRegion& region, std::size_t max_repairs) {
  std::vector<LoopRepair> done;
  while (done.size() < max_repairs) {
    const std::vector<SideCrossing> x = side_crossings(region, std::size_t(-1));
    const auto it = std::find_if(x.begin(), x.end(),
                                 [](const SideCrossing& c) { return c.ring_a == c.ring_b; });
    if (it == x.end()) break;
    PlanarRing& r = region.rings[it->ring_a];
    const std::size_t n = r.p.size();
    const std::size_t a = static_cast<std::size_t>(std::min(it->side_a, it->side_b));
    const std::size_t b = static_cast<std::size_t>(std::max(it->side_a, it->side_b));
    LoopRepair rep;
    rep.ring = it->ring_a;
    rep.group = r.group[a];
    if (b == a + 1 || (a == 0 && b == n - 1)) {
      // Adjacent sides folded back onto each other (a spike): remove the tip they share.
      const std::size_t tip = b == a + 1 ? b : 0;
      rep.at = r.p[tip];
      rep.removed_points = 1;
      r.p.erase(r.p.begin() + static_cast<std::ptrdiff_t>(tip));
      r.group.erase(r.group.begin() + static_cast<std::ptrdiff_t>(tip));
      done.push_back(rep);
      if (r.p.size() < 3) break;
      continue;
    }
    const Vec2 m = meeting_point(r.p[a], r.p[(a + 1) % n], r.p[b], r.p[(b + 1) % n]);
    // Loop 1: m -> p[a+1] ... p[b] -> m; loop 2: m -> p[b+1] ... p[a] -> m.
    PlanarRing l1 = loop_of(r, m, r.group[a], (a + 1) % n, b);
    PlanarRing l2 = loop_of(r, m, r.group[b], (b + 1) % n, a);
    const double whole = signed_area(r);
    const double s1 = signed_area(l1), s2 = signed_area(l2);
    const bool same1 = (s1 > 0.0) == (whole > 0.0) && s1 != 0.0;
    const bool same2 = (s2 > 0.0) == (whole > 0.0) && s2 != 0.0;
    // Keep the loop running the ring's way; of two such lobes, the larger.
    const bool keep1 = same1 && (!same2 || std::abs(s1) >= std::abs(s2));
    rep.at = m;
    rep.removed_area_m2 = std::abs(keep1 ? s2 : s1);
    rep.removed_points = static_cast<int>(keep1 ? (n + a - b) % n : b - a);
    rep.reversed = !(keep1 ? same2 : same1);
    PlanarRing& kept = keep1 ? l1 : l2;
    const PlanarRing& gone = keep1 ? l2 : l1;
    if (kept.p.size() >= n) break;  // no progress (degenerate overlap): region_fault names it
    // A point of the removed loop off the crossing: inside the kept loop or not.
    const bool within = gone.p.size() > 1 && ring_contains(kept, gone.p[1]);
    rep.now_inside = within == (whole > 0.0);
    r = std::move(kept);
    done.push_back(rep);
    if (r.p.size() < 3) break;  // nothing left to repair: region_fault names it
  }
  return done;
}

}  // namespace qusi::meshgen
