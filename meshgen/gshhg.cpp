#include "meshgen/gshhg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <utility>

#include "core/model/errors.hpp"
#include "core/model/h5.hpp"
#include "core/model/toml_util.hpp"
#include "meshgen/cut.hpp"

namespace qusi::meshgen {

namespace {

constexpr std::int64_t kDelta = 65535;  // GSHHS_MAX_DELTA: offsets per bin side
constexpr double kBoxInset_deg = 1e-7;
// A box edge closer to a pole than this (11 cm) is the pole: its points become one vertex.
constexpr double kPoleSnap_deg = 1e-6;

struct Segment {
  std::vector<std::pair<std::int64_t, std::int64_t>> p;  // global integer coordinates
  bool closed = false;
  int gid = 0;
};

struct Chain {
  std::vector<model::LonLatDeg> p;
  bool cycle = false;
  int gid = 0;
};

std::string box_text(const GshhgBox& b) {
  using model::toml_util::format_number;
  return "box lon [" + format_number(b.lon_min_deg) + ", " + format_number(b.lon_max_deg) +
         "] lat [" + format_number(b.lat_min_deg) + ", " + format_number(b.lat_max_deg) + "] deg";
}

struct Reader {
  std::string file;
  double bs = 0.0;  // bin size, degrees
  int nx = 0, ny = 0;
  std::vector<std::int64_t> first_seg, nseg, node_info;
  std::vector<std::int64_t> seg_info, seg_start, seg_gid;
  std::vector<double> area_km2;
  model::h5::File h5;

  explicit Reader(const std::string& f) : file(f) {
    if (!std::filesystem::exists(file)) {
      throw InputError(file +
                       ": GSHHG file not found; allowed: an installed binned GSHHG file "
                       "(Debian gmt-gshhg-low: c, l, i; gmt-gshhg-high: h; "
                       "gmt-gshhg-full: f; scripts/install-deps.sh)");
    }
    h5 = model::h5::File::open_read_only(file);
    const auto scalar = [&](const char* name) { return h5.read<std::int64_t>(name).values.at(0); };
    bs = static_cast<double>(scalar("Bin_size_in_minutes")) / 60.0;
    nx = static_cast<int>(scalar("N_bins_in_360_longitude_range"));
    ny = static_cast<int>(scalar("N_bins_in_180_degree_latitude_range"));
    first_seg = h5.read<std::int64_t>("Id_of_first_segment_in_a_bin").values;
    nseg = h5.read<std::int64_t>("N_segments_in_a_bin").values;
    node_info = h5.read<std::int64_t>("Embedded_node_levels_in_a_bin").values;
    seg_info = h5.read<std::int64_t>("Embedded_npts_levels_exit_entry_for_a_segment").values;
    seg_start = h5.read<std::int64_t>("Id_of_first_point_in_a_segment").values;
    seg_gid = h5.read<std::int64_t>("Id_of_GSHHS_ID").values;
    area_km2 = h5.read<double>("The_km_squared_area_of_polygons").values;
    if (nx <= 0 || ny <= 0 || first_seg.size() != static_cast<std::size_t>(nx) * ny) {
      throw InputError(file +
                       ": not a binned GSHHG shoreline file (bin tables inconsistent); "
                       "allowed: binned_GSHHS_<res>.nc");
    }
  }

