// qusi mesh SPEC.toml --out ELEMENTS.toml [--report DIR] [--seed N] [--max-elements N] [--quiet]:
// generate an element file from a mesh spec (Sect. 5; docs/meshgen.md), print its quality
// report and, with --report, write mesh-report.json, mesh-plot.json and a picture, mesh.png
// (scripts/plot_mesh.py, run with Debian's /usr/bin/python3). Progress lines (one per stage) go
// to stderr unless --quiet. Requests whose estimated size exceeds --max-elements or the memory
// available are refused (exit 2) before anything is generated.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "app/commands.hpp"
#include "app/exit_codes.hpp"
#include "core/model/element_file.hpp"
#include "core/model/errors.hpp"
#include "meshgen/mesh.hpp"
#include "meshgen/quality.hpp"
#include "meshgen/spec.hpp"

namespace qusi::app {
namespace {

struct MeshOptions {
  std::string spec;
  std::string out;
  std::string report;
  std::string plot_script = meshgen::plot_script_path();
  long long seed = -1;
  double max_elements = meshgen::kDefaultMaxElements;
  bool quiet = false;
};

std::string num(double v, const char* fmt = "%.4g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
  if (!f) throw InputError(p.string() + ": cannot write; allowed: a writable path");
}

int run_mesh(const MeshOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  meshgen::MeshSpec spec = meshgen::read_mesh_spec(opt.spec);
  if (opt.seed >= 0) spec.seed = static_cast<std::uint64_t>(opt.seed);
  const auto sec = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  meshgen::GenerateOptions gen;
  gen.max_elements = opt.max_elements;
  gen.max_memory_bytes = meshgen::available_memory_bytes();
  const auto progress = [&](const std::string& line) {
    if (!opt.quiet) {
      std::cerr << "qusi mesh: " << num(sec(t0, std::chrono::steady_clock::now()), "%6.1f")
                << " s  " << line << std::endl;
    }
  };
  gen.progress = progress;
  const meshgen::MeshResult m = meshgen::generate_mesh(spec, gen);
  const auto t1 = std::chrono::steady_clock::now();
  progress("check: overlaps, coverage, bonds on the sphere, time step");
  const meshgen::QualityReport q = meshgen::assess(m, spec.radius_m);
  const auto t2 = std::chrono::steady_clock::now();
  // The [quality] target: a mesh that misses it is reported but not written.
  const bool dt_ok = !(q.dt_ratio.min < spec.min_dt_ratio);
  if (dt_ok) {
    progress("write: " + opt.out);
    model::write_element_file(opt.out, m.file);
  }
  const auto t3 = std::chrono::steady_clock::now();

  std::cout << "spec                " << opt.spec << " (seed " << spec.seed << ")\n"
            << "projection          " << m.projection << "\n";
  if (!m.domain_note.empty()) std::cout << "domain              " << m.domain_note << "\n";
  for (const meshgen::ShorelineRepair& r : m.repairs) {
    std::cout << "repaired            GSHHS polygon " << r.group - meshgen::kShorelineGroupBase
              << " crosses itself at [" << num(r.at.lon_deg, "%.4f") << ", "
              << num(r.at.lat_deg, "%.4f")
              << "] deg: " << (r.twisted ? "twisted loop" : "smaller loop") << " of "
              << r.removed_points << " points cut out, its " << num(r.removed_area_km2)
              << " km2 now " << (r.now_water ? "water" : "land")
              << " (the GSHHG data self-crosses)\n";
  }
  std::cout << "spacing             " << num(m.min_spacing_m * 1e-3) << " to "
            << num(m.max_spacing_m * 1e-3) << " km\n"
            << "elements            " << q.ice + q.coast << " (ice " << q.ice << ", coast "
            << q.coast << "; estimated " << num(m.estimate.ice_elements, "%.0f") << " ice)\n"
            << "ice area            min " << num(q.ice_area_km2.min) << ", median "
            << num(q.ice_area_km2.median) << ", max " << num(q.ice_area_km2.max) << " km2\n"
            << "aspect ratio        median " << num(q.ice_aspect.median) << ", p95 "
            << num(q.ice_aspect.p95) << ", max " << num(q.ice_aspect.max)
            << " (diameter / width; regular hexagon 1.155)\n"
            << "smallest angle      " << num(q.smallest_angle_deg) << " deg (ice), "
            << (q.coast > 0 ? num(q.smallest_coast_angle_deg) + " deg (coast)"
                            : std::string("no coast elements"))
            << "\n"
            << "coverage            region " << num(q.region_area_m2 * 1e-6, "%.8g") << " km2, ice "
            << num(q.ice_area_m2 * 1e-6, "%.8g") << " km2, relative error "
            << num(q.coverage_error, "%.3g") << "\n"
            << "overlaps            " << q.overlaps << "\n"
            << "coast depth         min " << num(q.coast_depth.min, "%.3f") << ", p05 "
            << num(q.coast_depth.p05, "%.3f") << ", median " << num(q.coast_depth.median, "%.3f")
            << " x the local spacing; " << q.shallow_coast << " of " << m.coast.size()
            << " shallower than " << num(meshgen::kMinCoastDepthFraction) << " ("
            << q.shallow_land_limited << " reach ice beyond the land, " << q.shallow_shape_limited
            << " meet walls from its other sides, "
            << q.shallow_coast - q.shallow_land_limited - q.shallow_shape_limited << " other)\n"
            << "time step           limit " << num(q.dt_limit_s) << " s (1/omega_max, as qusi run; "
            << "regular hexagons at that element's spacing " << num(q.limit_element_dt_s) << " s)\n"
            << "dt ratio            min " << num(q.dt_ratio.min, "%.3f") << ", p05 "
            << num(q.dt_ratio.p05, "%.3f") << ", median " << num(q.dt_ratio.median, "%.3f")
            << " (element limit / regular hexagons at its spacing; target >= "
            << num(spec.min_dt_ratio, "%.3g") << ")\n"
            << "bonds               " << q.bonds << " found (" << q.shared_sides
            << " shared sides expected, " << q.ice_coast_bonds << " ice-coast), "
            << q.bond_violations << " violations\n"
            << "islands             " << m.islands.kept << " kept as coast";
  if (m.islands.kept > 0) {
    std::cout << " (smallest " << num(m.islands.smallest_kept_area_m2 * 1e-6) << " km2";
    if (m.islands.smallest_spacing_m > 0.0) {
      std::cout << ", refined to " << num(m.islands.smallest_spacing_m * 1e-3) << " km";
    }
    std::cout << ")";
  }
  std::cout << ", " << m.islands.dropped
            << " below min_island_area_km2 = " << num(spec.min_island_area_km2) << " left out ("
            << num(m.islands.dropped_area_m2 * 1e-6) << " km2)";
  if (m.islands.lost > 0) std::cout << ", " << m.islands.lost << " LOST under ice (a bug)";
  std::cout << "\n";
  if (m.landfast.polygons > 0) {
    std::cout << "landfast ice        " << m.landfast.polygons << " polygon(s), "
              << num(m.landfast.removed_area_m2 * 1e-6) << " km2 of water removed, "
              << m.landfast.sides << " outline sides along the edge\n";
  }
  if (m.coast_refinement_sides > 0) {
    std::cout << "coast refinement    " << num(spec.coast_refine.spacing_m * 1e-3)
              << " km at the coast, growth " << num(spec.coast_refine.growth) << " ("
              << m.coast_refinement_sides << " outline sides)\n";
  }
  std::cout << "clean-up            " << m.tess.split_pieces << " convex parts; " << m.tess.merges
            << " merges, " << m.tess.reshapes << " re-splits, " << m.tess.relocations
            << " vertex moves, " << m.tess.collapses << " side collapses; " << q.landfast
            << " made landfast (" << num(q.landfast_area_m2 * 1e-6) << " km2), "
            << m.tess.dropped_open << " left out on open sides ("
            << num(q.dropped_open_area_m2 * 1e-6) << " km2); " << m.tess.unmerged << " still bad; "
            << m.tess.dropped_rings << " rings smaller than an element dropped, "
            << m.coast_stats.dropped << " coast sides without an element ("
            << m.coast_stats.backed_by_landfast
            << " more backed by an immovable element across land too thin for one, "
            << m.coast_stats.landfast_walls << " ice elements made landfast to wall one)\n"
            << "time                " << num(sec(t0, t1), "%.2f") << " s generate, "
            << num(sec(t1, t2), "%.2f") << " s check, " << num(sec(t2, t3), "%.2f") << " s write\n";
  if (dt_ok) std::cout << "wrote               " << opt.out << "\n";
  if (!opt.report.empty()) {
    const std::filesystem::path dir(opt.report);
    std::filesystem::create_directories(dir);
    write_text(dir / "mesh-report.json", meshgen::report_json(m, q, opt.spec));
    write_text(dir / "mesh-plot.json", meshgen::plot_json(m));
    const std::string cmd = "/usr/bin/python3 '" + opt.plot_script + "' '" +
                            (dir / "mesh-plot.json").string() + "' '" +
                            (dir / "mesh.png").string() + "'";
    if (std::system(cmd.c_str()) != 0) {
      std::cerr << "qusi: warning: the plot script failed (" << cmd << ")\n";
    } else {
      std::cout << "report              " << (dir / "mesh-report.json").string() << ", "
                << (dir / "mesh.png").string() << "\n";
    }
  }
  if (!dt_ok) {
    const meshgen::LonLatDeg& at = q.worst_dt_at;
    throw InputError(opt.spec + ": [quality] min_dt_ratio = " + num(spec.min_dt_ratio, "%.3g") +
                     " cannot be met: element " + std::to_string(q.worst_dt_element) +
                     " (a vertex at lon " + num(at.lon_deg, "%.4f") + ", lat " +
                     num(at.lat_deg, "%.4f") + ", spacing " +
                     num(q.worst_dt_spacing_m * 1e-3, "%.3g") + " km) reaches " +
                     num(q.dt_ratio.min, "%.3f") + " after the clean-up; " + opt.out +
                     " was not written. Allowed: a lower min_dt_ratio (>= 0), or a spec whose "
                     "domain has no features narrower than the spacing there (finer spacing "
                     "or simplify_fraction)");
  }
  return (q.overlaps == 0 && q.coverage_error < 1e-9 && m.islands.lost == 0) ? kOk : kChecksFailed;
}

}  // namespace

void register_mesh(CLI::App& app, Commands& commands) {
  auto opt = std::make_shared<MeshOptions>();
  CLI::App* sub = app.add_subcommand(
      "mesh",
      "Generate an element file from a mesh spec (Sect. 5; docs/meshgen.md) and report its "
      "quality; exit code 4 if elements overlap or do not cover the region");
  sub->add_option("SPEC", opt->spec, "Mesh spec (TOML)")->required();
  sub->add_option("--out", opt->out, "Element file to write (TOML)")->required();
  sub->add_option("--report", opt->report,
                  "Directory for mesh-report.json, mesh-plot.json and mesh.png");
  sub->add_option("--seed", opt->seed, "Random seed (overrides [elements] seed), >= 0")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--max-elements", opt->max_elements,
                  "Refuse requests whose estimated ice element count exceeds this "
                  "(docs/meshgen.md \"Size limits\")")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_flag("--quiet", opt->quiet, "No progress lines on stderr");
  sub->add_option("--plot-script", opt->plot_script, "Plot script")->capture_default_str();
  sub->footer(kExitCodeHelp);
  sub->callback([&commands, opt] { commands.action = [opt] { return run_mesh(*opt); }; });
}

}  // namespace qusi::app
