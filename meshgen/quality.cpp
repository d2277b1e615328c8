#include "meshgen/quality.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "core/geom/intersection.hpp"
#include "core/geom/polygon.hpp"
#include "core/model/bond_detection.hpp"
#include "core/model/world.hpp"
#include "meshgen/timestep.hpp"

namespace qusi::meshgen {

namespace {

Distribution distribution(std::vector<double> x) {
  Distribution d;
  if (x.empty()) return d;
  std::sort(x.begin(), x.end());
  const auto at = [&](double q) {
    return x[static_cast<std::size_t>(q * static_cast<double>(x.size() - 1) + 0.5)];
  };
  d.min = x.front();
  d.max = x.back();
  d.p05 = at(0.05);
  d.median = at(0.5);
  d.p95 = at(0.95);
  double s = 0.0;
  for (double v : x) s += v;
  d.mean = s / static_cast<double>(x.size());
  return d;
}

double smallest_angle_deg(const std::vector<Vec2>& p) {
  double best = 180.0;
  const std::size_t n = p.size();
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 a = p[(k + n - 1) % n] - p[k], b = p[(k + 1) % n] - p[k];
    best = std::min(best, geom::rad_to_deg(std::atan2(std::abs(geom::cross(a, b)), a.dot(b))));
  }
  return best;
}

nlohmann::json to_json(const Distribution& d) {
  return {{"min", d.min}, {"p05", d.p05}, {"median", d.median},
          {"p95", d.p95}, {"max", d.max}, {"mean", d.mean}};
}

}  // namespace