  /// Level-1 segments of bin (continuous column c, row r from the north), with the area filter.
  std::vector<Segment> segments(std::int64_t c, int r, double min_area_km2, int only_gid = -1) {
    std::vector<Segment> out;
    const int col = static_cast<int>(((c % nx) + nx) % nx);
    const std::size_t b = static_cast<std::size_t>(r) * nx + col;
    const std::int64_t s0 = first_seg[b], ns = nseg[b];
    if (ns <= 0) return out;
    std::int64_t p0 = seg_start[s0], p1 = p0;
    for (std::int64_t s = s0; s < s0 + ns; ++s) {
      p0 = std::min(p0, seg_start[s]);
      p1 = std::max(p1, seg_start[s] + (seg_info[s] >> 9));
    }
    const auto dx = h5.open_dataset("Relative_longitude_from_SW_corner_of_bin")
                        .read_rows<std::int64_t>(p0, p1)
                        .values;
    const auto dy = h5.open_dataset("Relative_latitude_from_SW_corner_of_bin")
                        .read_rows<std::int64_t>(p0, p1)
                        .values;
    const std::int64_t x0 = c * kDelta;
    const std::int64_t y0 = static_cast<std::int64_t>(ny - 1 - r) * kDelta;
    for (std::int64_t s = s0; s < s0 + ns; ++s) {
      const std::int64_t info = seg_info[s];
      const int level = static_cast<int>((info >> 6) & 7);
      if (level != 1) continue;
      const int gid = static_cast<int>(seg_gid[s]);
      if (only_gid >= 0 && gid != only_gid) continue;
      if (gid < 0 || gid >= static_cast<int>(area_km2.size()) ||
          std::abs(area_km2[gid]) < min_area_km2) {
        continue;
      }
      Segment seg;
      seg.gid = gid;
      seg.closed = ((info >> 3) & 7) == 4;
      const std::int64_t n = info >> 9;
      for (std::int64_t k = 0; k < n; ++k) {
        const std::int64_t i = seg_start[s] + k - p0;
        // Offsets are unsigned 16-bit (PACKAGES.md): the file stores them as signed shorts.
        seg.p.emplace_back(x0 + (dx[i] & 0xFFFF), y0 + (dy[i] & 0xFFFF));
      }
      if (seg.closed && seg.p.size() > 1 && seg.p.front() == seg.p.back()) seg.p.pop_back();
      if (seg.p.size() >= 2) out.push_back(std::move(seg));
    }
    return out;
  }

  model::LonLatDeg degrees(std::pair<std::int64_t, std::int64_t> q) const {
    return {static_cast<double>(q.first) * bs / static_cast<double>(kDelta),
            -90.0 + static_cast<double>(q.second) * bs / static_cast<double>(kDelta)};
  }

  /// Shorelines near the box joined across bins.
  std::vector<Chain> chains(const GshhgBox& box, double min_area_km2, int only_gid = -1) {
    const std::int64_t c0 = static_cast<std::int64_t>(std::floor(box.lon_min_deg / bs)) - 1;
    const std::int64_t c1 = static_cast<std::int64_t>(std::floor(box.lon_max_deg / bs)) + 1;
    const int r0 = std::max(0, static_cast<int>(std::floor((90.0 - box.lat_max_deg) / bs)) - 1);
    const int r1 =
        std::min(ny - 1, static_cast<int>(std::floor((90.0 - box.lat_min_deg) / bs)) + 1);
    std::vector<Segment> segs;
    for (int r = r0; r <= r1; ++r) {
      for (std::int64_t c = c0; c <= c1; ++c) {
        for (Segment& s : segments(c, r, min_area_km2, only_gid)) segs.push_back(std::move(s));
      }
    }
    std::map<std::pair<std::int64_t, std::int64_t>, int> by_entry;
    for (int i = 0; i < static_cast<int>(segs.size()); ++i) {
      if (!segs[i].closed) by_entry[segs[i].p.front()] = i;
    }
    std::vector<int> next(segs.size(), -1);
    std::vector<char> has_prev(segs.size(), 0);
    for (int i = 0; i < static_cast<int>(segs.size()); ++i) {
      if (segs[i].closed) continue;
      const auto it = by_entry.find(segs[i].p.back());
      if (it != by_entry.end() && it->second != i) {
        next[i] = it->second;
        has_prev[it->second] = 1;
      }
    }
    std::vector<Chain> out;
    std::vector<char> done(segs.size(), 0);
    const auto follow = [&](int start) {
      Chain ch;
      ch.gid = segs[start].gid;
      int i = start;
      while (i >= 0 && !done[i]) {
        done[i] = 1;
        const auto& p = segs[i].p;
        for (std::size_t k = (ch.p.empty() ? 0 : 1); k < p.size(); ++k)
          ch.p.push_back(degrees(p[k]));
        i = next[i];
      }
      ch.cycle = (i == start);
      if (ch.cycle && ch.p.size() > 1) ch.p.pop_back();  // the junction repeats the first point
      return ch;
    };
    for (int i = 0; i < static_cast<int>(segs.size()); ++i) {
      if (segs[i].closed) {
        done[i] = 1;
        Chain ch;
        ch.gid = segs[i].gid;
        ch.cycle = true;
        for (const auto& q : segs[i].p) ch.p.push_back(degrees(q));
        out.push_back(std::move(ch));
      }
    }
    for (int i = 0; i < static_cast<int>(segs.size()); ++i) {
      if (!done[i] && !has_prev[i]) out.push_back(follow(i));
    }
    for (int i = 0; i < static_cast<int>(segs.size()); ++i) {
      if (!done[i]) out.push_back(follow(i));
    }
    // Longitudes continuous with the box: the box may extend beyond 360 or below 0.
    const double mid = 0.5 * (box.lon_min_deg + box.lon_max_deg);
    for (Chain& ch : out) {
      for (model::LonLatDeg& q : ch.p) {
        while (q.lon_deg < mid - 180.0) q.lon_deg += 360.0;
        while (q.lon_deg >= mid + 180.0) q.lon_deg -= 360.0;
      }
    }
    return out;
  }

