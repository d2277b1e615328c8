#include "verification/audits.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>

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

// A level counts for a fit when its error stands this many floors above its floor: the floor's
// share of it is then at most 10 %, which biases a fitted slope over three levels a factor r
// apart by at most log(1.1) / (2 log r): 0.07 for r = 2, 0.1 for r = 4^(1/3) (order 3), and
// 0.1 p / log(16) in general, within the margins below (the floors are upper estimates: the
// measured plateaus lie at or below them).
constexpr double kClear = 10.0;
// The slope a fixed-step row must reach: its order minus 0.2 (the rows show their order within
// 0.1 once clear of the floor; a wrong weight or coefficient drops it by 1 or more).
constexpr double kOrderMargin = 0.2;
// Above order 4, 0.125 more per order: the next term of the error expansion weighs more at
// high order over the few steps of a coarse level (order 8 must then show 7.3); a wrong
// coefficient drops the order by at least 1.
double order_margin(int p) {
  return kOrderMargin + 0.125 * std::max(0, p - 4);
}
// Non-smooth rows: the error of a step across the touch depends on where in the step it falls;
// the largest over four samples leaves a scatter of about ±0.3 in a three-level slope.
constexpr double kNonSmoothMargin = 0.4;

// Least-squares slope of log(y) against log(x) over the given indices (NaN for fewer than two).
double fit_slope(const std::vector<double>& x, const std::vector<double>& y,
                 const std::vector<int>& idx) {
  if (idx.size() < 2) return kNaN;
  double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;
  for (int k : idx) {
    const double lx = std::log(x[k]), ly = std::log(y[k]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  const double n = static_cast<double>(idx.size());
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

// The finest `count` levels (largest indices) whose value passes `ok`, finest last.
template <class Ok>
std::vector<int> finest_levels(std::size_t levels, int count, Ok ok) {
  std::vector<int> idx;
  for (std::size_t k = levels; k-- > 0 && static_cast<int>(idx.size()) < count;) {
    if (ok(static_cast<int>(k))) idx.insert(idx.begin(), static_cast<int>(k));
  }
  return idx;
}

std::string fmt_num(double v, int prec = 3) {
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return "inf";
  std::ostringstream o;
  o << std::setprecision(prec) << v;
  return o.str();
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

// The worst of `samples` runs by `value` (non-finite counts as worst). Where a touch falls in
// its step sets a non-smooth case's error, so such a level samples a few step lengths (or
// tolerances) near its own and keeps the largest.
template <class Run, class Value>
std::pair<double, CaseRun> worst_run(int samples, Run run, Value value) {
  CaseRun worst;
  double v = 0.0;
  for (int j = 0; j < samples; ++j) {
    CaseRun r = run(j);
    const double x = value(r);
    if (j == 0 || !(x <= v)) {
      v = x;
      worst = std::move(r);
    }
  }
  return {v, std::move(worst)};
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
    if (!selected(options.cases, c.name) || !c.convergence_exclusion.empty()) continue;
    const cases::CaseConfig config = analytic_config(c);
    // The reference at the case's length and, for orders of 5 and above, at the convergence
    // length (AnalyticCase::convergence_length_factor).
    std::map<double, std::vector<double>> model_cache;  // by run length
    const auto model_solution = [&](double length_s) {
      if (auto it = model_cache.find(length_s); it != model_cache.end()) return it->second;
      // The model's own solution from lie-rk4 at a fine step (AnalyticCase: 1/128 of dt for
      // the non-smooth cases, eight times finer than the finest level, so its error at order 2
      // is under 2 % of that level's).
      RunSettings fine;
      fine.integrator = c.model_reference_integrator.empty()
                            ? std::string("lie-rk4")
                            : std::string(c.model_reference_integrator);
      if (!c.model_reference_table.empty())
        fine.options["table"] = std::string(c.model_reference_table);
      fine.dt_s = config.time.dt_s * c.model_reference_dt_fraction;
      fine.record_trace = false;
      fine.record_energy = false;
      fine.expected = expected_values(c, length_s);
      fine.t_end_s = length_s;
      const CaseRun ref = run_analytic(c, fine);
      if (ref.failed) {
        throw RunFault(std::string(c.name) + ": the fine reference run failed: " + ref.failure);
      }
      model_cache[length_s] = ref.observed;
      return ref.observed;
    };
    const auto reference_at = [&](double length_s) {
      return c.model_reference ? model_solution(length_s) : expected_values(c, length_s);
    };
    const double t_case = config.time.t_end_s;
    const double t_long = config.time.t_end_s * c.convergence_length_factor;
    // A reference run that fails (a broken reference stepper) fails every row of the case,
    // instead of stopping the audit.
    std::vector<double> expected_case, expected_long;
    try {
      expected_case = reference_at(t_case);
      expected_long = t_long != t_case ? reference_at(t_long) : expected_case;
    } catch (const RunFault& e) {
      for (const Candidate& s : steppers) {
        ConvergenceRow row;
        row.case_name = c.name;
        row.integrator = s.options.empty() ? s.name : "arkode-erk:" + s.options.at("table");
        row.options = s.label;
        row.kind = "order";
        row.observed_order = kNaN;
        row.reason = "no reference: order not measured";
        row.note = e.what();
        rows.push_back(std::move(row));
      }
      continue;
    }
    const double model_floor = c.model_error_floor > 0.0 ? c.model_error_floor : c.error_floor;
    const auto floor_of = [&](const CaseRun& r) {
      return std::max(c.model_reference ? model_floor : c.error_floor,
                      c.floor_per_step * static_cast<double>(r.steps));
    };
    for (const Candidate& s : steppers) {
      // ERK tables are audited on the smooth cases but drag's (AnalyticCase::table_exclusion),
      // and in --quick mode on one of them.
      const bool table_row = !s.options.empty();
      if (table_row && (!c.smooth || !c.table_exclusion.empty() ||
                        (options.quick && c.name != "verify-bond-oscillation"))) {
        continue;
      }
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
      row.expected_order = row.declared_order;
      row.reference = c.model_reference ? "model" : "closed form";
      const int p = row.declared_order;
      std::string overrun;  // the first run whose multistep evaluation count is off
      // The run length: the convergence length from order 5 up (an order row may lengthen it).
      const bool long_run = p >= 5 && !traits.adaptive && c.smooth;
      const double t_end = long_run ? t_long : t_case;
      double horizon = t_end;
      std::vector<double> expected_now = long_run ? expected_long : expected_case;
      // One run of this stepper on this case: the observable and its error, against the
      // precomputed reference.
      const auto run_at = [&](double dt, const integrators::StepperOptions& stepper_options) {
        RunSettings rs;
        rs.integrator = s.name;
        rs.options = stepper_options;
        rs.record_trace = false;
        rs.record_energy = false;
        rs.expected = expected_now;
        rs.dt_s = dt;
        rs.t_end_s = horizon;
        CaseRun r = run_analytic(c, rs);
        if (overrun.empty()) overrun = multistep_overrun(traits, r);
        if (r.failed) r.error = std::numeric_limits<double>::infinity();
        return r;
      };
      const auto record = [&](double dt, const CaseRun& r, double error) {
        row.dts.push_back(dt);
        row.errors.push_back(error);
        row.floors.push_back(floor_of(r));
        row.rhs_per_step.push_back(rhs_per_step(r));
        row.rhs_evaluations.push_back(r.rhs_evaluations);
        if (r.failed && row.note.empty())
          row.note = "run failed at dt " + fmt_num(dt) + ": " + r.failure;
      };
      const auto clear = [&](int k) {
        return std::isfinite(row.errors[k]) && row.errors[k] > kClear * row.floors[k];
      };

      if (traits.adaptive) {
        // No step cap (dt = t_end): the tolerance alone sets the step. rtol 1e-2 .. 1e-10.
        row.kind = "tolerance";
        row.horizon_s = t_end;
        // Every tolerance scales with rtol, so that the tolerance vector is rtol times a fixed
        // one and the local error the controller aims at scales with rtol in every component.
        // A fixed absolute tolerance is a second target that rtol does not move: it takes over
        // a component once rtol |y| falls below it, and if that component controls the step the
        // sweep flattens there. atol at the defaults' ratio, 1e-6 (a fixed one would take over
        // Ω, 1e-8 rad/s for a drifting floe, at tight rtol). atol_energy_J, for a stepper that
        // has it (arkode-erk-adaptive), at its defaults' ratio too, 1e8 J (1 J at rtol 1e-8):
        // with a fixed 1 J the bond-loss channel of verify-bond-damped (5e4 J) held the step
        // over rtol 1e-5 .. 1e-7 (35 to 43 steps, slope 0.55; docs/verification.md "Audits").
        const bool energy_atol = stepper->options().count("atol_energy_J") > 0;
        const auto tolerances = [&](double rtol) {
          integrators::StepperOptions o = s.options;
          o["rtol"] = fmt_num(rtol, 17);
          o["atol"] = fmt_num(1e-6 * rtol, 17);
          if (energy_atol) o["atol_energy_J"] = fmt_num(1e8 * rtol, 17);
          return o;
        };
        for (int level = 0; level < 9; ++level) {
          const double tol = std::pow(10.0, -2.0 - level);
          // Non-smooth: the largest error over four tolerances within 35 % (where the steps
          // fall against the touch sets the error, as for the fixed-step rows).
          auto [error, worst] = worst_run(
              c.smooth ? 1 : 4,
              [&](int j) { return run_at(t_end, tolerances(tol * (1.0 + 0.1 * j))); },
              [](const CaseRun& r) { return r.error; });
          row.tolerances.push_back(tol);
          record(t_end, worst, error);
        }
        // The slope over the finest five clear levels (four decades of rtol): a 5(4) pair with
        // local extrapolation controls the local error of its 4th-order estimate, h ∝ rtol^(1/5),
        // and its 5th-order solution's global error then scales like rtol^1. Band 0.7 .. 1.3:
        // the step counts are integers and the controller's safety factors shift the slope by
        // ~0.1; a controller that ignores the tolerance shows 0, one misreading it shows 0.5.
        // Clear of the floor by 5 here: over four decades a floor's share of 20 % at the finest
        // level biases the slope by log(1.2) / log(1e4) = 0.02.
        row.fitted = finest_levels(row.errors.size(), 5, [&](int k) {
          return std::isfinite(row.errors[k]) && row.errors[k] > 5.0 * row.floors[k];
        });
        row.limit = 0.7;
        row.limit_high = 1.3;
        const double decades =
            row.fitted.size() >= 2
                ? std::log10(row.tolerances[row.fitted.front()] / row.tolerances[row.fitted.back()])
                : 0.0;
        row.observed_order = fit_slope(row.tolerances, row.errors, row.fitted);
        row.tested = decades >= 3.99;
        row.pass =
            row.tested && row.observed_order >= row.limit && row.observed_order <= row.limit_high;
        row.reason = row.tested ? "error against rtol (no step cap) over " + fmt_num(decades) +
                                      " decades clear of the floor: slope in [0.7, 1.3]"
                                : "fewer than four decades of rtol clear of the floor: slope "
                                  "not measured";
      } else if (!c.smooth) {
        // Non-smooth: the order the case limits a stepper to, over five levels dt .. dt/16;
        // each level the largest error over four step lengths within 4 % of it.
        row.kind = "non-smooth";
        row.horizon_s = t_end;
        row.expected_order = std::min(p, c.nonsmooth_order);
        row.reason = std::string(c.nonsmooth_reason);
        for (int level = 0; level < 5; ++level) {
          const double dt = config.time.dt_s / std::pow(2.0, level);
          auto [error, worst] = worst_run(
              4, [&](int j) { return run_at(dt * (1.0 + 0.013 * j), s.options); },
              [](const CaseRun& r) { return r.error; });
          record(dt, worst, error);
        }
        row.fitted = finest_levels(row.errors.size(), 5, clear);
        row.observed_order =
            row.fitted.size() >= 3 ? fit_slope(row.dts, row.errors, row.fitted) : kNaN;
        row.limit = row.expected_order - kNonSmoothMargin;
        row.tested = row.fitted.size() >= 3;
        row.pass = row.tested && row.observed_order >= row.limit;
        if (!row.tested) row.reason = "fewer than three levels clear of the floor; " + row.reason;
      } else if ((traits.exact_flows & c.exact_flow) != 0) {
        // Declared exact for this flow: the error stays at the floor from 16 dt to dt/4.
        row.kind = "exact";
        row.horizon_s = t_end;
        for (int level = 0; level < 4; ++level) {
          const double dt = config.time.dt_s * std::pow(4.0, 2 - level);
          const CaseRun r = run_at(dt, s.options);
          record(dt, r, r.error);
        }
        row.tested = true;
        row.pass = true;
        for (std::size_t k = 0; k < row.errors.size(); ++k)
          row.pass = row.pass && row.errors[k] <= kClear * row.floors[k];
        row.observed_order = kNaN;
        row.limit = kNaN;
        row.reason =
            "the stepper declares this flow exact: every error within 10 floors, 16 dt .. dt/4";
      } else {
        // Smooth, fixed step: this stepper's own range. Levels a factor r apart, r = 2 up to
        // order 2 and 4^(1/p) above (the error then falls 4-fold per level, and three levels
        // fit between the pre-asymptotic range and the floor even at order 8).
        row.kind = "order";
        const double ratio = p <= 2 ? 2.0 : std::pow(4.0, 1.0 / p);
        // Seven levels above order 2 (4^6 in error): the finest three clear of the floor are then
        // as fine, and as asymptotic, as the floor allows.
        const int levels = p <= 2 ? 4 : 7;
        const double per_level = std::pow(ratio, p);
        // A case whose error grows with time but whose floor does not (a phase error against a
        // constant reference floor) gives a narrow window at high order: not clear of the floor
        // at the case's length, the row tries once more over four times the length.
        double dt0 = config.time.dt_s;
        // Not clear of the floor at the case's length, the row tries once more over four times
        // the length (a phase error grows with it, a constant floor does not).
        for (int attempt = 0; attempt < 2; ++attempt) {
          if (attempt > 0) {
            if (c.model_reference) break;
            horizon = 4.0 * t_end;
            expected_now = expected_values(c, horizon);
            row.dts.clear();
            row.errors.clear();
            row.floors.clear();
            row.rhs_per_step.clear();
            row.rhs_evaluations.clear();
            row.note.clear();
          }
          dt0 = config.time.dt_s;
          CaseRun r0 = run_at(dt0, s.options);
          // Coarsen while the third level would not stand clear of the floor: double the step
          // while the error grows at about the declared order (2^p, from one order below, as the
          // coarsest level may be nearly pre-asymptotic: the fit takes the finest levels, to one
          // and a half above, for steppers that converge faster than declared at coarse steps)
          // or from the floor, and stop at a failure or a pre-asymptotic jump.
          for (int grow = 0; grow < 8; ++grow) {
            // The third level's floor: its run has ratio² times the steps.
            const double floor3 = std::max(
                c.error_floor, c.floor_per_step * static_cast<double>(r0.steps) * ratio * ratio);
            const double need = 2.0 * kClear * floor3 * per_level * per_level;
            if (!(r0.error < need)) break;
            CaseRun coarser = run_at(2.0 * dt0, s.options);
            if (coarser.failed || !std::isfinite(coarser.error)) break;
            const bool from_floor = r0.error <= kClear * floor_of(r0);
            const double growth = coarser.error / r0.error;
            if (!from_floor &&
                (growth < std::pow(2.0, p - 1.0) || growth > std::pow(2.0, p + 1.5))) {
              break;
            }
            dt0 *= 2.0;
            r0 = std::move(coarser);
          }
          for (int level = 0; level < levels; ++level) {
            const double dt = dt0 / std::pow(ratio, level);
            const CaseRun r = level == 0 ? r0 : run_at(dt, s.options);
            record(dt, r, r.error);
          }
          // The slope over the finest four levels clear of the floor (three at least): the
          // finest are the most asymptotic, and a fourth averages out the scatter of a sup-norm
          // error (which step the maximum falls on).
          row.fitted = finest_levels(row.errors.size(), 4, clear);
          row.limit = p - order_margin(p);
          if (row.fitted.size() >= 3) break;
        }
        row.horizon_s = horizon;
        row.tested = row.fitted.size() >= 3;
        row.observed_order = row.tested ? fit_slope(row.dts, row.errors, row.fitted) : kNaN;
        row.pass = row.tested && row.observed_order >= row.limit;
        std::ostringstream why;
        if (row.tested) {
          why << "slope over the " << row.fitted.size() << " levels clear of the floor (levels "
              << fmt_num(ratio) << "x apart from dt " << fmt_num(dt0) << " s, over "
              << fmt_num(horizon) << " s, against the "
              << (row.reference == "model" ? "model's own solution" : row.reference)
              << ") >= " << fmt_num(row.limit);
        } else {
          why << "fewer than three levels clear of the floor from dt " << fmt_num(dt0)
              << " s, also over four times the case's length: order not measured";
        }
        row.reason = why.str();
      }
      if (!row.note.empty() && row.note.rfind("run failed", 0) == 0) row.pass = false;
      if (!overrun.empty()) {
        row.pass = false;
        row.note = overrun + (row.note.empty() ? "" : "; " + row.note);
      }
      rows.push_back(std::move(row));
    }
  }
  return rows;
}

std::vector<EnergyRow> energy_audit(const AuditOptions& options) {
  // A level's value is "in range" between 5 floors (see below) and 1e-2
  // (above it a non-symplectic method's drift over 50 periods saturates); at or above 1 (the
  // energy doubled, or a residual as large as the largest budget term), or a run that stopped,
  // it blew up.
  constexpr double kCeiling = 1e-2;
  constexpr double kBlowUp = 1.0;
  // A blow-up is predicted when the declared growth over the run is at least 50 %.
  constexpr double kPredictedBlowUp = 0.5;
  // An in-range level coarser than the fitted ones may lie at most this factor above the fitted
  // line: a pre-asymptotic level lies below it, an instability setting in above.
  constexpr double kAboveFit = 4.0;
  // Boundedness: a bounded energy error's running maximum only samples rarer peaks as the run
  // grows (measured: ≤ 1.02 from 50 to 200 periods), a secular one grows with it (linear: 4).
  constexpr double kBoundedGrowth = 1.25;
  std::vector<EnergyRow> rows;
  for (const AnalyticCase& c : analytic_cases()) {
    if (!selected(options.cases, c.name) || !c.energy_exclusion.empty()) continue;
    const cases::CaseConfig config = analytic_config(c);
    const double period = c.period_s(config);
    // At least 50 periods of the slowest oscillation; cases without one run their own length.
    const double t_end =
        period > 0.0 ? std::max(config.time.t_end_s, 50.0 * period) : config.time.t_end_s;
    const double omega = period > 0.0 ? 2.0 * 3.14159265358979323846 / period : 0.0;
    for (const auto& s : integrators::steppers()) {
      if (!selected(options.integrators, s.name)) continue;
      const auto stepper = s.make({});
      const integrators::StepperTraits traits = stepper->traits();
      if (traits.adaptive) continue;  // driven by tolerance, not dt: in the convergence audit
      // The energy's order: the trajectory's, or the synchronised state's where it is higher.
      const int p = traits.energy_order_for(c.position_forces_only);
      double (*growth)(double) =
          c.oscillation == Oscillation::elastic    ? traits.elastic_energy_growth
          : c.oscillation == Oscillation::inertial ? traits.inertial_energy_growth
                                                   : nullptr;
      // The declared growth of the energy over a run of t_run at dt: |R(i ω dt)|^(2N) − 1.
      const auto predicted = [&](double dt, double t_run) {
        if (growth == nullptr || omega <= 0.0) return kNaN;
        return std::expm1(std::ceil(t_run / dt) * std::log(growth(omega * dt)));
      };
      std::string overrun;  // the first level whose multistep evaluation count is off
      const auto value_at = [&](double dt, double t_run, std::vector<double> checkpoints = {}) {
        // Non-smooth cases: the largest value over four step lengths within 4 % of dt (where
        // the touch falls in its step sets the error; see the convergence audit).
        return worst_run(
            c.smooth ? 1 : 4,
            [&](int j) {
              RunSettings rs;
              rs.integrator = std::string(s.name);
              rs.dt_s = dt * (1.0 + 0.013 * j);
              rs.t_end_s = t_run;
              rs.record_trace = false;
              rs.compute_error = false;
              rs.drift_checkpoints_s = checkpoints;
              CaseRun r = run_analytic(c, rs);
              if (overrun.empty()) overrun = multistep_overrun(traits, r);
              return r;
            },
            [&](const CaseRun& r) {
              const double x = c.conservative
                                   ? r.max_rel_energy_drift
                                   : r.max_abs_residual_J / std::max(r.budget_scale_J, 1e-300);
              return r.failed || !std::isfinite(x) ? std::numeric_limits<double>::infinity() : x;
            });
      };
      EnergyRow row;
      row.case_name = c.name;
      row.integrator = s.name;
      row.kind = c.conservative ? "drift" : "budget";
      row.conservative = c.conservative;
      row.periods = period > 0.0 ? t_end / period : 0.0;
      row.t_end_s = t_end;
      row.declared_order = p;
      row.limit =
          c.smooth ? p - order_margin(p) : std::min(p, c.nonsmooth_order) - kNonSmoothMargin;
      // In range from 5 floors: a floor's share makes a finer value larger, which lowers the
      // measured order (at most log2(1.2) = 0.26 for a pair), so it can fail a row, never pass
      // one; and energy errors often fall faster than declared (rk4 on bond-damped: 2^7.7
      // from dt 0.4 to 0.2 s), leaving few levels above the floor.
      const double floor = 5.0 * c.energy_floor;
      // A stepper that declares the case's flow exact keeps its energy to the floor.
      if ((traits.exact_flows & c.exact_flow) != 0) {
        row.kind = "exact";
        bool ok = true;
        for (int level = 0; level < 4; ++level) {
          const double dt = config.time.dt_s * std::pow(4.0, 2 - level);
          auto [v, r] = value_at(dt, t_end);
          row.dts.push_back(dt);
          row.values.push_back(v);
          row.predicted.push_back(kNaN);
          row.rhs_per_step.push_back(rhs_per_step(r));
          row.level_status.push_back(v <= floor ? "floor" : "above the floor");
          ok = ok && v <= floor;
        }
        row.dt_s = row.dts.front();
        row.value = row.values.front();
        row.observed_order = kNaN;
        row.limit = kNaN;
        row.tested = true;
        row.pass = ok && overrun.empty();
        row.reason = "the stepper declares this flow exact: every value within 5 floors (" +
                     fmt_num(floor) + "), 16 dt .. dt/4";
        if (!overrun.empty()) row.note = overrun;
        rows.push_back(std::move(row));
        continue;
      }
      // The order the values must fall at, and the band a doubling of dt may grow them by while
      // the audit coarsens (beyond it the coarser step is outside the asymptotic range: e.g. a
      // step past friction-stop's relaxation time τ).
      const int p_eff = c.smooth ? p : std::min(p, c.nonsmooth_order);
      // This stepper's range: coarsen the case's dt (at most 6 doublings) while the value stays
      // below the ceiling and the third level (two halvings on) would be under 10 floors.
      double dt0 = config.time.dt_s;
      auto first = value_at(dt0, t_end);
      for (int grow = 0; grow < 6; ++grow) {
        if (!(first.first < 2.0 * floor * std::pow(4.0, p))) break;
        auto coarser = value_at(2.0 * dt0, t_end);
        if (!(coarser.first < kCeiling)) break;
        if (first.first > floor && coarser.first > std::pow(2.0, p_eff + 1.5) * first.first) break;
        dt0 *= 2.0;
        first = std::move(coarser);
      }
      row.dt_s = dt0;
      // Five levels dt0 .. dt0/16, and up to three finer while fewer than two lie in range, or
      // three with the finest still above the ceiling (a low-order stepper's pre-asymptotic
      // range).
      int levels = 0;
      bool any_failure = false;
      for (int level = 0; level < 8; ++level) {
        if (level >= 5) {
          int in = 0;
          for (double v : row.values) in += v > floor && v < kCeiling;
          const double finest = row.values.back();
          if (in >= 3 || (in >= 2 && finest < kCeiling) || !(finest > floor && finest < kBlowUp))
            break;
        }
        const double dt = dt0 / std::pow(2.0, level);
        auto [v, r] = level == 0 ? std::move(first) : value_at(dt, t_end);
        row.dts.push_back(dt);
        row.values.push_back(v);
        row.predicted.push_back(predicted(dt, t_end));
        row.rhs_per_step.push_back(rhs_per_step(r));
        if (r.failed && row.note.empty())
          row.note = "stopped at dt " + fmt_num(dt) + ": " + r.failure;
        any_failure = any_failure || r.failed;
        ++levels;
      }
      const int kLevels = levels;
      row.value = row.values.front();
      const auto in_range = [&](int k) {
        return row.values[k] > floor && row.values[k] < kCeiling;
      };
      // Where the stepper declares its growth on the case's oscillation and that predicts more
      // than the ceiling, the level is compared with the prediction: log(1 + value) within a
      // factor 2 of log(1 + predicted) (the estimate is the linear oscillator's; the case is
      // that oscillator up to the bond law's small nonlinearity, and half the bond pair's
      // energy is the drift of its centre of mass, which halves the relative growth).
      const auto as_predicted = [&](int k) {
        const double pr = row.predicted[k];
        if (!(pr >= kCeiling)) return false;
        // A budget residual is not the energy's growth: damping slows the growth the undamped
        // estimate predicts, which then only bounds it.
        if (!c.conservative) return true;
        const double lv = std::isfinite(row.values[k]) ? std::log1p(row.values[k])
                                                       : std::numeric_limits<double>::infinity();
        const double lp = std::log1p(pr);
        return lv >= 0.5 * lp && (lv <= 2.0 * lp || pr >= kPredictedBlowUp * 1e3);
      };
      // Fit over the finest three in-range levels; the rest are classified and checked.
      row.fitted = finest_levels(row.values.size(), 3, in_range);
      row.observed_order =
          row.fitted.size() >= 2 ? fit_slope(row.dts, row.values, row.fitted) : kNaN;
      bool ok = true;
      int unstable = 0;
      std::ostringstream why;
      for (int k = 0; k < kLevels; ++k) {
        const double v = row.values[k];
        const bool fitted = std::find(row.fitted.begin(), row.fitted.end(), k) != row.fitted.end();
        std::string status;
        if (as_predicted(k) && !fitted) {
          status = "unstable (as predicted)";
          ++unstable;
        } else if (!(v < kBlowUp)) {
          status = "blew up";
          ok = false;
          why << "blew up at dt " << fmt_num(row.dts[k])
              << (std::isnan(row.predicted[k])
                      ? " with no declared instability; "
                      : " beyond its declared growth " + fmt_num(row.predicted[k]) + "; ");
        } else if (fitted) {
          status = "tested";
        } else if (in_range(k)) {
          // Coarser than the fitted levels: at most kAboveFit above the fitted line.
          const int f = row.fitted.empty() ? -1 : row.fitted.front();
          const double line =
              f < 0 || std::isnan(row.observed_order)
                  ? kNaN
                  : row.values[f] * std::pow(row.dts[k] / row.dts[f], row.observed_order);
          status = "tested (above the fit)";
          if (std::isfinite(line) && v > kAboveFit * line) {
            ok = false;
            why << "dt " << fmt_num(row.dts[k]) << ": " << fmt_num(v) << " is " << fmt_num(v / line)
                << "x the fitted line; ";
          } else {
            status = "tested (against the fit)";
          }
        } else if (v <= floor) {
          status = "floor";
        } else {
          // Between the ceiling and a blow-up: pre-asymptotic, allowed only coarser than every
          // tested level (a finer level above the ceiling is a drift that grows as dt falls).
          status = "pre-asymptotic";
          for (int f : row.fitted) {
            if (f < k) {
              ok = false;
              why << "dt " << fmt_num(row.dts[k]) << ": " << fmt_num(v)
                  << " above the ceiling, finer than a tested level; ";
            }
          }
        }
        row.level_status.push_back(status);
      }
      const int floors =
          static_cast<int>(std::count(row.level_status.begin(), row.level_status.end(), "floor"));
      if (row.fitted.size() >= 2) {
        row.tested = true;
        ok = ok && row.observed_order >= row.limit;
        why << (c.smooth ? "" : std::string(c.nonsmooth_reason) + "; ") << "order "
            << fmt_num(row.observed_order) << " over " << row.fitted.size()
            << " in-range levels from dt " << fmt_num(row.dts[row.fitted.front()])
            << " s, must reach " << fmt_num(row.limit);
        if (unstable > 0) why << "; coarser levels unstable as the declared growth predicts";
      } else if (unstable > 0 && unstable + floors == kLevels) {
        row.tested = true;
        why << "unstable at every level as its declared growth |R(i w dt)|^2N predicts (log(1 + "
               "value) within a factor 2 of the prediction)";
      } else {
        row.tested = false;
        ok = false;
        why << "fewer than two levels in range (" << fmt_num(floor) << " .. " << fmt_num(kCeiling)
            << "): order not tested";
      }
      (void)any_failure;
      row.pass = ok;
      row.reason = why.str();
      if (!overrun.empty()) {
        row.pass = false;
        row.note = overrun + (row.note.empty() ? "" : "; " + row.note);
      }
      // --quick: boundedness on bond-oscillation only (the 200-period runs are most of the cost).
      const bool hamiltonian = c.hamiltonian() && period > 0.0 &&
                               (!options.quick || c.name == "verify-bond-oscillation");
      // The boundedness row runs at the coarsest level whose value lies below the ceiling.
      double dt_b = 0.0;
      for (int k = 0; k < kLevels && dt_b == 0.0; ++k) {
        if (row.values[k] < kCeiling && row.values[k] > floor) dt_b = row.dts[k];
      }
      rows.push_back(std::move(row));
      if (!hamiltonian) continue;
      EnergyRow b;
      b.case_name = c.name;
      b.integrator = s.name;
      b.kind = "boundedness";
      b.conservative = true;
      b.declared_order = p;
      b.periods = 200.0;
      b.t_end_s = 200.0 * period;
      b.checkpoint_periods = {50.0, 100.0, 200.0};
      std::ostringstream bw;
      if (dt_b == 0.0) {
        // Every level blew up or sat at the floor: run at the case's dt and classify that.
        dt_b = config.time.dt_s;
      }
      b.dt_s = dt_b;
      auto [v, r] = value_at(dt_b, b.t_end_s, {50.0 * period, 100.0 * period, 200.0 * period});
      b.checkpoint_drift = r.drift_at_checkpoints;
      b.value = v;
      b.rhs_per_step.push_back(rhs_per_step(r));
      const double pred = predicted(dt_b, b.t_end_s);
      b.predicted.push_back(pred);
      const double d50 = b.checkpoint_drift[0], d200 = b.checkpoint_drift[2];
      if (!(d200 < kBlowUp)) {
        b.classification = "unstable";
        b.tested = true;
        b.pass = pred >= kPredictedBlowUp;
        bw << "blew up within 200 periods at dt " << fmt_num(dt_b)
           << (b.pass ? " as its declared growth predicts" : " with no declared instability");
      } else if (!(d50 > floor)) {
        b.classification = "floor";
        b.tested = false;
        b.pass = false;
        bw << "drift after 50 periods " << fmt_num(d50) << " at the floor: not classified";
      } else {
        const double g = d200 / d50;
        b.classification = g <= kBoundedGrowth ? "bounded" : "secular";
        b.tested = true;
        b.pass = !traits.symplectic || b.classification == "bounded";
        bw << "drift at 50/100/200 periods " << fmt_num(d50) << " / "
           << fmt_num(b.checkpoint_drift[1]) << " / " << fmt_num(d200) << " (growth " << fmt_num(g)
           << "; bounded <= " << fmt_num(kBoundedGrowth) << ")"
           << (traits.symplectic ? "; declared symplectic: must be bounded" : "");
      }
      b.limit = kBoundedGrowth;
      b.reason = bw.str();
      if (r.failed) b.note = "stopped: " + r.failure;
      rows.push_back(std::move(b));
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

nlohmann::json number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json numbers(const std::vector<double>& v) {
  nlohmann::json out = nlohmann::json::array();
  for (double x : v) out.push_back(number(x));
  return out;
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
  md << "# Convergence audit\n\nEvery row says what it tested (kind) and whether it could "
        "(tested); a row that could not be tested fails. order: the stepper's own dt range, "
        "levels 2 (order <= 2) or 4^(1/p) apart, the slope of log(error) over the finest four "
        "levels 10 floors clear of the round-off floor must reach the declared order − 0.2 "
        "(+0.125 per order above 4: 7.3 at order 8). exact: the stepper declares the case's flow "
        "exact; every error within 10 floors from 16 dt to dt/4. non-smooth: the order the case "
        "limits a stepper to, min(p, 2) − 0.4, against the model's own solution. tolerance: "
        "adaptive, no step cap, rtol 1e-2 .. 1e-10 (atol 1e-6 rtol, atol_energy_J 1e8 J rtol); the "
        "slope against rtol over "
        "four decades clear of the floor must lie in [0.7, 1.3]. docs/verification.md "
        "\"Audits\".\n\n";
  md << "| case | integrator | kind | declared | expected | observed | limit | tested | result | "
        "dt (or rtol) | error | floor | RHS/step | reason |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const ConvergenceRow& r : rows) {
    all = all && r.pass;
    nlohmann::json e = {{"case", r.case_name},
                        {"integrator", r.integrator},
                        {"kind", r.kind},
                        {"declared_order", r.declared_order},
                        {"expected_order", r.expected_order},
                        {"observed_order", number(r.observed_order)},
                        {"limit", number(r.limit)},
                        {"limit_high", r.adaptive ? number(r.limit_high) : nlohmann::json(nullptr)},
                        {"errors", numbers(r.errors)},
                        {"floors", numbers(r.floors)},
                        {"dts", r.dts},
                        {"tolerances", r.tolerances},
                        {"horizon_s", r.horizon_s},
                        {"reference", r.reference},
                        {"fitted", r.fitted},
                        {"rhs_per_step", numbers(r.rhs_per_step)},
                        {"rhs_evaluations", r.rhs_evaluations},
                        {"error_unit", r.error_unit},
                        {"smooth", r.smooth},
                        {"adaptive", r.adaptive},
                        {"tested", r.tested},
                        {"pass", r.pass},
                        {"reason", r.reason},
                        {"note", r.note}};
    j.push_back(e);
    for (std::size_t k = 0; k < r.errors.size(); ++k) {
      const double abscissa = r.adaptive ? r.tolerances[k] : r.dts[k];
      const bool fit =
          std::find(r.fitted.begin(), r.fitted.end(), static_cast<int>(k)) != r.fitted.end();
      if (k == 0) {
        md << "| " << r.case_name << " | " << r.integrator << " | " << r.kind << " | "
           << r.declared_order << " | " << r.expected_order << " | " << fmt(r.observed_order)
           << " | " << fmt(r.limit) << (r.adaptive ? " .. " + fmt(r.limit_high) : "") << " | "
           << (r.tested ? "yes" : "**no**") << " | " << (r.pass ? "pass" : "**FAIL**") << " | ";
      } else {
        md << "| | | | | | | | | | ";
      }
      md << fmt(abscissa) << (fit ? " *" : "") << " | " << fmt(r.errors[k]) << " " << r.error_unit
         << " | " << fmt(r.floors[k]) << " | " << fmt(r.rhs_per_step[k], 6) << " | "
         << (k == 0 ? r.reason + (r.note.empty() ? "" : " — " + r.note) : "") << " |\n";
    }
  }
  md << "\n* the levels the slope was fitted over.\n";
  // Work–precision: RHS evaluations against error, adaptive rows and fixed-step RK4, per smooth
  // case (the same runs as the rows above).
  nlohmann::json wp = nlohmann::json::array();
  std::ostringstream wmd;
  wmd << "\n## Work–precision\n\nRHS evaluations of the whole run against its error, per "
         "smooth case: the adaptive steppers (rtol 1e-2 .. 1e-10, no step cap) and fixed-step "
         "RK4 (odeint-rk4, its convergence levels).\n\n| case | integrator | (RHS evaluations, "
         "error) |\n|---|---|---|\n";
  for (const ConvergenceRow& r : rows) {
    if (!r.smooth || !(r.adaptive || r.integrator == "odeint-rk4")) continue;
    nlohmann::json pts = nlohmann::json::array();
    std::string text;
    for (std::size_t k = 0; k < r.errors.size(); ++k) {
      pts.push_back({{"rhs_evaluations", r.rhs_evaluations[k]},
                     {"error", number(r.errors[k])},
                     {r.adaptive ? "rtol" : "dt_s", r.adaptive ? r.tolerances[k] : r.dts[k]}});
      text += (text.empty() ? "" : ", ") + std::string("(") + std::to_string(r.rhs_evaluations[k]) +
              ", " + fmt(r.errors[k]) + ")";
    }
    wp.push_back({{"case", r.case_name},
                  {"integrator", r.integrator},
                  {"error_unit", r.error_unit},
                  {"points", pts}});
    wmd << "| " << r.case_name << " | " << r.integrator << " | " << text << " |\n";
  }
  write_text(dir / "convergence.json", j.dump(2) + "\n");
  write_text(dir / "work_precision.json", wp.dump(2) + "\n");
  write_text(dir / "convergence.md", md.str() + wmd.str());
  return all;
}

bool write_energy(const std::vector<EnergyRow>& rows, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  nlohmann::json j = nlohmann::json::array();
  bool all = true;
  std::ostringstream md;
  md << "# Energy audit\n\ndrift: conservative cases, largest relative drift of the total "
        "energy over the run (at least 50 periods where the case oscillates); budget: "
        "dissipative cases, largest budget residual relative to the largest budget term. Five "
        "levels from the stepper's own dt (coarsened while the values sit at the floor), each "
        "classified: tested (in range 5 floors .. 1e-2; the order over the finest three must "
        "reach the declared one − 0.2, coarser ones may not exceed 4x the fitted line), floor, "
        "pre-asymptotic (1e-2 .. 1, only coarser than every tested level), unstable "
        "(predicted): a blow-up (≥ 1 or a stopped run) the stepper's declared growth |R(iωdt)|^2N "
        "predicts, blew up: one it does not, which fails. boundedness: Hamiltonian cases, drift "
        "after 50/100/200 periods; bounded when it grows at most 1.25x from 50 to 200, which a "
        "symplectic stepper must be. docs/verification.md \"Audits\".\n\n";
  md << "| case | integrator | kind | dt (s) | values (dt, dt/2, ...) | levels | order | limit | "
        "tested | result | RHS/step | reason |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const EnergyRow& r : rows) {
    all = all && r.pass;
    j.push_back({{"case", r.case_name},
                 {"integrator", r.integrator},
                 {"kind", r.kind},
                 {"conservative", r.conservative},
                 {"periods", r.periods},
                 {"dt_s", r.dt_s},
                 {"t_end_s", r.t_end_s},
                 {"declared_order", r.declared_order},
                 {"dts", r.dts},
                 {"values", numbers(r.values)},
                 {"predicted_growth", numbers(r.predicted)},
                 {"level_status", r.level_status},
                 {"fitted", r.fitted},
                 {"value", number(r.value)},
                 {"observed_order", number(r.observed_order)},
                 {"limit", number(r.limit)},
                 {"checkpoint_periods", r.checkpoint_periods},
                 {"checkpoint_drift", numbers(r.checkpoint_drift)},
                 {"classification", r.classification},
                 {"rhs_per_step", numbers(r.rhs_per_step)},
                 {"tested", r.tested},
                 {"pass", r.pass},
                 {"reason", r.reason},
                 {"note", r.note}});
    std::string values, status, per_step;
    const std::vector<double>& shown = r.kind == "boundedness" ? r.checkpoint_drift : r.values;
    for (double v : shown) values += (values.empty() ? "" : " ") + fmt(v);
    for (const auto& x : r.level_status) status += (status.empty() ? "" : ", ") + x;
    if (r.kind == "boundedness") status = r.classification + " (50/100/200 periods)";
    for (double v : r.rhs_per_step) per_step += (per_step.empty() ? "" : " ") + fmt(v, 6);
    md << "| " << r.case_name << " | " << r.integrator << " | " << r.kind << " | " << fmt(r.dt_s)
       << " | " << values << " | " << status << " | " << fmt(r.observed_order) << " | "
       << fmt(r.limit) << " | " << (r.tested ? "yes" : "**no**") << " | "
       << (r.pass ? "pass" : "**FAIL**") << " | " << per_step << " | " << r.reason
       << (r.note.empty() ? "" : " — " + r.note) << " |\n";
  }
  write_text(dir / "energy.json", j.dump(2) + "\n");
  write_text(dir / "energy.md", md.str());
  return all;
}

}  // namespace qusi::verification