QualityReport assess(const MeshResult& m, double radius_m) {
  QualityReport q;
  q.ice = 0;
  q.coast = static_cast<int>(m.coast.size());
  const std::size_t n = m.file.records.size();
  std::vector<std::vector<Vec2>> poly(n);
  std::vector<double> area, aspect, verts;
  q.smallest_angle_deg = 180.0;
  q.smallest_coast_angle_deg = 180.0;
  const auto is_ice = [&](std::size_t e) {
    return e < m.planar.ice.size() && !(e < m.planar.landfast.size() && m.planar.landfast[e]);
  };
  for (std::size_t e = 0; e < n; ++e) {
    poly[e] = element_polygon(m, e);
    const double a = geom::signed_area(poly[e]);
    if (!is_ice(e) && e < m.planar.ice.size()) {
      ++q.landfast;
      q.landfast_area_m2 += a;
    }
    if (is_ice(e)) {
      area.push_back(a * 1e-6);
      aspect.push_back(aspect_ratio(poly[e]));
      verts.push_back(static_cast<double>(poly[e].size()));
      q.ice_area_m2 += a;
      q.smallest_angle_deg = std::min(q.smallest_angle_deg, smallest_angle_deg(poly[e]));
    } else {
      q.smallest_coast_angle_deg =
          std::min(q.smallest_coast_angle_deg, smallest_angle_deg(poly[e]));
    }
  }
  q.ice = static_cast<int>(area.size());
  std::vector<double> depth;
  for (const CoastElement& c : m.coast) {
    depth.push_back(c.depth_fraction);
    const bool shallow = c.depth_fraction < kMinCoastDepthFraction;
    q.shallow_coast += shallow ? 1 : 0;
    q.shallow_land_limited += shallow && c.land_limited ? 1 : 0;
    q.shallow_shape_limited += shallow && !c.land_limited && c.shape_limited ? 1 : 0;
  }
  q.coast_depth = distribution(depth);
  q.coast += q.landfast;
  q.ice_area_km2 = distribution(area);
  q.ice_aspect = distribution(aspect);
  q.ice_vertices = distribution(verts);
  // The clean-up's landfast pieces still fill the region; the pieces it left out on open sides
  // do not, so the region they were part of is measured without them.
  q.dropped_open_area_m2 = m.tess.dropped_open_area_m2;
  q.region_area_m2 = region_area(m.planar.region) - q.dropped_open_area_m2;
  q.coverage_error =
      std::abs(q.ice_area_m2 + q.landfast_area_m2 - q.region_area_m2) / q.region_area_m2;

  // Overlaps: every pair whose bounding boxes meet, through a uniform grid.
  Vec2 lo = poly[0][0], hi = poly[0][0];
  double mean_size = 0.0;
  std::vector<std::pair<Vec2, Vec2>> box(n);
  for (std::size_t e = 0; e < n; ++e) {
    Vec2 a = poly[e][0], b = poly[e][0];
    for (const Vec2& p : poly[e]) a = a.cwiseMin(p), b = b.cwiseMax(p);
    box[e] = {a, b};
    lo = lo.cwiseMin(a);
    hi = hi.cwiseMax(b);
    mean_size += (b - a).maxCoeff();
  }
  mean_size /= static_cast<double>(n);
  const double cell = std::max(mean_size, (hi - lo).maxCoeff() / 2048.0);
  const int nx = static_cast<int>((hi.x() - lo.x()) / cell) + 1;
  std::unordered_map<long long, std::vector<int>> grid;
  for (std::size_t e = 0; e < n; ++e) {
    const int i0 = static_cast<int>((box[e].first.x() - lo.x()) / cell);
    const int i1 = static_cast<int>((box[e].second.x() - lo.x()) / cell);
    const int j0 = static_cast<int>((box[e].first.y() - lo.y()) / cell);
    const int j1 = static_cast<int>((box[e].second.y() - lo.y()) / cell);
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i)
        grid[static_cast<long long>(j) * nx + i].push_back(static_cast<int>(e));
    }
  }
  std::vector<std::pair<int, int>> pairs;
  for (const auto& [k, list] : grid) {
    for (std::size_t a = 0; a < list.size(); ++a) {
      for (std::size_t b = a + 1; b < list.size(); ++b) {
        pairs.emplace_back(std::min(list[a], list[b]), std::max(list[a], list[b]));
      }
    }
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  geom::Intersection x;
  for (const auto& [a, b] : pairs) {
    if (box[a].second.x() < box[b].first.x() || box[b].second.x() < box[a].first.x() ||
        box[a].second.y() < box[b].first.y() || box[b].second.y() < box[a].first.y()) {
      continue;
    }
    if (geom::separated(poly[a], poly[b])) continue;
    geom::intersect_convex(poly[a], poly[b], x);
    const double smaller = std::min(geom::signed_area(poly[a]), geom::signed_area(poly[b]));
    const double f = x.area_m2 / smaller;
    // Neighbours share sides exactly; rounding of the clipping leaves ~1e-15 of their area.
    if (f > 1e-9) {
      ++q.overlaps;
      q.max_overlap_fraction = std::max(q.max_overlap_fraction, f);
    }
  }

  // Sides shared vertex for vertex (by vertex id) between two bondable elements.
  std::unordered_map<unsigned long long, int> side_owner;
  const auto key = [](int a, int b) {
    return (static_cast<unsigned long long>(static_cast<unsigned>(a)) << 32) |
           static_cast<unsigned>(b);
  };
  const auto ids = [&](std::size_t e) -> const std::vector<int>& {
    return e < m.planar.ice.size() ? m.planar.ice[e] : m.coast[e - m.planar.ice.size()].v;
  };
  for (std::size_t e = 0; e < n; ++e) {
    const auto& v = ids(e);
    for (std::size_t k = 0; k < v.size(); ++k)
      side_owner[key(v[k], v[(k + 1) % v.size()])] = static_cast<int>(e);
  }
  for (std::size_t e = 0; e < n; ++e) {
    if (!m.file.records[e].bond) continue;
    const auto& v = ids(e);
    for (std::size_t k = 0; k < v.size(); ++k) {
      const auto it = side_owner.find(key(v[(k + 1) % v.size()], v[k]));
      if (it != side_owner.end() && it->second > static_cast<int>(e) &&
          m.file.records[it->second].bond) {
        ++q.shared_sides;
      }
    }
  }
  const auto elements = model::make_elements(m.file, radius_m);
  for (const auto& el : elements)
    q.sphere_ice_area_m2 += el.kind == model::ElementKind::ice ? el.area_m2() : 0.0;
  const auto bonds = model::detect_bonds(elements, model::bond_flags(m.file), radius_m);
  q.bonds = static_cast<int>(bonds.bonds.size());
  q.bond_violations = static_cast<int>(bonds.violations.size());
  q.max_bond_mismatch_m = bonds.max_mismatch_m;
  for (const auto& b : bonds.bonds) {
    if ((elements[b.i].kind == model::ElementKind::coast) !=
        (elements[b.j].kind == model::ElementKind::coast)) {
      ++q.ice_coast_bonds;
    }
  }

  // The time step, as `qusi run` estimates it for a case that reads this file with no
  // parameters of its own (bond stiffness from the elements' material, eq 9-10).
  model::WorldSpec ws;
  ws.elements = elements;
  ws.bondable = model::bond_flags(m.file);
  ws.params.planet.radius_m = radius_m;
  const model::World world(std::move(ws));
  // Per contact: its 1/ω over regular hexagons at the finer of its ice elements' spacings (a
  // contact between a fine and a coarse element is the fine one's to keep: in a mesh graded
  // from one spacing to another, that is the limit it has). An ice element's ratio is the
  // smallest over the contacts it is the finer ice element of; the clean-up's own rates bound
  // exactly this (meshgen/timestep.hpp).
  const HexagonReference hex_ref(m.file.defaults, radius_m);
  std::vector<double> element_ratio(n, std::numeric_limits<double>::infinity());
  std::vector<double> element_w2(n, 0.0);
  const auto add = [&](int i, int j, double k) {
    const bool fi = world.motion(i) == model::Motion::free;
    const bool fj = world.motion(j) == model::Motion::free;
    const double rate2 = model::contact_rate2(k, world.body(i), fi, world.body(j), fj);
    if (!(rate2 > 0.0)) return;
    const bool ice_i = elements[i].kind == model::ElementKind::ice;
    const bool ice_j = elements[j].kind == model::ElementKind::ice;
    if (!ice_i && !ice_j) return;
    const int e = !ice_j || (ice_i && m.spacing_m[i] <= m.spacing_m[j]) ? i : j;
    const double r = 1.0 / std::sqrt(rate2) / hex_ref.dt_s(m.spacing_m[e]);
    element_ratio[e] = std::min(element_ratio[e], r);
    element_w2[e] = std::max(element_w2[e], rate2);
  };
  for (const auto& b : world.bonds())
    add(b.i, b.j, model::bond_rate_stiffness_N_m(world.bond_spec(b)));
  for (const auto& c : world.collisions()) {
    add(c.i, c.j, model::collision_rate_stiffness_N_m(c.spec));
  }
  std::vector<double> ratios;
  double w2_max = 0.0;
  double worst = std::numeric_limits<double>::infinity();
  for (std::size_t e = 0; e < n; ++e) {
    if (!std::isfinite(element_ratio[e])) continue;
    const double r = element_ratio[e];
    ratios.push_back(r);
    if (element_w2[e] > w2_max) {
      w2_max = element_w2[e];
      q.limit_element_dt_s = hex_ref.dt_s(m.spacing_m[e]);
    }
    if (r < worst) {
      worst = r;
      q.worst_dt_element = static_cast<int>(e);
      q.worst_dt_at = m.file.records[e].vertices.front();
      q.worst_dt_spacing_m = m.spacing_m[e];
    }
  }
  q.dt_limit_s = world.max_stiffness_rate2() > 0.0 ? 1.0 / std::sqrt(world.max_stiffness_rate2())
                                                   : std::numeric_limits<double>::infinity();
  q.dt_ratio = distribution(ratios);
  return q;
}

