#include "verification/audits.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/model/errors.hpp"
#include "integrators/arkode.hpp"
#include "integrators/registry.hpp"
#include "verification/analytic_cases.hpp"

namespace qusi::verification {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool selected(const std::vector<std::string>& wanted, std::string_view name) {
  return wanted.empty() || std::find(wanted.begin(), wanted.end(), name) != wanted.end();
}

// Observed order: the least-squares slope of log(error) against log(step) over the finest three
// levels whose errors stand above 5x the floor (an error within a few floors is part round-off,
// which biases a ratio towards 1; the coarsest level may still be pre-asymptotic). NaN when fewer
// than two levels qualify.
double observed_order(const std::vector<double>& errors, const std::vector<double>& steps,
                      const std::vector<double>& floors) {
  double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;
  int n = 0;
  for (std::size_t k = errors.size(); k-- > 0 && n < 3;) {
    if (!(errors[k] > 5.0 * floors[k]) || !std::isfinite(errors[k])) continue;
    const double x = std::log(steps[k]), y = std::log(errors[k]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
    ++n;
  }
  if (n < 2) return kNaN;
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

double rhs_per_step(const CaseRun& r) {
  return r.steps > 0 ? static_cast<double>(r.rhs_evaluations) / static_cast<double>(r.steps) : kNaN;
}

// Multistep steppers that declare their evaluation counts: beyond the steady count a run may
// spend one start-up at the first step, one after each topology change and one on the final
// step cut to land on t_end; more is history restarted without cause (issue 12: the rounding of
// t = n dt restarted AB2/AB3 on most steps of a long run). Empty when the count is right.
std::string multistep_overrun(const integrators::StepperTraits& t, const CaseRun& r) {
  if (!t.multistep || t.steady_rhs_per_step <= 0 || r.failed) return "";
  const std::int64_t extra = r.rhs_evaluations - t.steady_rhs_per_step * r.steps;
  const std::int64_t startups = 2 + r.topology_changes;
  if (extra >= 0 && extra <= t.startup_extra_rhs * startups) return "";
  std::ostringstream o;
  o << r.rhs_evaluations << " RHS evaluations over " << r.steps << " steps at dt " << r.dt_s << ": "
    << extra << " beyond " << t.steady_rhs_per_step << " per step, allowed "
    << t.startup_extra_rhs * startups << " (" << startups << " start-ups)";
  return o.str();
}

struct Candidate {
  std::string name;
  integrators::StepperOptions options;
  std::string label;
};

std::vector<Candidate> candidates(const AuditOptions& o) {
  std::vector<Candidate> out;
  for (const auto& s : integrators::steppers()) {
    if (!selected(o.integrators, s.name)) continue;
    out.push_back({std::string(s.name), {}, ""});
  }
  for (const auto& t : integrators::arkode_erk_tables()) {
    // Every ERK table of the installed SUNDIALS, through the fixed-step ARKODE stepper.
    const std::string label = "arkode-erk:" + t.name;
    if (!o.integrators.empty() && !selected(o.integrators, label) &&
        !selected(o.integrators, "arkode-erk-tables")) {
      continue;
    }
    out.push_back({"arkode-erk", {{"table", t.name}}, "table=" + t.name});
  }
  return out;
}

}  // namespace

std::vector<ConvergenceRow> convergence_audit(const AuditOptions& options) {
  std::vector<ConvergenceRow> rows;
  const std::vector<Candidate> steppers = candidates(options);
  for (const AnalyticCase& c : analytic_cases()) {
    if (!selected(options.cases, c.name)) continue;
    // ERK tables are audited on the smooth cases only, and in --quick mode on one of them.
    const cases::CaseConfig config = analytic_config(c);
    const std::vector<double> expected = expected_values(c);
    for (const Candidate& s : steppers) {
      const bool table_row = !s.options.empty();
      if (table_row && (!c.smooth || (options.quick && c.name != "verify-bond-oscillation")))
        continue;
      const auto stepper = integrators::make_stepper(s.name, s.options);
      const integrators::StepperTraits traits = stepper->traits();
      ConvergenceRow row;
      row.case_name = c.name;
      row.integrator = table_row ? "arkode-erk:" + s.options.at("table") : s.name;
      row.options = s.label;
      row.smooth = c.smooth;
      row.adaptive = traits.adaptive;
      row.error_unit = c.error_unit;
      row.declared_order = traits.order_for(c.position_forces_only);
      const double floor = c.error_floor;
      std::vector<double> steps;  // the abscissa of the order fit: dt, or tolerance
      // High-order steppers reach the round-off floor already at the case's dt; their sweep
      // starts from a coarser step, doubled (at most 5 times) while the error stays below 1e4
      // floors and grows by 2^p per doubling, so that the finer levels still resolve the order.
      // One run of this stepper on this case: errors only, against the precomputed reference.
      const auto run_at = [&](double dt, const integrators::StepperOptions& stepper_options) {
        RunSettings rs;
        rs.integrator = s.name;
        rs.options = stepper_options;
        rs.record_trace = false;
        rs.record_energy = false;
        rs.expected = expected;
        rs.dt_s = dt;
        return run_analytic(c, rs);
      };
      double dt0 = config.time.dt_s;
      if (!traits.adaptive && c.smooth) {
        CaseRun r = run_at(dt0, s.options);
        for (int grow = 0; grow < 5; ++grow) {
          if (r.failed || !std::isfinite(r.error) || r.error >= 1e4 * floor) break;
          CaseRun coarser = run_at(2.0 * dt0, s.options);
          // Double only while the step stays in the asymptotic range: the error must grow by
          // 2^p ± half an order, else the coarser step is pre-asymptotic or unstable.
          const double ratio = coarser.error / r.error;
          const double p = row.declared_order;
          if (coarser.failed || !std::isfinite(coarser.error) || ratio > std::pow(2.0, p + 0.5) ||
              ratio < std::pow(2.0, p - 0.5)) {
            break;
          }
          dt0 *= 2.0;
          r = std::move(coarser);
        }
      }
      std::string overrun;  // the first level whose multistep evaluation count is off
      for (int level = 0; level < 4; ++level) {
        integrators::StepperOptions level_options = s.options;
        double dt = dt0 / std::pow(2.0, level);
        if (traits.adaptive) {
          const double tol = std::pow(10.0, -4.0 - 2.0 * level);
          std::ostringstream t;
          t << std::setprecision(17) << tol;
          level_options["rtol"] = t.str();
          dt = config.time.dt_s;
          row.tolerances.push_back(tol);
          steps.push_back(tol);
        } else {
          steps.push_back(dt);
        }
        row.dts.push_back(dt);
        const CaseRun r = run_at(dt, level_options);
        row.rhs_per_step.push_back(rhs_per_step(r));
        if (overrun.empty()) overrun = multistep_overrun(traits, r);
        row.errors.push_back(r.failed ? std::numeric_limits<double>::infinity() : r.error);
        if (r.failed) row.note = "run failed at level " + std::to_string(level) + ": " + r.failure;
      }
      std::vector<double> floors;
      for (double dt : row.dts) {
        floors.push_back(std::max(floor, c.floor_per_step * std::ceil(config.time.t_end_s / dt)));
      }
      row.observed_order = observed_order(row.errors, steps, floors);
      if (!c.smooth) {
        row.pass = row.note.rfind("run failed", 0) != 0;
        if (row.note.empty()) row.note = "non-smooth contact onset: order not tested";
      } else if (traits.adaptive &&
                 (row.errors.front() < 100.0 * floor ||
                  *std::max_element(row.errors.begin(), row.errors.end()) <
                      3.0 * *std::min_element(row.errors.begin(), row.errors.end()))) {
        // Within 100 floors, or flat across six decades of tolerance: the error is the floor.
        row.pass = true;
        if (row.note.empty())
          row.note = "at the round-off floor at every tolerance: slope not measured";
      } else if (traits.adaptive) {
        // Error per unit tolerance: the global error of an error-per-step controller scales
        // like tol^(p/(p+1)); demand at least half a decade per two decades of tolerance.
        row.pass = std::isnan(row.observed_order) || row.observed_order >= 0.25;
        if (row.note.empty()) row.note = "tolerance sweep: order is d log(error) / d log(rtol)";
      } else if (std::isnan(row.observed_order)) {
        row.pass = row.errors.back() <= 5.0 * floors.back();
        if (row.note.empty()) row.note = "every error at the round-off floor";
      } else {
        row.pass = row.observed_order >= row.declared_order - 0.2;
      }
      if (!row.note.empty() && row.note.rfind("run failed", 0) == 0) row.pass = false;
      if (!overrun.empty()) {
        row.pass = false;
        row.note = overrun + "; " + row.note;
      }
      rows.push_back(std::move(row));
    }
  }
  return rows;
}

std::vector<EnergyRow> energy_audit(const AuditOptions& options) {
  std::vector<EnergyRow> rows;
  for (const AnalyticCase& c : analytic_cases()) {
    if (!selected(options.cases, c.name)) continue;
    const cases::CaseConfig config = analytic_config(c);
    const double period = c.period_s(config);
    // At least 50 periods of the slowest oscillation; cases without one run their own length.
    const double t_end =
        period > 0.0 ? std::max(config.time.t_end_s, 50.0 * period) : config.time.t_end_s;
    for (const auto& s : integrators::steppers()) {
      if (!selected(options.integrators, s.name)) continue;
      const auto stepper = s.make({});
      const integrators::StepperTraits traits = stepper->traits();
      if (traits.adaptive) continue;  // driven by tolerance, not dt: in the convergence audit
      EnergyRow row;
      row.case_name = c.name;
      row.integrator = s.name;
      row.conservative = c.conservative;
      row.periods = period > 0.0 ? t_end / period : 0.0;
      row.dt_s = config.time.dt_s;
      row.t_end_s = t_end;
      // Five step lengths dt .. dt/16; the order is read from the finest pair of values inside
      // the asymptotic range: below 1 % (above it a non-symplectic method's drift over 50
      // periods saturates) and above 10x the case's energy floor.
      constexpr int kLevels = 5;
      const double kFloor = c.energy_floor;
      double value[kLevels];
      bool failed = false;
      std::string overrun;  // the first level whose multistep evaluation count is off
      for (int level = 0; level < kLevels && !failed; ++level) {
        RunSettings rs;
        rs.integrator = std::string(s.name);
        rs.dt_s = config.time.dt_s / std::pow(2.0, level);
        rs.t_end_s = t_end;
        rs.record_trace = false;
        rs.compute_error = false;
        const CaseRun r = run_analytic(c, rs);
        row.rhs_per_step.push_back(rhs_per_step(r));
        if (overrun.empty()) overrun = multistep_overrun(traits, r);
        failed = failed || r.failed;
        value[level] = c.conservative ? r.max_rel_energy_drift
                                      : r.max_abs_residual_J / std::max(r.budget_scale_J, 1e-300);
        if (r.failed && row.note.empty()) row.note = "blew up: " + r.failure;
      }
      row.value = value[0];
      const int p = traits.order_for(c.position_forces_only);
      int pair = -1;  // the finer index of the pair used
      for (int k = kLevels - 1; k >= 1 && !failed; --k) {
        const auto in_range = [&](double v) { return v < 1e-2 && v > 10.0 * kFloor; };
        if (in_range(value[k]) && in_range(value[k - 1])) {
          pair = k;
          break;
        }
      }
      std::ostringstream note;
      note << "values";
      for (int k = 1; k < kLevels && !failed; ++k) note << " " << std::setprecision(3) << value[k];
      if (failed) {
        row.tested = false;
      } else if (!c.smooth) {
        row.tested = false;
        note << "; non-smooth contact onset: order not tested";
      } else if (pair < 0) {
        row.tested = false;
        note << "; no pair in the asymptotic range (1e-2 .. " << 10.0 * kFloor
             << "): order not tested";
      } else {
        row.tested = true;
        row.limit = value[pair - 1] * std::pow(2.0, -(p - 0.2));
        row.pass = value[pair] <= row.limit;
        note << "; order " << std::log2(value[pair - 1] / value[pair]) << " at dt/" << (1 << pair)
             << ", declared " << p;
      }
      if (row.note.empty()) row.note = note.str();
      if (!overrun.empty()) {
        row.pass = false;
        row.note = overrun + "; " + row.note;
      }
      rows.push_back(std::move(row));
    }
  }
  return rows;
}

namespace {

std::string fmt(double v, int prec = 3) {
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return "inf";
  std::ostringstream o;
  o << std::setprecision(prec) << v;
  return o.str();
}

void write_text(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file);
  if (!out) throw InputError("cannot write " + file.string());
  out << text;
}

}  // namespace

bool write_convergence(const std::vector<ConvergenceRow>& rows, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  nlohmann::json j = nlohmann::json::array();
  bool all = true;
  std::ostringstream md;
  md << "# Convergence audit\n\nEach case at dt, dt/2, dt/4, dt/8 (adaptive steppers: rtol 1e-4 "
        "... 1e-12), error against the case's exact reference. A smooth case fails when the "
        "observed order is below the declared order − 0.2.\n\n";
  md << "| case | integrator | declared | observed | pass | dt (or rtol) | error | ratio | "
        "RHS/step "
        "| note |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const ConvergenceRow& r : rows) {
    all = all && r.pass;
    nlohmann::json e = {
        {"case", r.case_name},
        {"integrator", r.integrator},
        {"declared_order", r.declared_order},
        {"observed_order",
         std::isnan(r.observed_order) ? nlohmann::json(nullptr) : nlohmann::json(r.observed_order)},
        {"errors", r.errors},
        {"dts", r.dts},
        {"tolerances", r.tolerances},
        {"rhs_per_step", r.rhs_per_step},
        {"error_unit", r.error_unit},
        {"smooth", r.smooth},
        {"adaptive", r.adaptive},
        {"pass", r.pass},
        {"note", r.note}};
    for (const char* key : {"errors", "rhs_per_step"}) {
      for (auto& x : e[key]) {
        if (x.is_number() && !std::isfinite(x.get<double>())) x = nullptr;
      }
    }
    j.push_back(e);
    for (std::size_t k = 0; k < r.errors.size(); ++k) {
      const double abscissa = r.adaptive ? r.tolerances[k] : r.dts[k];
      const std::string ratio = k == 0 ? "" : fmt(r.errors[k - 1] / r.errors[k]);
      if (k == 0) {
        md << "| " << r.case_name << " | " << r.integrator << " | " << r.declared_order << " | "
           << fmt(r.observed_order) << " | " << (r.pass ? "pass" : "**FAIL**") << " | ";
      } else {
        md << "| | | | | | ";
      }
      const double per_step = k < r.rhs_per_step.size() ? r.rhs_per_step[k] : kNaN;
      md << fmt(abscissa) << " | " << fmt(r.errors[k]) << " " << r.error_unit << " | " << ratio
         << " | " << fmt(per_step, 6) << " | " << (k == 0 ? r.note : "") << " |\n";
    }
  }
  write_text(dir / "convergence.json", j.dump(2) + "\n");
  write_text(dir / "convergence.md", md.str());
  return all;
}

