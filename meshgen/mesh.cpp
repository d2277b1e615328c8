#include "meshgen/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <new>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "core/geom/polygon.hpp"
#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "core/model/toml_util.hpp"
#include "meshgen/gshhg.hpp"
#include "meshgen/landfast.hpp"
#include "meshgen/size_function.hpp"

namespace qusi::meshgen {

namespace {

geom::Vec3 unit(const LonLatDeg& p) {
  return geom::unit_from_lonlat({geom::deg_to_rad(p.lon_deg), geom::deg_to_rad(p.lat_deg)});
}

LonLatDeg lonlat(const geom::Vec3& u) {
  const geom::LonLat ll = geom::lonlat_from_unit(u);
  return {geom::rad_to_deg(ll.lon_rad), geom::rad_to_deg(ll.lat_rad)};
}

/// A polygon side as a great-circle arc (as element sides are), densified to `step_m`.
void densify_arc(const LonLatDeg& a, const LonLatDeg& b, double step_m, double radius_m,
                 std::vector<LonLatDeg>& out) {
  const geom::Vec3 ua = unit(a), ub = unit(b);
  const double ang = geom::central_angle(ua, ub);
  const int n = std::clamp(static_cast<int>(std::ceil(ang * radius_m / step_m)), 1, 20000);
  out.push_back(a);
  for (int k = 1; k < n; ++k) {
    const double t = static_cast<double>(k) / n;
    const double s = std::sin(ang);
    const geom::Vec3 u = (std::sin((1 - t) * ang) / s) * ua + (std::sin(t * ang) / s) * ub;
    out.push_back(lonlat(u));
  }
}

PlanarRing reversed(const PlanarRing& r) {
  const std::size_t n = r.p.size();
  PlanarRing q;
  for (std::size_t j = 0; j < n; ++j) {
    q.p.push_back(r.p[n - 1 - j]);
    q.group.push_back(r.group[(2 * n - 2 - j) % n]);
  }
  return q;
}

void bad_domain(const MeshSpec& spec, const std::string& what, const std::string& allowed) {
  throw InputError(spec.source + ": [domain]: " + what + "; allowed: " + allowed);
}

std::string lonlat_text(const LonLatDeg& p) {
  using model::toml_util::format_number;
  const auto round = [](double v) { return std::round(v * 1e4) / 1e4; };  // 1e-4 deg: 10 m
  return "[" + format_number(round(p.lon_deg)) + ", " + format_number(round(p.lat_deg)) + "]";
}

/// Side `group - 1` of a polygon spec, counted over all its rings: "side k ([lon, lat] to
/// [lon, lat])" with k numbered within its ring (docs/meshgen.md "Labels").
std::string spec_side_text(const MeshSpec& spec, int group) {
  int k = group - 1;
  for (const auto& ring : spec.rings) {
    const int n = static_cast<int>(ring.size());
    if (k < n) {
      return "side " + std::to_string(k) + " (" + lonlat_text(ring[k]) + " to " +
             lonlat_text(ring[(k + 1) % n]) + ")";
    }
    k -= n;
  }
  return "side ?";
}

/// The first crossing of the region's sides, if any, as a message naming the rings, the sides
/// as the user wrote them (polygon) or the shorelines (gshhg), and where they cross.
std::string crossing_fault(const MeshSpec& spec, const PlanarRegion& region, const Projection& proj,
                           const std::function<std::string(int)>& ring_name) {
  const std::vector<SideCrossing> x = side_crossings(region, 1);
  if (x.empty()) return "";
  const SideCrossing& c = x.front();
  LonLatDeg at;
  proj.inverse_deg(crossing_point(region, c), at.lon_deg, at.lat_deg);
  int ga = region.rings[c.ring_a].group[c.side_a];
  int gb = region.rings[c.ring_b].group[c.side_b];
  if (c.ring_a == c.ring_b && ga > gb) std::swap(ga, gb);  // the spec's order, not the plane's
  if (spec.domain == DomainKind::polygon) {
    if (c.ring_a == c.ring_b) {
      return ring_name(c.ring_a) + " is self-intersecting: its " + spec_side_text(spec, ga) +
             " crosses its " + spec_side_text(spec, gb) + " at " + lonlat_text(at);
    }
    return ring_name(c.ring_a) + " " + spec_side_text(spec, ga) + " crosses " +
           ring_name(c.ring_b) + " " + spec_side_text(spec, gb) + " at " + lonlat_text(at);
  }
  const auto what = [](int g) {
    return g >= kShorelineGroupBase
               ? "the shoreline of GSHHS polygon " + std::to_string(g - kShorelineGroupBase)
               : std::string("a box edge");
  };
  return ring_name(c.ring_a) + " (" + what(ga) + ") crosses " +
         (c.ring_a == c.ring_b ? std::string("itself") : ring_name(c.ring_b)) + " (" + what(gb) +
         ") at " + lonlat_text(at) +
         ": the GSHHG data is not simple there and could not be repaired (the box is not at "
         "fault)";
}

std::string count_text(double v) {
  std::ostringstream o;
  o.precision(3);
  o << v;
  return o.str();
}

}  // namespace

std::vector<Vec2> element_polygon(const MeshResult& m, std::size_t index) {
  const std::vector<int>& ids =
      index < m.planar.ice.size() ? m.planar.ice[index] : m.coast[index - m.planar.ice.size()].v;
  std::vector<Vec2> out;
  for (int i : ids) out.push_back(m.planar.v[i]);
  return out;
}

MeshResult generate_mesh(const MeshSpec& spec) {
  return generate_mesh(spec, GenerateOptions{});
}

MeshResult generate_mesh(const MeshSpec& spec, const GenerateOptions& opt) {
  const auto say = [&](const std::string& line) {
    if (opt.progress) opt.progress(line);
  };
  MeshResult res;
  // ---- Fig. 5a: the domain polygon, in lon/lat ----
  std::vector<std::vector<LonLatDeg>> rings;
  std::vector<std::vector<int>> groups;
  LonLatDeg centre = spec.centre;
  double min_spacing = spec.spacing_m;
  for (const Refinement& r : spec.refine) min_spacing = std::min(min_spacing, r.spacing_m);
  if (spec.coast_refine.enabled) min_spacing = std::min(min_spacing, spec.coast_refine.spacing_m);
  if (spec.domain == DomainKind::polygon) {
    int side = 0;
    geom::Vec3 sum = geom::Vec3::Zero();
    for (const auto& ring : spec.rings) {
      std::vector<LonLatDeg> pts;
      std::vector<int> g;
      for (std::size_t k = 0; k < ring.size(); ++k) {
        const std::size_t before = pts.size();
        densify_arc(ring[k], ring[(k + 1) % ring.size()], 0.5 * min_spacing, spec.radius_m, pts);
        g.insert(g.end(), pts.size() - before, 1 + side++);
      }
      rings.push_back(std::move(pts));
      groups.push_back(std::move(g));
    }
    for (const LonLatDeg& p : spec.rings[0]) sum += unit(p);
    if (!spec.has_centre) {
      if (sum.norm() < 1e-12)
        bad_domain(spec, "the outer ring has no centre", "a ring within a hemisphere");
      centre = lonlat(sum);
    }
  } else {
    const GshhgBox box{spec.lon_min_deg, spec.lon_max_deg, spec.lat_min_deg, spec.lat_max_deg};
    const std::string file = gshhg_file(spec.gshhg_dir, spec.resolution);
    say("domain: reading " + file);
    GshhgWater water;
    try {
      // Every island is read: min_island_area_km2 is applied below to the islands' areas on
      // the sphere as meshed, so that what is left out can be counted and measured.
      water = read_gshhg_water(file, box, 0.0);
    } catch (const InputError& e) {
      throw InputError(spec.source + ": [domain]: " + e.what());
    }
    res.domain_note =
        file + ": " + std::to_string(water.shoreline_points) + " shoreline points in the box";
    for (auto& r : water.rings) {
      rings.push_back(std::move(r.points));
      groups.push_back(std::move(r.group));
    }
    if (!spec.has_centre) {
      centre = {0.5 * (spec.lon_min_deg + spec.lon_max_deg),
                0.5 * (spec.lat_min_deg + spec.lat_max_deg)};
      if (centre.lon_deg > 180.0) centre.lon_deg -= 360.0;
    }
  }

  // ---- projection and the planar region ----
  const Projection proj(spec.projection, centre.lon_deg, centre.lat_deg, spec.radius_m);
  res.projection = proj.definition();
  PlanarRegion region;
  for (std::size_t r = 0; r < rings.size(); ++r) {
    PlanarRing pr;
    for (const LonLatDeg& p : rings[r]) pr.p.push_back(proj.forward_deg(p.lon_deg, p.lat_deg));
    pr.group = groups[r];
    // Drop consecutive duplicates (a densified side can end where the next begins).
    PlanarRing clean;
    for (std::size_t k = 0; k < pr.p.size(); ++k) {
      if (k > 0 && pr.p[k] == clean.p.back()) continue;
      clean.p.push_back(pr.p[k]);
      clean.group.push_back(pr.group[k]);
    }
    while (clean.p.size() > 1 && clean.p.front() == clean.p.back()) {
      clean.p.pop_back();
      clean.group.pop_back();
    }
    region.rings.push_back(std::move(clean));
  }
  std::vector<int> source_ring(region.rings.size());  // index in the spec / GSHHG rings
  for (std::size_t r = 0; r < source_ring.size(); ++r) source_ring[r] = static_cast<int>(r);
  {
    std::size_t points = 0;
    for (const PlanarRing& r : region.rings) points += r.p.size();
    say("domain: " + std::to_string(region.rings.size()) + " rings, " + std::to_string(points) +
        " outline points, projection " + res.projection);
  }
  const auto ring_name = [&](int r) {
    const int q = source_ring[r];
    if (spec.domain == DomainKind::gshhg) return "water ring " + std::to_string(q);
    return q == 0 ? std::string("outer ring (outer_lonlat_deg)")
                  : "island " + std::to_string(q - 1) + " (islands_lonlat_deg)";
  };
  if (spec.domain == DomainKind::polygon) {
    // Ice on the left: the outer ring counter-clockwise, islands clockwise (seen from above).
    for (std::size_t r = 0; r < region.rings.size(); ++r) {
      const double a = signed_area(region.rings[r]);
      if ((r == 0) != (a > 0.0)) region.rings[r] = reversed(region.rings[r]);
    }
  }
  // Islands (clockwise rings) below the threshold are left out before anything else looks at
  // them; the plane area is the area on the sphere in the default (equal-area) projection.
  {
    const double min_area_m2 = 1e6 * spec.min_island_area_km2;
    PlanarRegion kept;
    std::vector<int> kept_source;
    for (std::size_t r = 0; r < region.rings.size(); ++r) {
      const double a = signed_area(region.rings[r]);
      // Polygon domains: a degenerate island of the user's is refused below, not dropped.
      // GSHHG: an island reduced to fewer than 3 points by the resolution is dropped.
      const bool drop = spec.domain == DomainKind::polygon
                            ? r > 0 && region.rings[r].p.size() >= 3 && a < 0.0 && -a < min_area_m2
                            : region.rings[r].p.size() < 3 || (a <= 0.0 && -a < min_area_m2);
      if (drop) {
        ++res.islands.dropped;
        res.islands.dropped_area_m2 += std::abs(a);
        continue;
      }
      kept.rings.push_back(std::move(region.rings[r]));
      kept_source.push_back(source_ring[r]);
    }
    region = std::move(kept);
    source_ring = std::move(kept_source);
  }
  if (spec.domain == DomainKind::gshhg) {
    // GSHHG shorelines that cross themselves (the Drygalski Ice Tongue at levels l and i) are
    // the data's fault, not the user's: cut the loop out and say so in the report.
    for (const LoopRepair& r : repair_self_crossings(region)) {
      ShorelineRepair s;
      proj.inverse_deg(r.at, s.at.lon_deg, s.at.lat_deg);
      s.group = r.group;
      s.removed_area_km2 = r.removed_area_m2 * 1e-6;
      s.removed_points = r.removed_points;
      s.twisted = r.reversed;
      s.now_water = r.now_inside;
      res.repairs.push_back(s);
    }
  }
  if (const std::string f = crossing_fault(spec, region, proj, ring_name); !f.empty()) {
    bad_domain(spec, f,
               spec.domain == DomainKind::polygon
                   ? "closed, simple rings with nonzero area that do not cross each other"
                   : "another resolution (h, f) or a box that leaves this point out");
  }
  if (const std::string f = region_fault(region, ring_name); !f.empty()) {
    bad_domain(spec, f, "closed, simple rings with nonzero area that do not cross each other");
  }
  if (spec.domain == DomainKind::polygon) {
    for (std::size_t r = 1; r < region.rings.size(); ++r) {
      if (!ring_contains(region.rings[0], region.rings[r].p[0])) {
        bad_domain(spec, ring_name(static_cast<int>(r)) + " lies outside the outer ring",
                   "islands inside the outer ring");
      }
      for (std::size_t q = 1; q < region.rings.size(); ++q) {
        if (q != r && ring_contains(region.rings[q], region.rings[r].p[0])) {
          bad_domain(
              spec,
              ring_name(static_cast<int>(r)) + " lies inside " + ring_name(static_cast<int>(q)),
              "islands that do not contain each other");
        }
      }
    }
  }
  // ---- landfast ice: subtracted from the water, its edge a coast of its own ----
  if (!spec.landfast.empty()) {
    std::vector<LandfastPolygon> polys;
    for (const Landfast& l : spec.landfast) {
      std::vector<LonLatDeg> pts;
      for (std::size_t k = 0; k < l.ring.size(); ++k) {
        densify_arc(l.ring[k], l.ring[(k + 1) % l.ring.size()], 0.5 * min_spacing, spec.radius_m,
                    pts);
      }
      LandfastPolygon lp;
      lp.group = l.group;
      lp.name = l.name;
      for (const LonLatDeg& p : pts) {
        const Vec2 q = proj.forward_deg(p.lon_deg, p.lat_deg);
        if (lp.p.empty() || !(lp.p.back() == q)) lp.p.push_back(q);
      }
      while (lp.p.size() > 1 && lp.p.front() == lp.p.back()) lp.p.pop_back();
      polys.push_back(std::move(lp));
    }
    LandfastResult lf = subtract_landfast(region, polys);
    if (!lf.fault.empty()) {
      bad_domain(spec, lf.fault,
                 "[[domain.landfast]] polygons that are simple rings, overlap the water and "
                 "leave some of it");
    }
    region = std::move(lf.region);
    res.landfast.polygons = static_cast<int>(polys.size());
    res.landfast.removed_area_m2 = lf.removed_area_m2;
    res.landfast.sides = lf.landfast_sides;
  }
  res.input_region = region;

  // ---- the size function (Fig. 5b) ----
  std::vector<SizeFeature> features;
  for (const Refinement& r : spec.refine) {
    SizeFeature f;
    f.kind = static_cast<SizeFeature::Kind>(r.kind);
    for (const LonLatDeg& p : r.where) f.p.push_back(proj.forward_deg(p.lon_deg, p.lat_deg));
    f.spacing_m = r.spacing_m;
    f.growth = r.growth;
    features.push_back(std::move(f));
  }
  std::vector<GradedSegment> graded;
  if (spec.coast_refine.enabled) {
    // Distance to the coast: every outline side that gets coast elements (not open water).
    std::vector<int> open = spec.open_groups;
    std::sort(open.begin(), open.end());
    for (const PlanarRing& r : region.rings) {
      const std::size_t n = r.p.size();
      for (std::size_t k = 0; k < n; ++k) {
        if (std::binary_search(open.begin(), open.end(), r.group[k])) continue;
        graded.push_back(
            {r.p[k], r.p[(k + 1) % n], spec.coast_refine.spacing_m, spec.coast_refine.growth});
      }
    }
    res.coast_refinement_sides = static_cast<int>(graded.size());
  }
  for (const PlanarRing& r : region.rings) {
    const double a = signed_area(r);
    if (a >= 0.0) continue;  // not an island
    ++res.islands.kept;
    if (res.islands.smallest_kept_area_m2 == 0.0 || -a < res.islands.smallest_kept_area_m2) {
      res.islands.smallest_kept_area_m2 = -a;
    }
    // Spacing at most diameter_fraction x the island's diameter on its sides, so that no cell
    // can hold the whole ring (docs/meshgen.md). The diameter is at least the larger side of
    // the ring's box: islands for which even that gives the far-field spacing need no term.
    Vec2 lo = r.p[0], hi = r.p[0];
    for (const Vec2& q : r.p) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
    if (spec.islands.diameter_fraction * (hi - lo).maxCoeff() >= spec.spacing_m) continue;
    double d2 = 0.0;
    for (std::size_t i = 0; i < r.p.size(); ++i) {
      for (std::size_t j = i + 1; j < r.p.size(); ++j) {
        d2 = std::max(d2, (r.p[i] - r.p[j]).squaredNorm());
      }
    }
    const double s = spec.islands.diameter_fraction * std::sqrt(d2);
    if (s >= spec.spacing_m) continue;
    if (res.islands.smallest_spacing_m == 0.0 || s < res.islands.smallest_spacing_m) {
      res.islands.smallest_spacing_m = s;
    }
    const std::size_t n = r.p.size();
    for (std::size_t k = 0; k < n; ++k) {
      graded.push_back({r.p[k], r.p[(k + 1) % n], s, spec.islands.growth});
    }
  }
  const SizeFunction h(spec.spacing_m, std::move(features), std::move(graded));
  res.min_spacing_m = h.min_spacing();
  res.max_spacing_m = h.max_spacing();
  if (spec.simplify_fraction > 0.0) {
    region = simplify(region, [&](const Vec2& p) { return spec.simplify_fraction * h(p); });
  }
  if (region.rings.empty() || !(region_area(region) > 0.0)) {
    bad_domain(spec, "the region is empty after simplification",
               "a domain larger than the spacing");
  }

  // ---- what it will cost, before anything proportional to it is allocated ----
  res.estimate = estimate_mesh(region, h);
  {
    const MeshEstimate& e = res.estimate;
    const std::string est = "about " + count_text(e.ice_elements) + " elements (" +
                            count_text(e.memory_bytes * 1e-9) + " GB at " +
                            count_text(kMeshBytesPerPoint * 1e-3) + " kB per point, " +
                            count_text(e.band_points) + " points outside the outline)";
    const std::string fix =
        "a coarser spacing_km, a smaller domain or fewer refinements (docs/meshgen.md \"Size "
        "limits\")";
    if (e.ice_elements > opt.max_elements) {
      throw InputError(spec.source + ": [size]: the spacing asks for " + est +
                       ", above the limit of " + count_text(opt.max_elements) +
                       " elements (qusi mesh --max-elements); allowed: " + fix);
    }
    if (opt.max_memory_bytes > 0.0 && e.memory_bytes > opt.max_memory_bytes) {
      throw InputError(spec.source + ": [size]: the spacing asks for " + est + ", more than the " +
                       count_text(opt.max_memory_bytes * 1e-9) +
                       " GB of memory available (MemAvailable, /proc/meminfo); allowed: " + fix);
    }
    say("estimate: " + est);
  }

  // ---- elements (Fig. 5b-c) and the coast (Fig. 5d) ----
  TessellationParams tp;
  tp.perturbation = spec.perturbation;
  tp.seed = spec.seed;
  tp.smoothing_iterations = spec.smoothing_iterations;
  tp.min_area_fraction = spec.min_area_fraction;
  tp.max_aspect_ratio = spec.max_aspect_ratio;
  tp.material = spec.material;
  tp.open_groups = spec.open_groups;
  // The clean-up aims 10 % above the target: its plane own-ratio (meshgen/timestep.hpp) bounds
  // the bonds but not every candidate collision World counts, and on the Bering spec the
  // World ratio came out up to 2.5 % below the clean-up's (0.390 at a clean-up target of 0.4).
  tp.min_dt_ratio = 1.1 * spec.min_dt_ratio;
  tp.radius_m = spec.radius_m;
  say("tessellate: points, smoothing, Voronoi cells, clipping, merging (about " +
      count_text(res.estimate.ice_elements) + " elements)");
  try {
    res.planar = tessellate(region, h, tp, res.tess);
  } catch (const std::bad_alloc&) {
    // Within the limits but more than this machine holds (the estimate is approximate).
    throw InputError(spec.source + ": [size]: out of memory while generating about " +
                     count_text(res.estimate.ice_elements) +
                     " elements; allowed: a coarser spacing_km or a smaller domain "
                     "(docs/meshgen.md \"Size limits\")");
  }
  if (res.planar.ice.empty()) {
    bad_domain(spec, "no element fits in the domain", "a domain larger than the spacing");
  }
  // Islands lost by the simplification or dropped by the tessellation as smaller than a cell:
  // covered with ice. The island term above exists to make this impossible; the report and the
  // exit code say so if it happens.
  {
    int before = 0, after = 0;
    for (const PlanarRing& r : res.input_region.rings) before += signed_area(r) < 0.0;
    for (const PlanarRing& r : res.planar.region.rings) after += signed_area(r) < 0.0;
    res.islands.lost = before - after;
  }
  CoastParams cp;
  cp.depth_factor = spec.coast_depth_factor;
  cp.open_groups = spec.open_groups;
  say("coast: " + std::to_string(res.planar.ice.size()) + " ice elements made, " +
      std::to_string(res.tess.merges) + " merges; coastal elements");
  res.coast = coast_elements(res.planar, h, cp, res.coast_stats);
  say("sphere: " + std::to_string(res.planar.v.size()) + " vertices of " +
      std::to_string(res.planar.ice.size() + res.coast.size()) + " elements back on the sphere");

  // ---- Fig. 5e: back onto the sphere, each vertex once ----
  std::vector<LonLatDeg> ll(res.planar.v.size());
  std::vector<char> done(res.planar.v.size(), 0);
  const auto vertex = [&](int id) {
    if (!done[id]) {
      proj.inverse_deg(res.planar.v[id], ll[id].lon_deg, ll[id].lat_deg);
      done[id] = 1;
    }
    return ll[id];
  };
  std::vector<int> free_slip = spec.free_slip_groups;
  std::sort(free_slip.begin(), free_slip.end());
  res.file.source = "qusi mesh " + spec.source;
  res.file.defaults = spec.material;
  for (std::size_t e = 0; e < res.planar.ice.size(); ++e) {
    model::ElementRecord r;
    const bool landfast = res.planar.landfast[e] != 0;
    r.kind = landfast ? model::ElementKind::coast : model::ElementKind::ice;
    r.group = landfast ? res.planar.landfast_group[e] : spec.ice_group;
    r.material = spec.material;
    if (landfast) {
      r.bond = spec.bonded && !std::binary_search(free_slip.begin(), free_slip.end(), r.group);
    }
    for (int id : res.planar.ice[e]) r.vertices.push_back(vertex(id));
    res.file.records.push_back(std::move(r));
  }
  for (const CoastElement& c : res.coast) {
    model::ElementRecord r;
    r.kind = model::ElementKind::coast;
    r.group = c.group;
    r.material = spec.material;
    r.bond = spec.bonded && !std::binary_search(free_slip.begin(), free_slip.end(), c.group);
    for (int id : c.v) r.vertices.push_back(vertex(id));
    res.file.records.push_back(std::move(r));
  }
  for (std::size_t e = 0; e < res.file.records.size(); ++e) {
    const std::vector<Vec2> poly = element_polygon(res, e);
    res.spacing_m.push_back(h(geom::area_moments(poly).centroid_m));
  }
  try {
    model::validate_element_file(res.file);
  } catch (const InputError& e) {
    // Inverting the projection changes an element's turning angles by about its size times its
    // distance from the projection centre over R²; the plane elements keep 2e-3 rad
    // (kMinTurn_rad). Where that change can reach half of it, an element that is not convex on
    // the sphere is the domain's size, not a bug.
    double reach_m = 0.0;
    for (const Vec2& p : res.planar.v) reach_m = std::max(reach_m, p.norm());
    const double change = res.max_spacing_m * reach_m / (spec.radius_m * spec.radius_m);
    const std::string what = e.what();
    if (change > 0.5 * kMinTurn_rad && what.find("non-convex") != std::string::npos) {
      bad_domain(spec,
                 "the domain reaches " + std::to_string(static_cast<long>(reach_m / 1e3)) +
                     " km from the projection's centre, too far for one plane at a spacing of " +
                     std::to_string(static_cast<long>(res.max_spacing_m / 1e3)) +
                     " km: inverting the projection leaves an element that is not convex on "
                     "the sphere (" +
                     what.substr(0, what.find("; allowed")) + ")",
                 "a domain whose spacing x reach / R^2 is below 1e-3 (here " +
                     model::toml_util::format_number(change) +
                     "): a smaller domain, or a finer far-field spacing");
    }
    throw std::runtime_error(std::string("qusi mesh: a generated element is invalid: ") + e.what());
  }
  return res;
}

}  // namespace qusi::meshgen