  /// Whether the point is in the ocean, by the level of the south-west node of its bin and the
  /// parity of level-1 crossings between that node and the point.
  bool in_water(double lon, double lat, double min_area_km2) {
    const std::int64_t c = static_cast<std::int64_t>(std::floor(lon / bs));
    const int r = std::clamp(static_cast<int>(std::floor((90.0 - lat) / bs)), 0, ny - 1);
    const int col = static_cast<int>(((c % nx) + nx) % nx);
    const int level =
        static_cast<int>((node_info[static_cast<std::size_t>(r) * nx + col] >> 9) & 7);
    bool water = level == 0;
    const double ax = static_cast<double>(c) * bs, ay = 90.0 - (r + 1) * bs;
    for (const Segment& s : segments(c, r, min_area_km2)) {
      const std::size_t n = s.p.size();
      for (std::size_t k = 0; k + (s.closed ? 0 : 1) < n; ++k) {
        const model::LonLatDeg p = degrees(s.p[k]), q = degrees(s.p[(k + 1) % n]);
        const auto orient = [](double x1, double y1, double x2, double y2, double x3, double y3) {
          return (x2 - x1) * (y3 - y1) - (y2 - y1) * (x3 - x1);
        };
        const double o1 = orient(ax, ay, lon, lat, p.lon_deg, p.lat_deg);
        const double o2 = orient(ax, ay, lon, lat, q.lon_deg, q.lat_deg);
        const double o3 = orient(p.lon_deg, p.lat_deg, q.lon_deg, q.lat_deg, ax, ay);
        const double o4 = orient(p.lon_deg, p.lat_deg, q.lon_deg, q.lat_deg, lon, lat);
        if ((o1 > 0) != (o2 > 0) && (o3 > 0) != (o4 > 0)) water = !water;
      }
    }
    return water;
  }
};

// Box edges: 0 south (west to east), 1 east (south to north), 2 north (east to west), 3 west.
struct Clipper {
  double x0, x1, y0, y1;
  bool inside(const model::LonLatDeg& p) const {
    return p.lon_deg >= x0 && p.lon_deg <= x1 && p.lat_deg >= y0 && p.lat_deg <= y1;
  }
  double edge_t(int e, const model::LonLatDeg& p) const {
    switch (e) {
      case 0:
        return (p.lon_deg - x0) / (x1 - x0);
      case 1:
        return (p.lat_deg - y0) / (y1 - y0);
      case 2:
        return (x1 - p.lon_deg) / (x1 - x0);
      default:
        return (y1 - p.lat_deg) / (y1 - y0);
    }
  }
  /// Liang-Barsky: the part [ta, tb] of a->b inside the box and the edges crossed there.
  bool clip(const model::LonLatDeg& a, const model::LonLatDeg& b, double& ta, double& tb, int& ea,
            int& eb) const {
    ta = 0.0;
    tb = 1.0;
    ea = eb = -1;
    const double dx = b.lon_deg - a.lon_deg, dy = b.lat_deg - a.lat_deg;
    const double pk[4] = {-dy, dx, dy, -dx};  // south, east, north, west
    const double qk[4] = {a.lat_deg - y0, x1 - a.lon_deg, y1 - a.lat_deg, a.lon_deg - x0};
    for (int e = 0; e < 4; ++e) {
      if (pk[e] == 0.0) {
        if (qk[e] < 0.0) return false;
        continue;
      }
      const double t = qk[e] / pk[e];
      if (pk[e] < 0.0) {
        if (t > ta) ta = t, ea = e;
      } else {
        if (t < tb) tb = t, eb = e;
      }
    }
    return ta < tb;
  }
  model::LonLatDeg on_edge(int e, const model::LonLatDeg& a, const model::LonLatDeg& b,
                           double t) const {
    model::LonLatDeg p{a.lon_deg + t * (b.lon_deg - a.lon_deg),
                       a.lat_deg + t * (b.lat_deg - a.lat_deg)};
    // Exactly on the edge line, so that box sides stay straight in lon/lat.
    if (e == 0) p.lat_deg = y0;
    if (e == 1) p.lon_deg = x1;
    if (e == 2) p.lat_deg = y1;
    if (e == 3) p.lon_deg = x0;
    p.lon_deg = std::clamp(p.lon_deg, x0, x1);
    p.lat_deg = std::clamp(p.lat_deg, y0, y1);
    return p;
  }
};

struct Clipped {
  std::vector<model::LonLatDeg> pts;  // vertex table: box corners first
  std::vector<CutRun> runs;
  std::vector<int> run_gid;
  std::vector<std::vector<int>> holes;  // closed rings inside the box
  std::vector<int> hole_gid;
  int inside_points = 0;
};

Clipped clip_chains(const std::vector<Chain>& chains, const Clipper& cl, bool reverse) {
  Clipped out;
  out.pts = {{cl.x0, cl.y0}, {cl.x1, cl.y0}, {cl.x1, cl.y1}, {cl.x0, cl.y1}};
  const auto add = [&](const model::LonLatDeg& p) {
    out.pts.push_back(p);
    return static_cast<int>(out.pts.size()) - 1;
  };
  for (const Chain& ch0 : chains) {
    std::vector<model::LonLatDeg> p = ch0.p;
    if (reverse) std::reverse(p.begin(), p.end());
    const std::size_t n = p.size();
    std::size_t first_out = n;
    for (std::size_t k = 0; k < n; ++k) {
      if (!cl.inside(p[k])) {
        first_out = k;
        break;
      }
      ++out.inside_points;
    }
    if (ch0.cycle && first_out == n) {  // a closed ring inside the box
      std::vector<int> ring;
      for (const auto& q : p) ring.push_back(add(q));
      out.holes.push_back(std::move(ring));
      out.hole_gid.push_back(ch0.gid);
      continue;
    }
    std::vector<model::LonLatDeg> line;
    if (ch0.cycle) {  // start and end at an outside vertex
      for (std::size_t k = 0; k <= n; ++k) line.push_back(p[(first_out + k) % n]);
    } else {
      line = p;
    }
    CutRun run;
    bool in = cl.inside(line.front());
    if (in) {
      throw std::runtime_error("GSHHG shoreline ends inside the box (bins not joined)");
    }
    for (std::size_t k = 0; k + 1 < line.size(); ++k) {
      const auto& a = line[k];
      const auto& b = line[k + 1];
      double ta, tb;
      int ea, eb;
      const bool b_in = cl.inside(b);
      if (in) {
        if (b_in) {
          run.points.push_back(add(b));
          ++out.inside_points;
          continue;
        }
        if (!cl.clip(a, b, ta, tb, ea, eb) || eb < 0) {
          // Numerically on the edge: leave through the nearest edge at a.
          eb = 0;
          tb = 0.0;
        }
        const auto q = cl.on_edge(eb, a, b, tb);
        run.points.push_back(add(q));
        run.exit_edge = eb;
        run.exit_t = cl.edge_t(eb, q);
        out.runs.push_back(std::move(run));
        out.run_gid.push_back(ch0.gid);
        run = CutRun{};
        in = false;
        continue;
      }
      if (!cl.clip(a, b, ta, tb, ea, eb)) continue;
      if (ea < 0) continue;  // cannot happen: a is outside
      const auto qa = cl.on_edge(ea, a, b, ta);
      run = CutRun{};
      run.entry_edge = ea;
      run.entry_t = cl.edge_t(ea, qa);
      run.points.push_back(add(qa));
      if (b_in) {
        run.points.push_back(add(b));
        ++out.inside_points;
        in = true;
      } else {  // passes through the box within one segment
        const auto qb = cl.on_edge(eb, a, b, tb);
        run.points.push_back(add(qb));
        run.exit_edge = eb;
        run.exit_t = cl.edge_t(eb, qb);
        out.runs.push_back(std::move(run));
        out.run_gid.push_back(ch0.gid);
        run = CutRun{};
      }
    }
  }
  return out;
}

/// A box reaching a pole has a north (south) edge of zero length there: every run of ring points
/// on it becomes one point at the pole, carrying the group of the side that leaves the run (the
/// meridian edge). Without this the edge 1e-7 deg from the pole gives sides of a few
/// millimetres whose coast elements invert to coincident vertices.
void collapse_poles(LonLatRing& ring, const GshhgBox& box) {
  const bool north = box.lat_max_deg > 90.0 - kPoleSnap_deg;
  const bool south = box.lat_min_deg < -90.0 + kPoleSnap_deg;
  if (!north && !south) return;
  const double y1 = box.lat_max_deg - kBoxInset_deg, y0 = box.lat_min_deg + kBoxInset_deg;
  const auto pole = [&](const model::LonLatDeg& p) {
    return (north && p.lat_deg >= y1) ? 1 : (south && p.lat_deg <= y0) ? -1 : 0;
  };
  const std::size_t n = ring.points.size();
  std::size_t start = 0;  // a point off the poles, so that no run wraps around the end
  while (start < n && pole(ring.points[start]) != 0) ++start;
  if (start == n) return;
  LonLatRing out;
  const double mid_lon = 0.5 * (box.lon_min_deg + box.lon_max_deg);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t k = (start + j) % n;
    const int p = pole(ring.points[k]);
    const bool same_run = p != 0 && !out.points.empty() && pole(out.points.back()) == p &&
                          out.points.back().lat_deg == 90.0 * p;
    if (same_run) {
      out.group.back() = ring.group[k];
      continue;
    }
    out.points.push_back(p != 0 ? model::LonLatDeg{mid_lon, 90.0 * p} : ring.points[k]);
    out.group.push_back(ring.group[k]);
  }
  ring = std::move(out);
}

}  // namespace

