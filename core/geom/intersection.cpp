#include "core/geom/intersection.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace qusi::geom {
namespace {

// Distances below kRelTol * (size of the pair) count as zero: a point that close to a side lies on
// it. 1e-12 is ~1e4 ulps of the coordinates (computed relative to a local origin), far above
// rounding in the signed distances and far below any physical overlap.
constexpr double kRelTol = 1e-12;

// Relative margin of the distance bounds in intersect_convex (see there): far above the rounding
// of a signed distance (a few 1e-16), far below the √2 spread of the bounds themselves.
constexpr double kBoundMargin = 1e-9;

struct Ring {
  int n = 0;
  std::array<Vec2, kMaxClipVertices> v;
  std::array<SideSource, kMaxClipVertices> s;
  std::array<std::int8_t, kMaxClipVertices> idx;

  void emit(const Vec2& x, SideSource src, std::int8_t index, double eps) noexcept {
    if (n > 0 && (x - v[n - 1]).cwiseAbs().maxCoeff() <= eps) {
      // Zero-length side: keep the earlier vertex, which now starts the later side.
      s[n - 1] = src;
      idx[n - 1] = index;
      return;
    }
    v[n] = x;
    s[n] = src;
    idx[n] = index;
    ++n;
  }
};

}  // namespace

bool separated(PolygonView p, PolygonView q) noexcept {
  // (Indices wrap by a compare, not by %: an integer division per side cost more than the test.)
  const auto outside_all = [](PolygonView a, PolygonView b) {
    const std::size_t na = a.size();
    for (std::size_t i = 0; i < na; ++i) {
      const Vec2 o = a[i];
      const Vec2 e = a[i + 1 == na ? 0 : i + 1] - o;
      bool all_out = true;
      for (const Vec2& v : b) {
        if (cross(e, v - o) > 0.0) {
          all_out = false;
          break;
        }
      }
      if (all_out) return true;
    }
    return false;
  };
  return outside_all(p, q) || outside_all(q, p);
}