std::string report_json(const MeshResult& m, const QualityReport& q, const std::string& spec) {
  nlohmann::json j;
  j["spec"] = spec;
  j["projection"] = m.projection;
  j["domain"] = m.domain_note;
  j["spacing_km"] = {{"min", m.min_spacing_m * 1e-3}, {"max", m.max_spacing_m * 1e-3}};
  j["elements"] = {{"ice", q.ice}, {"coast", q.coast}};
  j["ice_area_km2"] = to_json(q.ice_area_km2);
  j["ice_aspect_ratio"] = to_json(q.ice_aspect);
  j["ice_vertices"] = to_json(q.ice_vertices);
  // No coast elements (every side open): null, not the 180 deg the minimum starts from.
  j["smallest_angle_deg"] = {{"ice", q.smallest_angle_deg},
                             {"coast", q.coast > 0 ? nlohmann::json(q.smallest_coast_angle_deg)
                                                   : nlohmann::json(nullptr)}};
  j["coverage"] = {{"region_area_km2", q.region_area_m2 * 1e-6},
                   {"ice_area_km2", q.ice_area_m2 * 1e-6},
                   {"relative_error", q.coverage_error},
                   {"sphere_ice_area_km2", q.sphere_ice_area_m2 * 1e-6}};
  j["overlaps"] = {{"pairs", q.overlaps}, {"max_fraction", q.max_overlap_fraction}};
  j["time_step"] = {{"limit_s", q.dt_limit_s},
                    {"hexagon_limit_at_that_element_s", q.limit_element_dt_s},
                    {"ratio_to_hexagons", to_json(q.dt_ratio)},
                    {"worst_element", q.worst_dt_element},
                    {"worst_lonlat_deg", {q.worst_dt_at.lon_deg, q.worst_dt_at.lat_deg}},
                    {"worst_spacing_km", q.worst_dt_spacing_m * 1e-3}};
  j["landfast"] = {{"elements", q.landfast}, {"area_km2", q.landfast_area_m2 * 1e-6}};
  j["coast_depth_fraction"] = to_json(q.coast_depth);
  j["coast_shallower_than"] = {{"fraction", kMinCoastDepthFraction},
                               {"elements", q.shallow_coast},
                               {"reaching_ice_beyond_the_land", q.shallow_land_limited},
                               {"meeting_other_walls", q.shallow_shape_limited}};
  j["bonds"] = {{"found", q.bonds},
                {"expected_shared_sides", q.shared_sides},
                {"ice_coast", q.ice_coast_bonds},
                {"violations", q.bond_violations},
                {"max_mismatch_m", q.max_bond_mismatch_m}};
  j["islands"] = {{"kept", m.islands.kept},
                  {"smallest_kept_area_km2", m.islands.smallest_kept_area_m2 * 1e-6},
                  {"smallest_spacing_km", m.islands.smallest_spacing_m * 1e-3},
                  {"dropped_below_threshold", m.islands.dropped},
                  {"dropped_area_km2", m.islands.dropped_area_m2 * 1e-6},
                  {"lost", m.islands.lost}};
  j["landfast_ice"] = {{"polygons", m.landfast.polygons},
                       {"removed_water_km2", m.landfast.removed_area_m2 * 1e-6},
                       {"outline_sides", m.landfast.sides}};
  j["coast_refinement_sides"] = m.coast_refinement_sides;
  j["estimate"] = {{"ice_elements", m.estimate.ice_elements},
                   {"band_points", m.estimate.band_points},
                   {"memory_bytes", m.estimate.memory_bytes}};
  nlohmann::json repairs = nlohmann::json::array();
  for (const ShorelineRepair& r : m.repairs) {
    repairs.push_back({{"gshhs_id", r.group - kShorelineGroupBase},
                       {"lon_deg", r.at.lon_deg},
                       {"lat_deg", r.at.lat_deg},
                       {"removed_area_km2", r.removed_area_km2},
                       {"removed_points", r.removed_points},
                       {"loop", r.twisted ? "twisted" : "lobe"},
                       {"now", r.now_water ? "water" : "land"}});
  }
  j["shoreline_repairs"] = repairs;
  const TessellationStats& t = m.tess;
  j["stages"] = {{"generators", t.generators},
                 {"fixed_points", t.fixed_points},
                 {"clipped_cells", t.clipped_cells},
                 {"convex_parts", t.split_pieces},
                 {"merges", t.merges},
                 {"reshapes", t.reshapes},
                 {"relocations", t.relocations},
                 {"collapses", t.collapses},
                 {"landfast", t.landfast},
                 {"dropped_open", t.dropped_open},
                 {"dropped_open_area_km2", t.dropped_open_area_m2 * 1e-6},
                 {"unmerged_small_or_thin", t.unmerged},
                 {"dropped_rings", t.dropped_rings},
                 {"dropped_area_km2", t.dropped_area_m2 * 1e-6},
                 {"coast_shrunk", m.coast_stats.shrunk},
                 {"coast_dropped", m.coast_stats.dropped},
                 {"coast_triangles", m.coast_stats.triangles},
                 {"coast_sides_backed_by_landfast", m.coast_stats.backed_by_landfast},
                 {"landfast_walls", m.coast_stats.landfast_walls},
                 {"open_sides", m.coast_stats.open_sides}};
  return j.dump(2) + "\n";
}