std::string gshhg_file(const std::string& dir, char res) {
  return (std::filesystem::path(dir) / ("binned_GSHHS_" + std::string(1, res) + ".nc")).string();
}

GshhgWater read_gshhg_water(const std::string& file, const GshhgBox& box,
                            double min_island_area_km2, double densify_deg) {
  Reader rd(file);
  const std::vector<Chain> chains = rd.chains(box, min_island_area_km2);
  const Clipper cl{box.lon_min_deg + kBoxInset_deg, box.lon_max_deg - kBoxInset_deg,
                   box.lat_min_deg + kBoxInset_deg, box.lat_max_deg - kBoxInset_deg};
  // Level-1 shorelines have land on their left; reversed, the water is on the left.
  Clipped c;
  try {
    c = clip_chains(chains, cl, true);
  } catch (const std::runtime_error& e) {
    throw InputError(file + ": " + box_text(box) + ": " + e.what());
  }
  GshhgWater out;
  out.file = file;
  out.shoreline_points = c.inside_points;
  const int box_poly[4] = {0, 1, 2, 3};
  std::vector<CutPiece> pieces;
  if (c.runs.empty()) {
    const double lon = 0.5 * (cl.x0 + cl.x1), lat = 0.5 * (cl.y0 + cl.y1);
    if (rd.in_water(lon, lat, min_island_area_km2)) {
      pieces.push_back({{0, 1, 2, 3}, {-1, -1, -1, -1}, {0, 1, 2, 3}});
    }
  } else {
    try {
      pieces = cut_convex(box_poly, c.runs).pieces;
    } catch (const std::runtime_error& e) {
      throw InputError(file + ": " + box_text(box) + ": shorelines do not close (" + e.what() +
                       "); allowed: an unmodified GSHHG file");
    }
  }
  if (pieces.empty()) {
    throw InputError(file + ": " + box_text(box) +
                     ": no water in the box (it lies on land); allowed: a box that contains "
                     "ocean");
  }
  for (const CutPiece& pc : pieces) {
    LonLatRing ring;
    const std::size_t n = pc.v.size();
    for (std::size_t k = 0; k < n; ++k) {
      const model::LonLatDeg a = c.pts[pc.v[k]];
      const model::LonLatDeg b = c.pts[pc.v[(k + 1) % n]];
      const int group = pc.run[k] >= 0 ? 100 + c.run_gid[pc.run[k]] : 1 + pc.edge[k];
      ring.points.push_back(a);
      ring.group.push_back(group);
      if (pc.run[k] < 0) {  // box side: a parallel or meridian, densified for the projection
        const double len =
            std::max(std::abs(b.lon_deg - a.lon_deg), std::abs(b.lat_deg - a.lat_deg));
        const int m = static_cast<int>(std::ceil(len / densify_deg));
        for (int i = 1; i < m; ++i) {
          const double t = static_cast<double>(i) / m;
          ring.points.push_back(
              {a.lon_deg + t * (b.lon_deg - a.lon_deg), a.lat_deg + t * (b.lat_deg - a.lat_deg)});
          ring.group.push_back(group);
        }
      }
    }
    collapse_poles(ring, box);
    out.rings.push_back(std::move(ring));
  }
  for (std::size_t h = 0; h < c.holes.size(); ++h) {
    LonLatRing ring;
    for (int id : c.holes[h]) {
      ring.points.push_back(c.pts[id]);
      ring.group.push_back(100 + c.hole_gid[h]);
    }
    out.rings.push_back(std::move(ring));
  }
  return out;
}

std::vector<std::vector<model::LonLatDeg>> read_gshhg_shoreline(const std::string& file,
                                                                const GshhgBox& box, int gshhs_id) {
  Reader rd(file);
  const std::vector<Chain> chains = rd.chains(box, 0.0, gshhs_id);
  const Clipper cl{box.lon_min_deg, box.lon_max_deg, box.lat_min_deg, box.lat_max_deg};
  Clipped c = clip_chains(chains, cl, false);
  std::vector<std::vector<model::LonLatDeg>> out;
  for (const CutRun& r : c.runs) {
    std::vector<model::LonLatDeg> line;
    for (int id : r.points) line.push_back(c.pts[id]);
    out.push_back(std::move(line));
  }
  for (const auto& h : c.holes) {
    std::vector<model::LonLatDeg> line;
    for (int id : h) line.push_back(c.pts[id]);
    line.push_back(line.front());
    out.push_back(std::move(line));
  }
  return out;
}

}  // namespace qusi::meshgen
