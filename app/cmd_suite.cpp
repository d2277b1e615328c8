// qusi suite [--out DIR] [--fast] [--no-report] [--bless] [--baseline FILE]: the main job
// (docs/suite.md). Runs the idealised cases of Part II (HDF5 and probe series per case in
// DIR/runs/), the analytic verification cases and the convergence and energy audits, writes
// DIR/summary.json (every check, the named metrics, provenance) and then the report
// (reports/make_report.py: DIR/report.md, DIR/index.html, PNG plots). Exit code 4 when a check
// fails. --bless writes the metrics to the baseline (reports/baseline/summary.json) when every
// check passes.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/commands.hpp"
#include "app/dense_pack_run.hpp"
#include "app/exit_codes.hpp"
#include "app/runner.hpp"
#include "cases/case_config.hpp"
#include "core/model/element_file.hpp"
#include "core/model/errors.hpp"
#include "core/model/version.hpp"
#include "meshgen/mesh.hpp"
#include "meshgen/spec.hpp"
#include "reports/regression.hpp"
#include "verification/analytic_cases.hpp"
#include "verification/audits.hpp"
#include "verification/idealised_cases.hpp"

namespace qusi::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The fast tier (CI): the audits in --quick mode with one stepper of each family that the
// analytic cases exercise; the idealised and analytic cases run in full in both tiers (they take
// seconds).
// odeint-dopri5 brings the adaptive tolerance sweep, ab2 the blow-ups its declared stability
// predicts.
const std::vector<std::string> kFastConvergence = {"text-euler",   "symplectic-euler", "ab2",
                                                   "lie-rk4",      "lie-verlet",       "odeint-rk4",
                                                   "odeint-dopri5"};
const std::vector<std::string> kFastEnergy = {"text-euler", "lie-rk4", "lie-verlet", "ab2"};

json number(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

json check_json(const verification::Check& c) {
  return {{"name", c.name},
          {"value", number(c.value)},
          {"limit", number(c.limit)},
          {"pass", c.pass},
          {"reason", c.reason}};
}

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file);
  if (!out) throw InputError(file.string() + ": cannot write");
  out << text;
  if (!out) throw InputError(file.string() + ": write failed");
}

void write_csv(const fs::path& file, const verification::Series& s) {
  std::ostringstream o;
  o << std::setprecision(17);
  for (std::size_t k = 0; k < s.columns.size(); ++k) o << (k ? "," : "") << s.columns[k];
  o << "\n";
  for (const auto& row : s.rows) {
    for (std::size_t k = 0; k < row.size(); ++k) o << (k ? "," : "") << row[k];
    o << "\n";
  }
  write_text(file, o.str());
}

json parameters_json(const cases::CaseConfig& c) {
  json p = json::array();
  for (const auto& [k, v] : c.effective_parameters()) p.push_back({k, v});
  return p;
}

struct Tally {
  int checks = 0, failed = 0;
  void add(const std::vector<verification::Check>& cs) {
    for (const auto& c : cs) {
      ++checks;
      failed += !c.pass;
    }
  }
};

class Progress {
 public:
  explicit Progress(int total) : total_(total) {}
  void line(const std::string& kind, const std::string& name, bool pass, const std::string& what,
            double wall_s) {
    std::printf("[%2d/%2d] %-9s %-40s %-4s %-22s %7.2f s\n", ++n_, total_, kind.c_str(),
                name.c_str(), pass ? "pass" : "FAIL", what.c_str(), wall_s);
    std::fflush(stdout);
  }

 private:
  int n_ = 0, total_;
};

int failed_of(const std::vector<verification::Check>& cs) {
  return static_cast<int>(
      std::count_if(cs.begin(), cs.end(), [](const auto& k) { return !k.pass; }));
}

std::string count(int failed, int total, const char* what) {
  return std::to_string(total - failed) + "/" + std::to_string(total) + " " + what;
}

using AddMetric = std::function<void(const std::string&, double, double, const std::string&)>;