bool write_energy(const std::vector<EnergyRow>& rows, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  nlohmann::json j = nlohmann::json::array();
  bool all = true;
  std::ostringstream md;
  md << "# Energy audit\n\nConservative cases: largest relative drift of the total energy over "
        "the run (at least 50 periods where the case oscillates). Dissipative cases: largest "
        "budget residual (E − E0) − inputs + losses relative to the largest budget term. Each at "
        "dt ... dt/16; a row fails when, in the finest pair of step lengths whose values lie in "
        "the "
        "asymptotic range (10 floors .. 1e-2), halving dt does not reduce the value by 2^(p − "
        "0.2). "
        "Rows marked n/t are reported, not order-tested (see the note).\n\n";
  md << "| case | integrator | kind | periods | dt (s) | value at dt | limit | pass | RHS/step "
        "(dt ... dt/16) | note |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const EnergyRow& r : rows) {
    all = all && r.pass;
    nlohmann::json per_step = nlohmann::json::array();
    std::string per_step_md;
    for (double v : r.rhs_per_step) {
      per_step.push_back(std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr));
      per_step_md += (per_step_md.empty() ? "" : " ") + fmt(v, 6);
    }
    j.push_back(
        {{"case", r.case_name},
         {"integrator", r.integrator},
         {"conservative", r.conservative},
         {"periods", r.periods},
         {"dt_s", r.dt_s},
         {"t_end_s", r.t_end_s},
         {"value", std::isfinite(r.value) ? nlohmann::json(r.value) : nlohmann::json(nullptr)},
         {"limit", std::isfinite(r.limit) ? nlohmann::json(r.limit) : nlohmann::json(nullptr)},
         {"rhs_per_step", per_step},
         {"pass", r.pass},
         {"note", r.note}});
    md << "| " << r.case_name << " | " << r.integrator << " | "
       << (r.conservative ? "drift" : "budget") << " | " << fmt(r.periods) << " | " << fmt(r.dt_s)
       << " | " << fmt(r.value) << " | " << fmt(r.limit) << " | "
       << (!r.pass ? "**FAIL**" : (!r.tested ? "n/t" : "pass")) << " | " << per_step_md << " | "
       << r.note << " |\n";
  }
  write_text(dir / "energy.json", j.dump(2) + "\n");
  write_text(dir / "energy.md", md.str());
  return all;
}

}  // namespace qusi::verification
