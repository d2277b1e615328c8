#include "cases/arch_diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string_view>

#include "core/geom/sphere.hpp"
#include "core/model/errors.hpp"
#include "core/model/h5.hpp"

namespace qusi::cases {

namespace {

namespace h5 = model::h5;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Vec3 unit_of(const std::array<double, 2>& lonlat_deg) {
  return geom::unit_from_lonlat({lonlat_deg[0] * kDeg, lonlat_deg[1] * kDeg});
}

}  // namespace

StraitFrame make_strait_frame(const ArchDiagnosticsConfig& config, double radius_m,
                              const std::string& where) {
  StraitFrame f;
  f.radius_m = radius_m;
  f.a = unit_of(config.section_lonlat_deg[0]);
  f.b = unit_of(config.section_lonlat_deg[1]);
  const Vec3 n = f.a.cross(f.b);
  // Ends closer than about 6 m (1e-6 rad) or antipodal have no well-defined great circle.
  if (n.norm() < 1e-6) {
    throw InputError(where +
                     ": [diagnostics.arch]: key 'section_lonlat_deg': the two ends coincide or are "
                     "antipodal; allowed: two distinct, non-antipodal points");
  }
  f.normal = n.normalized();
  f.section_length_m = geom::great_circle_distance(f.a, f.b, radius_m);
  const Vec3 d = unit_of(config.downstream_lonlat_deg);
  const double side = f.normal.dot(d);
  if (std::abs(side) < 1e-9) {
    throw InputError(where +
                     ": [diagnostics.arch]: key 'downstream_lonlat_deg': the point lies on the "
                     "section's great circle; allowed: a point on the downstream side of it");
  }
  f.upstream = side > 0 ? -1.0 : 1.0;
  f.origin = config.axis_origin_given ? unit_of(config.axis_origin_lonlat_deg)
                                      : Vec3((f.a + f.b).normalized());
  // The axis: the tangent at O towards the downstream point (its component normal to O).
  const Vec3 t = d - d.dot(f.origin) * f.origin;
  if (t.norm() < 1e-9) {
    throw InputError(where +
                     ": [diagnostics.arch]: key 'downstream_lonlat_deg': the point is the "
                     "axis origin (or antipodal to it); allowed: a point away from it");
  }
  f.along = t.normalized();
  f.across = f.origin.cross(f.along);
  return f;
}

Vec2 strait_coordinates(const StraitFrame& f, const Vec3& p) noexcept {
  const double c = p.dot(f.origin);
  if (c <= 0.0) return {kNaN, kNaN};
  const Vec3 g = p / c;  // gnomonic image on the tangent plane at O (unit distance = R)
  return {f.radius_m * g.dot(f.along), f.radius_m * g.dot(f.across)};
}

int section_crossing(const StraitFrame& f, const Vec3& p0, const Vec3& p1) noexcept {
  const double h0 = f.normal.dot(p0);
  const double h1 = f.normal.dot(p1);
  const bool up0 = h0 * f.upstream > 0.0;
  const bool up1 = h1 * f.upstream > 0.0;
  if (up0 == up1) return 0;
  // Where the chord p0 → p1 meets the section's plane, pushed back to the sphere; it lies on
  // the short arc a → b when it is on the same side of the planes through O and a, b as the
  // arc's interior: (a × x)·n ≥ 0 and (x × b)·n ≥ 0.
  const double t = h0 / (h0 - h1);
  const Vec3 x = (p0 + t * (p1 - p0)).normalized();
  if (f.a.cross(x).dot(f.normal) < 0.0 || x.cross(f.b).dot(f.normal) < 0.0) return 0;
  return up0 ? 1 : -1;
}

ArchFormation detect_arch(std::span<const double> t_s, std::span<const double> cumulative_m2,
                          double threshold_m2_s, double window_s, double min_duration_s,
                          bool pack_at_end) {
  ArchFormation out;
  const std::size_t n = t_s.size();
  out.window_flux_m2_s.assign(n, kNaN);
  if (n == 0) return out;
  // C at any time, linear between samples.
  const auto area_at = [&](double t) {
    const auto it = std::upper_bound(t_s.begin(), t_s.end(), t);
    if (it == t_s.begin()) return cumulative_m2[0];
    if (it == t_s.end()) return cumulative_m2[n - 1];
    const std::size_t k = static_cast<std::size_t>(it - t_s.begin());
    const double w = (t - t_s[k - 1]) / (t_s[k] - t_s[k - 1]);
    return cumulative_m2[k - 1] + w * (cumulative_m2[k] - cumulative_m2[k - 1]);
  };
  double last_high = kNaN;
  for (std::size_t k = 0; k < n; ++k) {
    if (t_s[k] < t_s[0] + window_s) continue;
    const double fw = (cumulative_m2[k] - area_at(t_s[k] - window_s)) / window_s;
    out.window_flux_m2_s[k] = fw;
    if (fw >= threshold_m2_s) last_high = t_s[k];
  }
  if (std::isnan(last_high) || !pack_at_end) return out;
  if (t_s[n - 1] - last_high < min_duration_s) return out;
  out.formed = true;
  out.time_s = last_high;
  return out;
}

std::vector<double> arch_edge_profile(std::span<const EdgeSample> ice, double half_width_m,
                                      double upstream_extent_m, double stationary_speed_m_s,
                                      int bins) {
  std::vector<std::vector<const EdgeSample*>> column(static_cast<std::size_t>(bins));
  const double width = 2.0 * half_width_m / bins;
  for (const EdgeSample& e : ice) {
    const double s = e.sw_m.x();
    const double w = e.sw_m.y();
    if (!std::isfinite(s) || !std::isfinite(w) || s < -upstream_extent_m) continue;
    if (w < -half_width_m || w >= half_width_m) continue;
    const auto k = std::min(static_cast<std::size_t>((w + half_width_m) / width),
                            static_cast<std::size_t>(bins - 1));
    column[k].push_back(&e);
  }
  std::vector<double> edge(static_cast<std::size_t>(bins), kNaN);
  for (std::size_t k = 0; k < column.size(); ++k) {
    auto& c = column[k];
    // Ties in s (never exact for real elements) break by w, so the walk is deterministic.
    std::sort(c.begin(), c.end(), [](const EdgeSample* p, const EdgeSample* q) {
      return p->sw_m.x() != q->sw_m.x() ? p->sw_m.x() < q->sw_m.x() : p->sw_m.y() < q->sw_m.y();
    });
    for (const EdgeSample* e : c) {
      if (e->speed_m_s >= stationary_speed_m_s) break;
      edge[k] = e->sw_m.x();
    }
  }
  return edge;
}

double arch_position(std::span<const double> edge_m) {
  std::vector<double> v;
  for (double e : edge_m) {
    if (std::isfinite(e)) v.push_back(e);
  }
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

std::vector<std::pair<std::string, double>> ArchSummary::scalars() const {
  return {
      {"arch_formed", formed ? 1.0 : 0.0},
      {"arch_formation_time_s", formation_time_s},
      {"arch_position_m", position_m},
      {"total_area_m2", total_area_m2},
      {"mean_area_flux_m2_s", mean_flux_m2_s},
      {"max_stress_Pa", max_stress_Pa},
      {"failed_bond_fraction", failed_bond_fraction},
  };
}

namespace {

// What the analysis reads of one frame.
struct FrameData {
  std::vector<Vec3> centroid;  ///< unit vectors
  std::vector<double> speed_m_s;
};

FrameData read_frame(const h5::Dataset& lonlat, const h5::Dataset& velocity, std::size_t k) {
  const auto ll = lonlat.read_rows<double>(k, k + 1).values;
  const auto v = velocity.read_rows<double>(k, k + 1).values;
  FrameData f;
  const std::size_t n = ll.size() / 2;
  f.centroid.resize(n);
  f.speed_m_s.resize(n);
  for (std::size_t e = 0; e < n; ++e) {
    f.centroid[e] = geom::unit_from_lonlat({ll[2 * e] * kDeg, ll[2 * e + 1] * kDeg});
    f.speed_m_s[e] = std::hypot(v[2 * e], v[2 * e + 1]);
  }
  return f;
}

// Live bonds of each element in frame k: count and summed durability.
void bonds_per_element(const h5::File& file, std::size_t k, std::size_t n,
                       std::vector<double>& count, std::vector<double>& durability) {
  count.assign(n, 0.0);
  durability.assign(n, 0.0);
  const auto start = file.open_dataset("restart/bond_start").read_rows<std::int64_t>(k, k + 1);
  const auto rows = file.open_dataset("restart/bond_count").read_rows<std::int64_t>(k, k + 1);
  const auto b = static_cast<std::size_t>(start.values[0]);
  const auto m = static_cast<std::size_t>(rows.values[0]);
  if (m == 0) return;
  const auto pairs = file.open_dataset("restart/bonds").read_rows<std::int64_t>(b, b + m).values;
  const auto dur = file.open_dataset("restart/bond_durability").read_rows<double>(b, b + m).values;
  const std::size_t cols = pairs.size() / m;
  for (std::size_t r = 0; r < m; ++r) {
    for (std::size_t side = 0; side < 2; ++side) {
      const auto e = static_cast<std::size_t>(pairs[r * cols + side]);
      if (e < n) {
        count[e] += 1.0;
        durability[e] += dur[r];
      }
    }
  }
}

void describe(h5::Dataset ds, const char* units, const char* long_name) {
  if (units != nullptr) ds.write_attribute("units", units);
  ds.write_attribute("long_name", long_name);
}

}  // namespace

ArchSummary analyse_arch_run(const std::filesystem::path& run_file,
                             const ArchDiagnosticsConfig& config, double radius_m,
                             const std::string& where) {
  const StraitFrame sf = make_strait_frame(config, radius_m, where);
  const double half_width =
      config.corridor_half_width_m > 0 ? config.corridor_half_width_m : 0.5 * sf.section_length_m;

  std::vector<double> t_s, flux, cumulative, position, edges, mean_stress, max_stress;
  std::vector<double> failed_fraction, mean_durability;
  std::string time_units = "s";
  double last_failed_fraction = 0.0;
  std::size_t n = 0;
  std::size_t frames = 0;
  {
    const h5::File file = h5::File::open_read_only(run_file);
    frames = file.open_dataset("frames/complete").rows();
    const auto kind = file.read<std::uint8_t>("elements/kind").values;
    const auto motion = file.read<std::uint8_t>("elements/motion").values;
    const auto area = file.read<double>("elements/area_m2").values;
    n = kind.size();
    const h5::Dataset time = file.open_dataset("frames/time");
    if (time.has_attribute("units")) time_units = time.read_attribute<std::string>("units");
    if (frames > 0) t_s = file.open_dataset("frames/t_s").read_rows<double>(0, frames).values;
    const h5::Dataset lonlat = file.open_dataset("frames/lonlat_deg");
    const h5::Dataset velocity = file.open_dataset("frames/velocity_en_m_s");
    const bool has_contacts = file.exists("contacts/frame_start");
    const std::size_t contact_frames =
        has_contacts ? std::min(frames, file.open_dataset("contacts/frame_start").rows()) : 0;
    // Opened once: the loop below reads one frame's rows of each.
    h5::Dataset contact_start, contact_count, contact_sigma;
    if (contact_frames > 0) {
      contact_start = file.open_dataset("contacts/frame_start");
      contact_count = file.open_dataset("contacts/contact_count");
      contact_sigma = file.open_dataset("contacts/sigma_n_Pa");
    }
    const bool has_bonds = file.exists("restart/bond_start");
    const std::size_t bond_frames =
        has_bonds ? std::min(frames, file.open_dataset("restart/bond_start").rows()) : 0;

    // The pack: free ice elements (coast and control elements and prescribed ice are boundary).
    std::vector<std::size_t> ice;
    for (std::size_t e = 0; e < n; ++e) {
      if (kind[e] == 0 && motion[e] == 0) ice.push_back(e);
    }
    std::vector<double> bonds0, dur0, bonds_k, dur_k;
    if (bond_frames > 0) bonds_per_element(file, 0, n, bonds0, dur0);
    double bonds0_total = 0.0;
    for (double b : bonds0) bonds0_total += b;

    FrameData previous;
    double crossed = 0.0;
    for (std::size_t k = 0; k < frames; ++k) {
      FrameData now = read_frame(lonlat, velocity, k);
      double interval = 0.0;
      if (k > 0) {
        for (std::size_t e : ice) {
          interval += area[e] * section_crossing(sf, previous.centroid[e], now.centroid[e]);
        }
      }
      crossed += interval;
      cumulative.push_back(crossed);
      flux.push_back(k > 0 ? interval / (t_s[k] - t_s[k - 1]) : kNaN);

      std::vector<EdgeSample> samples;
      samples.reserve(ice.size());
      for (std::size_t e : ice) {
        samples.push_back({strait_coordinates(sf, now.centroid[e]), now.speed_m_s[e]});
      }
      const std::vector<double> edge = arch_edge_profile(
          samples, half_width, config.upstream_extent_m, config.stationary_speed_m_s, config.bins);
      edges.insert(edges.end(), edge.begin(), edge.end());
      position.push_back(arch_position(edge));

      double sum = 0.0, top = kNaN;
      std::size_t count = 0;
      if (k < contact_frames) {
        const auto s0 = contact_start.read_rows<std::int64_t>(k, k + 1);
        const auto c0 = contact_count.read_rows<std::int64_t>(k, k + 1);
        const auto b = static_cast<std::size_t>(s0.values[0]);
        count = static_cast<std::size_t>(c0.values[0]);
        if (count > 0) {
          const auto sigma = contact_sigma.read_rows<double>(b, b + count).values;
          top = -std::numeric_limits<double>::infinity();
          for (double s : sigma) {
            sum += s;
            top = std::max(top, s);
          }
        }
      }
      mean_stress.push_back(count > 0 ? sum / static_cast<double>(count) : kNaN);
      max_stress.push_back(top);

      if (k < bond_frames) {
        bonds_per_element(file, k, n, bonds_k, dur_k);
        for (std::size_t e = 0; e < n; ++e) {
          failed_fraction.push_back(bonds0[e] > 0 ? 1.0 - bonds_k[e] / bonds0[e] : kNaN);
          mean_durability.push_back(bonds0[e] > 0 ? dur_k[e] / bonds0[e] : kNaN);
        }
        if (bonds0_total > 0) {
          double live = 0.0;
          for (double b : bonds_k) live += b;
          last_failed_fraction = 1.0 - live / bonds0_total;
        }
      } else {
        failed_fraction.insert(failed_fraction.end(), n, kNaN);
        mean_durability.insert(mean_durability.end(), n, kNaN);
      }
      previous = std::move(now);
    }
  }

  ArchSummary out;
  out.frames = static_cast<std::int64_t>(frames);
  const bool pack_at_end = !position.empty() && std::isfinite(position.back());
  const ArchFormation formation = detect_arch(t_s, cumulative, config.flux_threshold_m2_s,
                                              config.window_s, config.min_duration_s, pack_at_end);
  out.formed = formation.formed;
  out.formation_time_s = formation.time_s;
  out.position_m = position.empty() ? kNaN : position.back();
  out.total_area_m2 = cumulative.empty() ? 0.0 : cumulative.back();
  out.mean_flux_m2_s = t_s.size() > 1 ? out.total_area_m2 / (t_s.back() - t_s.front()) : 0.0;
  for (double s : max_stress) {
    if (std::isfinite(s)) out.max_stress_Pa = std::max(out.max_stress_Pa, s);
  }
  out.failed_bond_fraction = last_failed_fraction;

  // Written in one open; a group left from an earlier analysis is replaced.
  h5::File file = h5::File::open_read_write(run_file);
  if (file.exists("diagnostics/arch")) file.remove("diagnostics/arch");
  h5::Group g = file.require_group("diagnostics/arch");
  const std::size_t nt = t_s.size();
  const auto bins = static_cast<std::size_t>(config.bins);
  h5::Dataset time = g.write_dataset("time", std::span<const double>(t_s), {nt});
  describe(time, time_units.c_str(), "time");
  time.write_attribute("standard_name", "time");
  time.make_coordinate();
  std::vector<double> across(bins);
  for (std::size_t k = 0; k < bins; ++k) {
    across[k] =
        -half_width + (static_cast<double>(k) + 0.5) * 2.0 * half_width / static_cast<double>(bins);
  }
  h5::Dataset across_ds = g.write_dataset("across_m", std::span<const double>(across), {bins});
  describe(across_ds, "m", "distance across the strait axis of each edge bin's centre");
  across_ds.make_coordinate();
  h5::Dataset element = g.create_dimension("element", n, false);
  const auto series = [&](const char* name, const std::vector<double>& v, const char* units,
                          const char* long_name) {
    h5::Dataset d = g.write_dataset(name, std::span<const double>(v), {nt});
    describe(d, units, long_name);
    d.attach_dimension(0, time);
  };
  series("area_flux_m2_s", flux, "m2 s-1",
         "ice area flux through the section, downstream positive, over the interval ending at "
         "the frame");
  series("window_flux_m2_s", formation.window_flux_m2_s, "m2 s-1",
         "ice area flux averaged over the formation test's window");
  series("cumulative_area_m2", cumulative, "m2", "net ice area crossed downstream since t0");
  series("arch_position_m", position, "m",
         "downstream edge of the stationary pack along the axis from the section (median of the "
         "bins)");
  series("mean_stress_Pa", mean_stress, "Pa",
         "mean contact normal stress of the frame, compressive positive");
  series("max_stress_Pa", max_stress, "Pa",
         "largest contact normal stress of the frame, compressive positive");
  h5::Dataset edge = g.write_dataset("arch_edge_m", std::span<const double>(edges), {nt, bins});
  describe(edge, "m", "downstream edge of the stationary pack along the axis, per bin across it");
  edge.attach_dimension(0, time);
  edge.attach_dimension(1, across_ds);
  const auto map = [&](const char* name, const std::vector<double>& v, const char* long_name) {
    h5::Dataset d = g.write_dataset(name, std::span<const double>(v), {nt, n});
    describe(d, "1", long_name);
    d.attach_dimension(0, time);
    d.attach_dimension(1, element);
  };
  map("failed_bond_fraction", failed_fraction,
      "fraction of the element's initial bonds that have failed (NaN: none at t0)");
  map("mean_bond_durability", mean_durability,
      "mean durability D_b over the element's initial bonds, a failed bond counting 0");
  g.write_attribute("arch_formed", out.formed ? 1 : 0);
  g.write_attribute("arch_formation_time_s", out.formation_time_s);
  g.write_attribute("arch_position_m", out.position_m);
  g.write_attribute("total_area_m2", out.total_area_m2);
  g.write_attribute("mean_area_flux_m2_s", out.mean_flux_m2_s);
  g.write_attribute("max_stress_Pa", out.max_stress_Pa);
  g.write_attribute("failed_bond_fraction", out.failed_bond_fraction);
  const std::array<double, 4> section{
      config.section_lonlat_deg[0][0], config.section_lonlat_deg[0][1],
      config.section_lonlat_deg[1][0], config.section_lonlat_deg[1][1]};
  g.write_attribute("section_lonlat_deg", std::span<const double>(section));
  g.write_attribute("downstream_lonlat_deg", std::span<const double>(config.downstream_lonlat_deg));
  g.write_attribute("flux_threshold_m2_s", config.flux_threshold_m2_s);
  g.write_attribute("window_s", config.window_s);
  g.write_attribute("min_duration_s", config.min_duration_s);
  g.write_attribute("stationary_speed_m_s", config.stationary_speed_m_s);
  g.write_attribute("corridor_half_width_m", half_width);
  g.write_attribute("upstream_extent_m", config.upstream_extent_m);
  g.write_attribute("section_length_m", sf.section_length_m);
  const geom::LonLat o = geom::lonlat_from_unit(sf.origin);
  const std::array<double, 2> origin{o.lon_rad / kDeg, o.lat_rad / kDeg};
  g.write_attribute("axis_origin_lonlat_deg", std::span<const double>(origin));
  g.write_attribute("comment", "docs/arch-diagnostics.md");
  file.close();
  return out;
}

}  // namespace qusi::cases
