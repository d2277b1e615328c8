#include "meshgen/landfast.hpp"

// GCC 12 reports -Wmaybe-uninitialized inside Boost.Geometry 1.74's rescale policy after inlining
// (members assigned on every path before use; as in tests/crosscheck/test_intersection_boost.cpp):
// the location is Boost's, so silence it there only. The rescale policy (robust overlay on an
// integer grid) is kept: it moves the new crossing points by ~1e-7 of the extent at most, far
// below any spacing, and makes the overlay robust for nearly collinear coast and landfast sides.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/geometry.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#pragma GCC diagnostic pop

#include <cmath>
#include <limits>

#include "meshgen/segment_tree.hpp"

namespace qusi::meshgen {

namespace {

namespace bg = boost::geometry;
using Pt = bg::model::d2::point_xy<double>;
using Poly = bg::model::polygon<Pt, /*ClockWise=*/false, /*Closed=*/false>;
using Multi = bg::model::multi_polygon<Poly>;

void put(const std::vector<Vec2>& p, bool ccw, Poly::ring_type& out) {
  out.clear();
  if (ccw) {
    for (const Vec2& q : p) out.emplace_back(q.x(), q.y());
  } else {
    for (auto it = p.rbegin(); it != p.rend(); ++it) out.emplace_back(it->x(), it->y());
  }
}

double area_of(const std::vector<Vec2>& p) {
  PlanarRing r;
  r.p = p;
  return signed_area(r);
}

/// The region as polygons: each clockwise ring (an island) goes into the smallest
/// counter-clockwise ring that contains it.
Multi to_multi(const PlanarRegion& region) {
  std::vector<int> outer_of(region.rings.size(), -1);
  std::vector<int> outers;
  for (int r = 0; r < static_cast<int>(region.rings.size()); ++r) {
    if (signed_area(region.rings[r]) > 0.0) outers.push_back(r);
  }
  Multi m;
  m.resize(outers.size());
  for (std::size_t k = 0; k < outers.size(); ++k) {
    put(region.rings[outers[k]].p, true, m[k].outer());
  }
  for (int r = 0; r < static_cast<int>(region.rings.size()); ++r) {
    const double a = signed_area(region.rings[r]);
    if (a > 0.0) continue;
    int best = -1;
    double best_area = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < outers.size(); ++k) {
      const PlanarRing& o = region.rings[outers[k]];
      const double oa = signed_area(o);
      if (oa < best_area && ring_contains(o, region.rings[r].p[0])) {
        best = static_cast<int>(k);
        best_area = oa;
      }
    }
    if (best < 0) continue;  // a hole in no water ring: not water
    m[best].inners().emplace_back();
    put(region.rings[r].p, true, m[best].inners().back());  // already clockwise
  }
  return m;
}

PlanarRing from_ring(const Poly::ring_type& r) {
  PlanarRing out;
  for (const Pt& q : r) {
    const Vec2 p(q.x(), q.y());
    if (!out.p.empty() && out.p.back() == p) continue;
    out.p.push_back(p);
  }
  while (out.p.size() > 1 && out.p.front() == out.p.back()) out.p.pop_back();
  return out;
}

}  // namespace

LandfastResult subtract_landfast(const PlanarRegion& water,
                                 const std::vector<LandfastPolygon>& polygons) {
  LandfastResult res;
  Multi cur = to_multi(water);
  const double water_area = bg::area(cur);
  std::vector<GradedSegment> sides;
  std::vector<int> side_group;
  for (const PlanarRing& r : water.rings) {
    const std::size_t n = r.p.size();
    for (std::size_t k = 0; k < n; ++k) {
      sides.push_back({r.p[k], r.p[(k + 1) % n], 0.0, 1.0});
      side_group.push_back(r.group[k]);
    }
  }
  std::vector<char> is_landfast(side_group.size(), 0);
  for (const LandfastPolygon& lp : polygons) {
    PlanarRegion one;
    one.rings.push_back({lp.p, std::vector<int>(lp.p.size(), lp.group)});
    if (const std::string f = region_fault(one, [&](int) { return lp.name; }); !f.empty()) {
      res.fault = f;
      return res;
    }
    Poly poly;
    put(lp.p, area_of(lp.p) > 0.0, poly.outer());
    Multi inter;
    bg::intersection(cur, poly, inter);
    if (!(bg::area(inter) > 0.0)) {
      res.fault = lp.name + " does not overlap the water (it lies on land or outside the domain)";
      return res;
    }
    Multi next;
    bg::difference(cur, poly, next);
    cur = std::move(next);
    const std::size_t n = lp.p.size();
    for (std::size_t k = 0; k < n; ++k) {
      sides.push_back({lp.p[k], lp.p[(k + 1) % n], 0.0, 1.0});
      side_group.push_back(lp.group);
      is_landfast.push_back(1);
    }
  }
  // Every side of the result lies on an input side: its midpoint is nearest to that side (at a
  // rounding distance), so the nearest input side gives the group.
  const SegmentTree tree(sides);
  const auto add = [&](const Poly::ring_type& r) {
    PlanarRing ring = from_ring(r);
    const std::size_t n = ring.p.size();
    if (n < 3) return;
    for (std::size_t k = 0; k < n; ++k) {
      const int s = tree.nearest(0.5 * (ring.p[k] + ring.p[(k + 1) % n]));
      ring.group.push_back(side_group[s]);
      res.landfast_sides += is_landfast[s];
    }
    res.region.rings.push_back(std::move(ring));
  };
  for (const Poly& p : cur) {
    add(p.outer());
    for (const auto& in : p.inners()) add(in);
  }
  res.removed_area_m2 = water_area - bg::area(cur);
  if (res.region.rings.empty() || !(region_area(res.region) > 0.0)) {
    res.fault = "the landfast polygons remove all the water";
    return res;
  }
  const auto name = [](int r) {
    return "ring " + std::to_string(r) + " of the water minus the landfast ice";
  };
  if (const std::string f = region_fault(res.region, name); !f.empty()) res.fault = f;
  return res;
}

}  // namespace qusi::meshgen