// The Bering Strait ice arch (cases/bering-arch.toml) on its mesh, generated here with the
// spec's seed: the full tier runs the case's four days, the fast tier its first 6 h with the
// formation test shortened to match. Checks of what the case is for (ice flows, the pack jams
// upstream of the narrows, bonds fail, the budget closes to a stated limit) and, in the fast
// tier, metrics for the regression baseline.
json run_arch_case(const fs::path& dir, bool fast, const AddMetric& add_metric, Tally& tally) {
  const auto t_row = std::chrono::steady_clock::now();
  const fs::path cases_dir = fs::path(QUSI_REPORTS_DIR).parent_path() / "cases";
  const std::string name = fast ? "bering-arch-6h" : "bering-arch";
  json entry = {{"name", name},
                {"kind", "arch"},
                {"case", "bering-arch"},
                {"summary", fast ? "the Bering Strait arch case, its first 6 h (fast tier)"
                                 : "the Bering Strait arch case, four days (full tier)"},
                {"failure", ""},
                {"result", ""}};
  std::vector<verification::Check> checks;
  try {
    const fs::path mesh = dir / "runs" / "bering-arch-elements.toml";
    const meshgen::MeshSpec spec = meshgen::read_mesh_spec(cases_dir / "mesh/bering-arch.toml");
    model::write_element_file(mesh, meshgen::generate_mesh(spec).file);
    std::vector<cases::CaseOverride> ov{
        {"elements.file", "\"" + mesh.generic_string() + "\"", {}, "qusi suite"}};
    if (fast) {
      for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
               {"time.t_end_s", "21600.0"},
               {"output.interval_s", "900.0"},
               {"diagnostics.arch.window_s", "3600.0"},
               {"diagnostics.arch.min_duration_s", "3600.0"}}) {
        ov.push_back({k, v, {}, "qusi suite"});
      }
    }
    const cases::CaseConfig config = cases::read_case_file(cases_dir / "bering-arch.toml", ov);
    RunOptions o;
    o.output = dir / "runs" / (name + ".h5");
    o.overwrite = true;
    const RunSummary r = run_case(config, o);
    std::map<std::string, double> d(r.diagnostics.begin(), r.diagnostics.end());
    entry["h5"] = "runs/" + name + ".h5";
    entry["steps"] = r.steps;
    entry["t_end_s"] = r.t_end_s;
    json dj = json::object();
    for (const auto& [k, v] : r.diagnostics) dj[k] = number(v);
    entry["diagnostics"] = dj;
    entry["residual_fraction"] = number(r.residual_fraction);
    entry["warnings"] = r.warnings;
    const auto check = [&](std::string what, double value, double limit, bool pass,
                           std::string why) {
      checks.push_back({std::move(what), value, limit, pass, std::move(why)});
    };
    check("ice flows through the narrows (net area, m2)", d["total_area_m2"], 0.0,
          d["total_area_m2"] > 0.0,
          "the wind drives the broken ice south through the strait within hours");
    check("a stationary pack holds upstream of the narrows (arch position, m)",
          d["arch_position_m"], 0.0,
          std::isfinite(d["arch_position_m"]) && d["arch_position_m"] < 0.0,
          "the Chukchi pack jams north of the narrows (60 km in the four-day run); NaN or a "
          "downstream edge means it flowed through or no pack stopped");
    check("bonds fail at the strait (fraction of the initial bonds)", d["failed_bond_fraction"],
          0.01, d["failed_bond_fraction"] > 0.01 && d["failed_bond_fraction"] < 0.9,
          "the pack breaks at the strait's corners and holds elsewhere: 18 % fail in four days; "
          "none or nearly all would be another regime");
    check("energy budget residual / largest budget term", r.residual_fraction, 0.02,
          r.residual_fraction < 0.02,
          "1.3 % over the four days of this dense frictional pack with text-euler at dt = 0.5 s "
          "(docs/arch-diagnostics.md); a missed or energy-injecting contact gives tens of %");
    if (!fast) {
      check("an arch forms (docs/arch-diagnostics.md test)", d["arch_formed"], 1.0,
            d["arch_formed"] == 1.0,
            "the narrows clear in about three days and stay clear: formation at 3.0 d");
    } else {
      // Deterministic for any thread count (DESIGN.md); 1e-6 allows a reordered sum, not a
      // changed law, mesh or diagnostic.
      for (const char* k : {"total_area_m2", "arch_position_m", "failed_bond_fraction"}) {
        add_metric(std::string("arch/") + name + "/" + k, d[k], 1e-6 * std::abs(d[k]),
                   "bitwise reproducible run; 1e-6 relative allows a reordered sum, not a changed "
                   "law, mesh or diagnostic");
      }
    }
  } catch (const std::exception& e) {
    entry["failure"] = e.what();
    ++tally.failed;
  }
  json cj = json::array();
  for (const auto& k : checks) cj.push_back(check_json(k));
  entry["checks"] = cj;
  entry["pass"] = entry["failure"].get<std::string>().empty() && failed_of(checks) == 0;
  entry["result"] = count(failed_of(checks), static_cast<int>(checks.size()), "checks");
  entry["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_row).count();
  tally.add(checks);
  return entry;
}