std::string plot_json(const MeshResult& m) {
  nlohmann::json j;
  j["projection"] = m.projection;
  nlohmann::json el = nlohmann::json::array();
  for (std::size_t e = 0; e < m.file.records.size(); ++e) {
    nlohmann::json xy = nlohmann::json::array();
    for (const Vec2& p : element_polygon(m, e)) xy.push_back({p.x() * 1e-3, p.y() * 1e-3});
    const bool ice = e < m.planar.ice.size() && !m.planar.landfast[e];
    // Coast elements' depth over the local spacing (-1: not a coast element from meshgen/coast).
    const double depth =
        e >= m.planar.ice.size() ? m.coast[e - m.planar.ice.size()].depth_fraction : -1.0;
    el.push_back({{"kind", ice ? "ice" : "coast"},
                  {"landfast", e < m.planar.ice.size() && !ice},
                  {"depth_fraction", depth},
                  {"land_limited",
                   e >= m.planar.ice.size() && m.coast[e - m.planar.ice.size()].land_limited},
                  {"group", m.file.records[e].group},
                  {"xy_km", xy}});
  }
  j["elements"] = el;
  nlohmann::json rings = nlohmann::json::array();
  for (const PlanarRing& r : m.input_region.rings) {
    nlohmann::json xy = nlohmann::json::array();
    for (const Vec2& p : r.p) xy.push_back({p.x() * 1e-3, p.y() * 1e-3});
    rings.push_back(xy);
  }
  j["domain_rings_km"] = rings;
  return j.dump() + "\n";
}

std::string plot_script_path() {
  return std::string(QUSI_SCRIPTS_DIR) + "/plot_mesh.py";
}

}  // namespace qusi::meshgen