void intersect_convex(PolygonView p, PolygonView q, Intersection& out) noexcept {
  out.n = 0;
  out.area_m2 = 0.0;
  out.q_inside_p = out.p_inside_q = false;
  out.n_chords = 0;
  out.n_crossings = 0;
  if (p.size() < 3 || q.size() < 3) return;
  // Each clip adds at most one vertex, so the rings below (Q clipped by P's sides one at a time)
  // hold |P| + |Q| vertices: two element outlines (polygon.hpp) always fit.
  assert(p.size() + q.size() <= static_cast<std::size_t>(kMaxClipVertices));

  // Work relative to a local origin so that the tolerance is relative to the pair's size.
  const Vec2 origin = p[0];
  double size = 0.0;
  for (const Vec2& v : p) size = std::max(size, (v - origin).cwiseAbs().maxCoeff());
  for (const Vec2& v : q) size = std::max(size, (v - origin).cwiseAbs().maxCoeff());
  const double eps = kRelTol * size;

  // Two rings used in turn (swapping pointers, not the ~600-byte rings). Indices wrap by a
  // compare, not by %: integer divisions were a large part of the cost.
  Ring rings[2];
  Ring* cur = &rings[0];
  Ring* next = &rings[1];
  cur->n = static_cast<int>(q.size());
  for (int j = 0; j < cur->n; ++j) {
    cur->v[j] = q[j] - origin;
    cur->s[j] = SideSource::q;
    cur->idx[j] = static_cast<std::int8_t>(j);
  }

  // The signed distance of a vertex from P's side i is d = cross(e, v − a) / |e|, and it is used
  // twice: classified against ±eps, and, on a side that cuts the ring, to place the cut. Most
  // sides cut nothing, and there the classification alone matters; it follows from c = cross(e,
  // v − a) without the square root and division of 1/|e| (their latency was the largest single
  // cost), because |e|_inf ≤ |e| ≤ |e|_1: c > eps |e|_1 means d > eps, |c| < eps |e|_inf means
  // |d| < eps. The margin kBoundMargin covers the few roundings of d = c · fl(1/|e|) (≲ 1e-15
  // relative) many times over. A vertex inside the margin band, or a side that cuts, takes
  // d = c · (1.0 / e.norm()) exactly as before, so the results are the same bits. The bounds are
  // used only where eps is a normal number and eps |e|_1 is finite (no underflow, no overflow).
  const int np = static_cast<int>(p.size());
  std::array<Vec2, kMaxClipVertices> side_start, side_dir;
  std::array<double, kMaxClipVertices> side_lo, side_hi;
  for (int i = 0; i < np; ++i) {
    side_start[i] = p[i] - origin;
    side_dir[i] = p[i + 1 == np ? 0 : i + 1] - p[i];
    const Vec2 ae = side_dir[i].cwiseAbs();
    side_lo[i] = eps * std::max(ae.x(), ae.y()) * (1.0 - kBoundMargin);
    side_hi[i] = eps * (ae.x() + ae.y()) * (1.0 + kBoundMargin);
  }
  const bool bounds_usable = eps >= std::numeric_limits<double>::min();

  std::array<double, kMaxClipVertices> c, d;
  std::array<int, kMaxClipVertices> cls;  // +1 inside, 0 on the line, -1 outside
  for (int i = 0; i < np; ++i) {
    const Vec2 a = side_start[i];
    const Vec2 e = side_dir[i];
    const int nc = cur->n;
    const double lo = side_lo[i], hi = side_hi[i];
    bool exact = !bounds_usable || !std::isfinite(hi);
    int n_out = 0, n_on = 0;
    for (int k = 0; k < nc; ++k) {
      c[k] = cross(e, cur->v[k] - a);
      const double ac = std::abs(c[k]);
      cls[k] = c[k] > hi ? 1 : (c[k] < -hi ? -1 : 0);
      exact = exact || !(ac > hi || ac < lo);  // in the band (or NaN): decide from d
      n_out += cls[k] < 0;
      n_on += cls[k] == 0;
    }
    if (exact || (n_out > 0 && n_out < nc)) {
      // The cut (or an undecided vertex) needs d itself.
      const double inv_len = 1.0 / e.norm();
      n_out = n_on = 0;
      for (int k = 0; k < nc; ++k) {
        d[k] = c[k] * inv_len;
        cls[k] = d[k] > eps ? 1 : (d[k] < -eps ? -1 : 0);
        n_out += cls[k] < 0;
        n_on += cls[k] == 0;
      }
    }
    if (n_out == nc) return;  // Q (as clipped so far) lies outside this side: no overlap
    if (n_out == 0) {
      // Nothing to cut (the usual case for sides far from the overlap); only sides running along
      // this clip line change their label.
      for (int k = 0; n_on >= 2 && k < nc; ++k) {
        const int kn = k + 1 == nc ? 0 : k + 1;
        if (cls[k] == 0 && cls[kn] == 0 && cur->s[k] == SideSource::q) {
          cur->s[k] = SideSource::both;
        }
      }
      continue;
    }
    const auto side = static_cast<std::int8_t>(i);
    next->n = 0;
    for (int k = 0; k < nc; ++k) {
      const int kn = k + 1 == nc ? 0 : k + 1;
      if (cls[k] >= 0) {
        if (cls[kn] >= 0) {
          SideSource src = cur->s[k];
          // A side running along this clip line, with the kept region on its left: shared.
          if (cls[k] == 0 && cls[kn] == 0 && src == SideSource::q) src = SideSource::both;
          next->emit(cur->v[k], src, cur->idx[k], eps);
        } else if (cls[k] > 0) {
          next->emit(cur->v[k], cur->s[k], cur->idx[k], eps);
          const double t = d[k] / (d[k] - d[kn]);
          next->emit(cur->v[k] + t * (cur->v[kn] - cur->v[k]), SideSource::p, side, eps);
        } else {
          next->emit(cur->v[k], SideSource::p, side, eps);
        }
      } else if (cls[kn] > 0) {
        const double t = d[k] / (d[k] - d[kn]);
        next->emit(cur->v[k] + t * (cur->v[kn] - cur->v[k]), cur->s[k], cur->idx[k], eps);
      }
    }
    if (next->n >= 2 && (next->v[next->n - 1] - next->v[0]).cwiseAbs().maxCoeff() <= eps) {
      --next->n;
    }
    if (next->n < 3) return;
    std::swap(cur, next);
  }

  const double area = signed_area({cur->v.data(), static_cast<std::size_t>(cur->n)});
  if (area <= eps * size) return;  // a sliver thinner than the tolerance: touching, not overlap

  out.n = cur->n;
  out.area_m2 = area;
  bool any_p = false, any_q = false;
  for (int k = 0; k < cur->n; ++k) {
    out.vertex[k] = cur->v[k] + origin;
    out.side_source[k] = cur->s[k];
    out.side_index[k] = cur->idx[k];
    any_p = any_p || cur->s[k] != SideSource::q;
    any_q = any_q || cur->s[k] != SideSource::p;
  }
  out.q_inside_p = !any_p;
  out.p_inside_q = !any_q;

  const int n = out.n;
  for (int k = 0; k < n; ++k) {
    const int kp = k == 0 ? n - 1 : k - 1;
    if (out.side_source[k] != out.side_source[kp]) out.crossing[out.n_crossings++] = out.vertex[k];
  }
  if (out.q_inside_p) return;  // no chord: the caller reports containment

  // Chords: maximal runs of Q sides, starting the scan just after a non-Q side.
  int start = 0;
  while (out.side_source[start] == SideSource::q) ++start;
  for (int m = 0, k = start; m < n; ++m, k = k + 1 == n ? 0 : k + 1) {
    const SideSource s = out.side_source[k];
    const int knext = k + 1 == n ? 0 : k + 1;
    if (s == SideSource::both) {
      out.chord[out.n_chords++] = {out.vertex[k], out.vertex[knext], 0.5};
    } else if (s == SideSource::q) {
      const int kprev = k == 0 ? n - 1 : k - 1;
      if (out.side_source[kprev] != SideSource::q) {
        out.chord[out.n_chords++] = {out.vertex[k], out.vertex[knext], 1.0};
      } else {
        out.chord[out.n_chords - 1].exit = out.vertex[knext];
      }
    }
  }
}

}  // namespace qusi::geom