struct SuiteArgs {
  std::string out = "reports/out";
  std::string baseline = "reports/baseline/summary.json";
  bool fast = false, no_report = false, bless = false;
};

int run_suite(const SuiteArgs& args) {
  const auto wall0 = std::chrono::steady_clock::now();
  const fs::path dir = args.out;
  fs::create_directories(dir / "runs");
  const auto idealised = verification::idealised_cases();
  const auto analytic = verification::analytic_cases();
  // The dense packs (issue 11) take about a minute: the full tier runs them; CI's fast tier
  // leaves them to the ctest verification tier, which runs the same rows.
  const std::span<const verification::DensePackRow> dense =
      args.fast ? std::span<const verification::DensePackRow>{} : verification::dense_pack_rows();
  Progress progress(static_cast<int>(idealised.size() + analytic.size() + dense.size()) + 3);
  json summary = {
      {"format", "qusi-suite-summary"},
      {"format_version", 1},
      {"tier", args.fast ? "fast" : "full"},
      {"provenance",
       {{"version_line", std::string("qusi ") + code_version() + " (" + compiler_id() + ")"},
        {"code_version", code_version()},
        {"compiler", compiler_id()},
        {"build_flags", build_flags()}}}};
  json cases = json::array();
  json metrics = json::object();
  Tally tally;
  bool all_ran = true;
  const auto add_metric = [&](const std::string& name, double value, double tol,
                              const std::string& reason) {
    metrics[name] = {{"value", number(value)}, {"tolerance", tol}, {"reason", reason}};
  };

  // Idealised cases, through the runner that `qusi run` uses (HDF5 per case).
  std::vector<verification::IdealisedRun> runs;
  for (const verification::IdealisedCase& c : idealised) {
    const fs::path h5 = dir / "runs" / (std::string(c.name) + ".h5");
    const verification::CaseRunner runner = [&](const cases::CaseConfig& config,
                                                const verification::StepHook& hook) {
      RunOptions o;
      o.output = h5;
      o.overwrite = true;
      o.on_step = hook;
      run_case(config, o);
    };
    verification::IdealisedRun r = verification::run_idealised(c, runner);
    const std::string base = std::string(c.name);
    json entry = {{"name", c.name},       {"kind", "idealised"},    {"section", c.section},
                  {"summary", c.summary}, {"wall_s", r.wall_s},     {"steps", r.steps},
                  {"failure", r.failure}, {"pass", r.checks_pass()}};
    if (!r.failed) {
      write_csv(dir / "runs" / (base + ".csv"), r.record.series);
      entry["h5"] = "runs/" + base + ".h5";
      entry["csv"] = "runs/" + base + ".csv";
      entry["parameters"] = parameters_json(r.record.config);
      entry["description"] = r.record.config.description;
      if (c.twin) {
        write_csv(dir / "runs" / (base + ".twin.csv"), r.record.twin_series);
        entry["twin_csv"] = "runs/" + base + ".twin.csv";
        entry["twin_label"] = c.twin_label;
      }
      json events = json::array();
      for (const auto& e : r.record.events) {
        events.push_back({{"t_s", e.t_s},
                          {"pair", {e.i, e.j}},
                          {"mode", std::string(contact::to_string(e.mode))},
                          {"became_collision", e.became_collision}});
      }
      entry["events"] = events;
    }
    json checks = json::array();
    for (const auto& k : r.checks) checks.push_back(check_json(k));
    entry["checks"] = checks;
    for (const auto& m : r.metrics) add_metric(m.name, m.value, m.tolerance, m.reason);
    tally.add(r.checks);
    if (r.failed) {
      all_ran = false;
      ++tally.failed;
    }
    progress.line("idealised", base, r.checks_pass(),
                  r.failed
                      ? "run failed"
                      : count(failed_of(r.checks), static_cast<int>(r.checks.size()), "checks"),
                  r.wall_s);
    cases.push_back(entry);
    runs.push_back(std::move(r));
  }
  const std::vector<verification::Check> cross = verification::cross_case_checks(runs);
  json cross_json = json::array();
  for (const auto& k : cross) cross_json.push_back(check_json(k));
  summary["cross_case_checks"] = cross_json;
  tally.add(cross);

  // Analytic verification cases, each with its own integrator and dt.
  for (const verification::AnalyticCase& c : analytic) {
    const verification::CaseRun r = verification::run_analytic(c, {});
    const bool pass = r.checks_pass();
    json checks = json::array();
    for (const auto& k : r.checks) checks.push_back(check_json(k));
    cases.push_back({{"name", c.name},
                     {"kind", "analytic"},
                     {"summary", c.summary},
                     {"integrator", r.integrator},
                     {"dt_s", r.dt_s},
                     {"t_end_s", r.t_end_s},
                     {"error", number(r.error)},
                     {"error_unit", c.error_unit},
                     {"wall_s", r.wall_s},
                     {"steps", r.steps},
                     {"failure", r.failure},
                     {"pass", pass},
                     {"checks", checks}});
    tally.add(r.checks);
    if (r.failed) {
      all_ran = false;
      ++tally.failed;
    }
    // A fixed-step run at the case's own dt: the error is reproducible to rounding; 1 % (or ten
    // round-off floors) leaves room for reordered sums, a changed law or stepper moves it more.
    std::string unit(c.error_unit);
    if (const auto slash = unit.find('/'); slash != std::string::npos)
      unit.replace(slash, 1, "_per_");
    add_metric(std::string(c.name) + "/error_" + unit, r.error,
               std::max(10.0 * c.error_floor, 1e-2 * r.error),
               "error against the exact reference at the case's dt: reproducible to rounding; "
               "1 % (at least ten round-off floors) allows reordered sums, not a changed law or "
               "stepper");
    progress.line("analytic", std::string(c.name), pass,
                  r.failed
                      ? "run failed"
                      : count(failed_of(r.checks), static_cast<int>(r.checks.size()), "checks"),
                  r.wall_s);
  }
  // Dense packs: many-element runs held to the budget and their own physics (docs/verification.md
  // "Dense packs"); checks only, no metrics (the fast tier's baseline does not hold them).
  for (const verification::DensePackRow& row : dense) {
    const auto t_row = std::chrono::steady_clock::now();
    const std::string label = verification::dense_pack_label(row);
    json entry = {{"name", label},
                  {"kind", "dense"},
                  {"case", std::string(row.case_name)},
                  {"integrator", std::string(row.integrator)},
                  {"t_end_s", row.t_end_s}};
    std::vector<verification::Check> checks;
    try {
      const DensePackRun r = run_dense_pack(row);
      const verification::DensePackFigures& f = r.figures;
      checks = verification::dense_pack_checks(row, f);
      entry["steps"] = r.summary.steps;
      entry["figures"] = {{"residual_fraction", number(f.residual_fraction)},
                          {"kinetic_J", number(f.kinetic_J)},
                          {"inputs_J", number(f.inputs_J)},
                          {"losses_J", number(f.losses_J)},
                          {"bonds_failed_fraction", number(f.bonds_failed_fraction)},
                          {"mean_overlap_fraction", number(f.mean_overlap_fraction)},
                          {"max_overlap_fraction", number(f.max_overlap_fraction)},
                          {"live_dt_limit_s", number(f.live_dt_limit_s)}};
      entry["warnings"] = f.warnings;
      entry["failure"] = "";
    } catch (const std::exception& e) {
      entry["failure"] = e.what();
      all_ran = false;
      ++tally.failed;
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_row).count();
    json cj = json::array();
    for (const auto& k : checks) cj.push_back(check_json(k));
    const bool pass = entry["failure"].get<std::string>().empty() && failed_of(checks) == 0;
    entry["checks"] = cj;
    entry["pass"] = pass;
    entry["wall_s"] = wall;
    tally.add(checks);
    progress.line("dense", label, pass,
                  entry["failure"].get<std::string>().empty()
                      ? count(failed_of(checks), static_cast<int>(checks.size()), "checks")
                      : "run failed",
                  wall);
    cases.push_back(entry);
  }
  // The realistic case: the Bering Strait ice arch (issue 16, docs/arch-diagnostics.md).
  {
    json entry = run_arch_case(dir, args.fast, add_metric, tally);
    if (!entry["failure"].get<std::string>().empty()) all_ran = false;
    progress.line("arch", entry["name"].get<std::string>(), entry["pass"].get<bool>(),
                  entry["failure"].get<std::string>().empty() ? entry["result"].get<std::string>()
                                                              : "run failed",
                  entry["wall_s"].get<double>());
    cases.push_back(entry);
  }
  summary["cases"] = cases;

  // The audits, with every stepper (full) or the fast subset.
  verification::AuditOptions conv_opt, energy_opt;
  if (args.fast) {
    conv_opt.quick = energy_opt.quick = true;
    conv_opt.integrators = kFastConvergence;
    energy_opt.integrators = kFastEnergy;
  }
  auto t0 = std::chrono::steady_clock::now();
  const auto conv = verification::convergence_audit(conv_opt);
  const bool conv_ok = verification::write_convergence(conv, dir);
  const double conv_wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int conv_failed = 0;
  for (const auto& row : conv) conv_failed += !row.pass;
  // Observed orders are not metrics: they are checked row by row, and near the round-off floor
  // they move with the audit's design; the row count catches a stepper or case that disappeared.
  add_metric("convergence/rows", static_cast<double>(conv.size()), 0.5,
             "a count: a stepper, table or case left the audit");
  add_metric("convergence/rows_failed", conv_failed, 0.5, "a count: any change is a regression");
  progress.line("audit", "convergence" + std::string(args.fast ? " (quick)" : ""), conv_ok,
                count(conv_failed, static_cast<int>(conv.size()), "rows"), conv_wall);
  t0 = std::chrono::steady_clock::now();
  const auto energy = verification::energy_audit(energy_opt);
  const bool energy_ok = verification::write_energy(energy, dir);
  const double energy_wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int energy_failed = 0;
  for (const auto& row : energy) energy_failed += !row.pass;
  add_metric("energy/rows_failed", energy_failed, 0.5, "a count: any change is a regression");
  add_metric("energy/rows", static_cast<double>(energy.size()), 0.5,
             "a count: a stepper or case left the audit");
  progress.line("audit", "energy" + std::string(args.fast ? " (quick)" : ""), energy_ok,
                count(energy_failed, static_cast<int>(energy.size()), "rows"), energy_wall);
  summary["audits"] = {{"convergence",
                        {{"json", "convergence.json"},
                         {"rows", conv.size()},
                         {"failed", conv_failed},
                         {"integrators", conv_opt.integrators},
                         {"quick", conv_opt.quick},
                         {"wall_s", conv_wall}}},
                       {"energy",
                        {{"json", "energy.json"},
                         {"rows", energy.size()},
                         {"failed", energy_failed},
                         {"integrators", energy_opt.integrators},
                         {"quick", energy_opt.quick},
                         {"wall_s", energy_wall}}}};

  const bool pass = tally.failed == 0 && all_ran && conv_ok && energy_ok;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  summary["metrics"] = metrics;
  summary["checks"] = {{"total", tally.checks}, {"failed", tally.failed}};
  summary["pass"] = pass;
  summary["wall_s"] = wall;
  const std::string text = summary.dump(2) + "\n";
  write_text(dir / "summary.json", text);
  std::printf("suite (%s tier): %d checks, %d failed; audits %s; %.1f s; %s\n",
              args.fast ? "fast" : "full", tally.checks, tally.failed,
              conv_ok && energy_ok ? "pass" : "FAIL", wall,
              (dir / "summary.json").string().c_str());

  int code = pass ? kOk : kChecksFailed;
  if (!args.no_report) {
    // The report's floe and arch pictures use this build's Python bindings (qusi._core, for
    // the shorelines), not whichever build python/qusi would find first, which may be stale.
    std::error_code ec;
    const fs::path own_core =
        fs::read_symlink("/proc/self/exe", ec).parent_path().parent_path() / "python" / "qusi";
    if (std::getenv("QUSI_CORE_DIR") == nullptr && !ec && fs::is_directory(own_core, ec)) {
      setenv("QUSI_CORE_DIR", own_core.c_str(), 1);
    }
    const std::string cmd =
        "/usr/bin/python3 '" QUSI_REPORTS_DIR "/make_report.py' '" + dir.string() + "'";
    if (std::system(cmd.c_str()) != 0) {
      std::fprintf(stderr, "qusi: error: the report generator failed: %s\n", cmd.c_str());
      if (code == kOk) code = kInternalError;
    } else {
      std::printf("report: %s and %s\n", (dir / "index.html").string().c_str(),
                  (dir / "report.md").string().c_str());
    }
  }
  if (args.bless) {
    if (!pass) {
      std::fprintf(stderr, "qusi: error: not blessing %s: some checks failed\n",
                   args.baseline.c_str());
      return kChecksFailed;
    }
    fs::create_directories(fs::path(args.baseline).parent_path());
    write_text(args.baseline, reports::baseline_text(text, (dir / "summary.json").string()));
    std::printf("blessed: %s (%zu metrics)\n", args.baseline.c_str(), metrics.size());
  }
  return code;
}

}  // namespace

void register_suite(CLI::App& app, Commands& commands) {
  auto* cmd = app.add_subcommand(
      "suite",
      "The main job: idealised cases (Part II), analytic verification cases and audits, with a "
      "report (docs/suite.md)");
  cmd->footer(std::string(kExitCodeHelp) +
              "\nOutputs: DIR/summary.json, DIR/report.md, DIR/index.html, DIR/*.png, DIR/runs/ "
              "(HDF5 and CSV series per idealised case), DIR/convergence.*, DIR/energy.*.");
  auto args = std::make_shared<SuiteArgs>();
  cmd->add_option("--out", args->out, "Output folder")->capture_default_str();
  cmd->add_flag("--fast", args->fast,
                "The fast tier (CI, under 5 minutes): quick audits with a stepper subset");
  cmd->add_flag("--no-report", args->no_report, "Skip the report (summary.json only)");
  cmd->add_flag("--bless", args->bless,
                "When every check passes, write the metrics as the new regression baseline");
  cmd->add_option("--baseline", args->baseline, "Baseline file written by --bless")
      ->capture_default_str();
  cmd->callback([args, &commands] { commands.action = [args] { return run_suite(*args); }; });
}

}  // namespace qusi::app
