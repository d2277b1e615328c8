#include "app/runner.hpp"

#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "core/model/contact_check.hpp"
#include "core/model/errors.hpp"
#include "core/model/parallel.hpp"
#include "core/model/run_output.hpp"
#include "integrators/driver.hpp"
#include "integrators/registry.hpp"

namespace qusi::app {

namespace {

std::atomic<bool> g_interrupted{false};

extern "C" void on_stop_signal(int) {
  g_interrupted.store(true);
}

// For the duration of a run: SIGINT (Ctrl-C), SIGTERM (kill, a batch system's time limit) and
// SIGHUP end the run cleanly at the end of the current step, with the state at that step saved.
class InterruptGuard {
 public:
  InterruptGuard() {
    g_interrupted.store(false);
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    for (std::size_t k = 0; k < kStop.size(); ++k) sigaction(kStop[k], &sa, &previous_[k]);
  }
  ~InterruptGuard() {
    for (std::size_t k = 0; k < kStop.size(); ++k) sigaction(kStop[k], &previous_[k], nullptr);
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

 private:
  static constexpr std::array<int, 3> kStop = {SIGINT, SIGTERM, SIGHUP};
  std::array<struct sigaction, 3> previous_{};
};

class Progress {
 public:
  Progress(bool on, double t0, double t_end) : on_(on), t0_(t0), t_end_(t_end) {
    start_ = last_ = std::chrono::steady_clock::now();
  }
  void update(std::int64_t steps, double t) {
    if (!on_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(200) && t < t_end_) return;
    last_ = now;
    const double wall = std::chrono::duration<double>(now - start_).count();
    const double frac = (t - t0_) / (t_end_ - t0_);
    const double rate = wall > 0 ? static_cast<double>(steps - first_steps_) / wall : 0.0;
    const double eta = frac > 0 ? wall * (1.0 - frac) / frac : 0.0;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(std::round(frac * kWidth));
    std::fprintf(stderr, "\r[%.*s%*s] %5.1f%%  t = %.6g s  %.3g steps/s  ETA %.0f s ", filled,
                 "##############################", kWidth - filled, "", 100.0 * frac, t, rate, eta);
    std::fflush(stderr);
  }
  void set_first(std::int64_t s) { first_steps_ = s; }
  void finish() {
    if (on_) std::fprintf(stderr, "\n");
  }

 private:
  bool on_;
  double t0_, t_end_;
  std::int64_t first_steps_ = 0;
  std::chrono::steady_clock::time_point start_, last_;
};

// Saves frames and energy rows at their intervals; stops on SIGINT.
class Recorder final : public integrators::StepObserver {
 public:
  Recorder(model::WorldDynamics& dyn, integrators::Stepper& stepper, model::RunWriter* writer,
           double frame_interval, double energy_interval, double dt, double e0, Progress& progress,
           RunSummary& summary, const cases::ChecksConfig& checks)
      : checks_(checks),
        cap_time_s_(dyn.world().cap_time_s()),
        dyn_(dyn),
        stepper_(stepper),
        writer_(writer),
        frame_interval_(frame_interval),
        energy_interval_(energy_interval),
        dt_(dt),
        e0_(e0),
        progress_(progress),
        summary_(summary) {}

  bool on_step(std::int64_t step, double t, const model::Vector& y,
               const model::StepReport& /*report*/) override {
    last_step_ = step;
    last_t_ = t;
    if (!watch(t)) return false;
    if (due(t, energy_interval_, next_energy_)) record_energy(step, t, y);
    if (writer_ && frame_interval_ > 0.0 && due(t, frame_interval_, next_frame_)) {
      writer_->write_frame(step, t, y, dyn_, stepper_.save_state());
      last_frame_step_ = step;
    }
    progress_.update(step, t);
    if (on_step_) on_step_(dyn_, t, y);
    if (g_interrupted.load()) {
      summary_.interrupted = true;
      return false;
    }
    return true;
  }

  // A fault found at the end of a step (containment): y holds that step's state, which the
  // stop frame saves under its own step and time.
  void on_fault_step(std::int64_t step, double t, const model::Vector& /*y*/) override {
    last_step_ = step;
    last_t_ = t;
  }

  // The watchdog (issue 11): the contacts as after_step left them, against the step. Returns
  // false when strict mode stops the run.
  bool watch(double t) {
    const model::ContactHealth& h = dyn_.health();
    summary_.mean_overlap_fraction = h.mean_overlap_fraction;
    if (h.max_overlap_fraction > summary_.max_overlap_fraction) {
      summary_.max_overlap_fraction = h.max_overlap_fraction;
      summary_.max_overlap_t_s = t;
      summary_.max_overlap_i = h.deepest_i;
      summary_.max_overlap_j = h.deepest_j;
    }
    if (h.stiffness_rate2 > 0.0) {
      summary_.live_dt_limit_s =
          std::min(summary_.live_dt_limit_s, 1.0 / std::sqrt(h.stiffness_rate2));
    }
    // An adaptive stepper chooses steps below dt itself; the limits are for fixed steps.
    if (stepper_.traits().adaptive) return true;
    std::ostringstream msg;
    if (!stiffness_warned_ && h.stiffness_rate2 * dt_ * dt_ > 1.0) {
      stiffness_warned_ = true;
      msg << "at t = " << t << " s the contact between elements " << h.stiffest_i << " and "
          << h.stiffest_j << " has omega = " << std::sqrt(h.stiffness_rate2)
          << " rad/s, so dt = " << dt_
          << " s exceeds the stiffness limit 1/omega = " << 1.0 / std::sqrt(h.stiffness_rate2)
          << " s that the run was admitted under (collision stiffness grows with the overlap's "
             "chord); lower time.dt_s, or use an adaptive integrator (arkode-erk-adaptive)";
    } else if (!relaxation_warned_ && h.max_dissipative_contacts > 0 &&
               dt_ * h.max_dissipative_contacts > 2.0 * cap_time_s_) {
      relaxation_warned_ = true;
      msg << "at t = " << t << " s an element has " << h.max_dissipative_contacts
          << " touching contacts with friction or damping, each relaxing at 1/tau (tau = "
          << cap_time_s_ << " s, eq 21-23), and dt = " << dt_
          << " s exceeds the explicit limit 2 tau / n = "
          << 2.0 * cap_time_s_ / h.max_dissipative_contacts
          << " s (sticking contacts chatter and the friction loss is meaningless); raise "
             "collision.cap_time_s (0 gives 4 dt) or lower time.dt_s";
    }
    if (!msg.str().empty()) {
      summary_.warnings.push_back(msg.str());
      if (checks_.strict) {
        summary_.checks_failed = true;
        summary_.stop_reason = msg.str();
        return false;
      }
    }
    return true;
  }

  void record_energy(std::int64_t step, double t, const model::Vector& y) {
    const RowEnergies r = row_energies(dyn_, stepper_, t, y, dt_);
    const model::EnergySnapshot& e = r.sync;
    const double residual = (e.total_J() - e0_) - e.inputs_J() + e.losses_J();
    summary_.max_abs_residual_J = std::max(summary_.max_abs_residual_J, std::abs(residual));
    summary_.final = e;
    if (writer_) writer_->write_energy(step, t, e, residual, r.total_raw_J);
    last_energy_step_ = step;
  }

  // Output times are whole multiples of the interval, so a restarted run saves at the same times.
  bool due(double t, double interval, double& next) const {
    if (interval <= 0.0) return true;
    if (next < 0.0) next = (std::floor(t / interval + 1e-9) + 1.0) * interval;
    if (t + 1e-9 * dt_ < next) return false;
    next = (std::floor(t / interval + 1e-9) + 1.0) * interval;
    return true;
  }
  void set_hook(const StepHook& f) { on_step_ = f; }
  void start_at(double t) {
    next_frame_ = (std::floor(t / frame_interval_ + 1e-9) + 1.0) * frame_interval_;
    next_energy_ = energy_interval_ > 0
                       ? (std::floor(t / energy_interval_ + 1e-9) + 1.0) * energy_interval_
                       : 0;
  }
  std::int64_t last_step_ = -1, last_frame_step_ = -1, last_energy_step_ = -1;
  double last_t_ = 0.0;

 private:
  const cases::ChecksConfig& checks_;
  const double cap_time_s_;  ///< τ of eq 21-23 in force, for the friction-relaxation check
  bool stiffness_warned_ = false, relaxation_warned_ = false;
  model::WorldDynamics& dyn_;
  integrators::Stepper& stepper_;
  model::RunWriter* writer_;
  double frame_interval_, energy_interval_, dt_, e0_;
  double next_frame_ = -1.0, next_energy_ = -1.0;
  Progress& progress_;
  RunSummary& summary_;
  StepHook on_step_;
};

}  // namespace

std::string run_summary_text(const std::string& case_name, const RunSummary& s) {
  std::ostringstream out;
  out << "case " << case_name << ": " << s.steps << " steps to t = " << s.t_end_s << " s with "
      << s.integrator << " in " << std::setprecision(3) << s.wall_s << " s ("
      << (s.wall_s > 0 ? static_cast<double>(s.steps) / s.wall_s : 0.0) << " steps/s, "
      << model::thread_count() << " threads)\n"
      << "  output " << s.output.string() << " (" << s.frames << " frames); bonds "
      << s.bonds_initial << " -> " << s.bonds_final << "\n"
      << "  energy budget: max |residual| = " << s.max_abs_residual_J << " J ("
      << s.residual_fraction << " of the largest budget term)\n"
      << "  contacts: largest overlap " << 100.0 * s.max_overlap_fraction
      << " % of the smaller element (mean at the end " << 100.0 * s.mean_overlap_fraction << " %)";
  if (std::isfinite(s.live_dt_limit_s)) {
    out << "; stiffness limit 1/omega from the live contacts " << s.live_dt_limit_s
        << " s (at the start " << s.dt_limit_s << " s)";
  }
  out << "\n";
  if (!s.diagnostics.empty()) {
    out << "  diagnostics (" << s.output.string() << ":/diagnostics):";
    for (const auto& [name, value] : s.diagnostics) out << " " << name << " = " << value;
    out << "\n";
  }
  return out.str();
}

double largest_budget_term_J(const RunSummary& s) {
  return std::max({std::abs(s.initial.total_J()), std::abs(s.final.total_J()), s.final.inputs_J(),
                   s.final.losses_J(), 1e-300});
}

namespace {

// The end-of-run checks: the energy budget and the deepest overlap.
void check_summary(const cases::ChecksConfig& checks, RunSummary& s) {
  s.residual_fraction = s.max_abs_residual_J / largest_budget_term_J(s);
  if (s.residual_fraction > checks.budget_tolerance) {
    std::ostringstream msg;
    msg << "the energy budget does not close: max |residual| = " << s.max_abs_residual_J << " J is "
        << s.residual_fraction << " of the largest budget term (checks."
        << "budget_tolerance = " << checks.budget_tolerance
        << "), so the run's energies and dissipation are not to be trusted; try a smaller "
           "time.dt_s, a higher-order or adaptive integrator (lie-rk4, arkode-erk-adaptive), "
           "or, if friction dominates the losses, a longer collision.cap_time_s";
    s.warnings.push_back(msg.str());
  }
  if (s.max_overlap_fraction > checks.overlap_tolerance) {
    std::ostringstream msg;
    msg << "at t = " << s.max_overlap_t_s << " s elements " << s.max_overlap_i << " and "
        << s.max_overlap_j << " overlap by " << 100.0 * s.max_overlap_fraction
        << " % of the smaller element's area (checks.overlap_tolerance = "
        << 100.0 * checks.overlap_tolerance
        << " %): the contact is too soft for the load, or the step too long for it; lower "
           "time.dt_s, or check the forcing and the elements' Young's modulus";
    s.warnings.push_back(msg.str());
  }
  if (checks.strict && !s.warnings.empty()) s.checks_failed = true;
}

}  // namespace

RowEnergies row_energies(model::WorldDynamics& dyn, const integrators::Stepper& stepper, double t,
                         const model::Vector& y, double dt) {
  const model::EnergySnapshot raw = dyn.energies(t, y);
  if (!stepper.traits().staggered_velocity) return {raw, raw.total_J()};
  model::Vector ys = y;
  stepper.synchronise(dyn, ys, t, dt);
  return {dyn.energies(t, ys), raw.total_J()};
}

void check_step_length(const std::string& source, double dt, const model::World& world,
                       const integrators::Stepper& stepper, bool force_dt) {
  const double limit = stiffness_dt_limit(world);
  if (stepper.traits().adaptive || dt <= limit || force_dt) return;
  std::ostringstream msg;
  msg << source << ": time.dt_s = " << dt
      << " s exceeds the stiffness limit 1/omega_max = " << limit
      << " s (omega_max from the stiffest bond or contact; the text's scheme is unstable "
         "above 2/omega_max); lower dt, or pass --force-dt (time.force_dt = true) to run anyway";
  throw InputError(msg.str());
}

double stiffness_dt_limit(const model::World& world) {
  const double w2 = world.max_stiffness_rate2();
  return w2 > 0.0 ? 1.0 / std::sqrt(w2) : std::numeric_limits<double>::infinity();
}

RunSummary run_case(const cases::CaseConfig& config_in, const RunOptions& options) {
  cases::CaseConfig config = config_in;
  if (options.integrator) config.time.integrator = *options.integrator;
  if (options.dt_s) config.time.dt_s = *options.dt_s;
  if (options.t_end_s) config.time.t_end_s = *options.t_end_s;
  if (options.output) config.output.file = *options.output;
  const double dt = config.time.dt_s;
  if (!(dt > 0.0) || !std::isfinite(dt)) throw InputError("dt must be a finite number > 0 s");
  if (!(config.time.t_end_s > 0.0)) throw InputError("t_end must be a finite number > 0 s");

  // Signals are handled from before the output file exists (see InterruptGuard).
  InterruptGuard guard;
  // Everything that can be refused is checked before the output file is created.
  model::World world(cases::make_world_spec(config));
  std::unique_ptr<integrators::Stepper> stepper =
      integrators::make_stepper(config.time.integrator, config.time.integrator_options);
  // The options in force, defaults filled in, are what /params records.
  for (const auto& [key, value] : stepper->options())
    config.time.integrator_options.emplace(key, value);
  RunSummary summary;
  summary.integrator = config.time.integrator;
  summary.dt_limit_s = stiffness_dt_limit(world);
  // An adaptive stepper's dt is only a cap on steps it chooses itself (the live check below
  // exempts it too), and dt = t_end, no cap at all, is how its tolerance alone sets the step.
  check_step_length(config.source.string(), dt, world, *stepper,
                    options.force_dt || config.time.force_dt);
  model::WorldDynamics dyn(world);
  model::Vector y = world.initial_state();
  double t0 = 0.0;
  std::int64_t step0 = 0;
  std::unique_ptr<model::RunWriter> writer;
  double e0 = 0.0;
  summary.bonds_initial = static_cast<int>(world.bonds().size());
  if (options.restart) {
    const model::RestartPoint r = model::read_restart(*options.restart, options.restart_frame);
    if (r.y.size() != y.size()) {
      throw InputError(options.restart->string() + ": the saved state does not match this case (" +
                       std::to_string(r.y.size()) + " values, the case needs " +
                       std::to_string(y.size()) + ")");
    }
    // Within rounding of t_end there is nothing left to run (the driver's own slack).
    if (config.time.t_end_s - r.t_s <= 1e-9 * dt) {
      std::ostringstream msg;
      msg << options.restart->string() << ": frame " << r.frame << " is at t = " << r.t_s
          << " s, and the run ends at t_end = " << config.time.t_end_s
          << " s; nothing to continue (give a later --t-end, or an earlier --frame)";
      throw InputError(msg.str());
    }
    try {
      world.restore_contacts(r.bonds, r.memory, r.damage_loss_J, r.t_s, r.y);
      stepper->restore_state(r.stepper_state);
    } catch (const std::invalid_argument& e) {
      throw InputError(options.restart->string() + ": frame " + std::to_string(r.frame) +
                       ": restart data that this case cannot take: " + e.what());
    }
    if (!stepper->restored_state_fits(y.size())) {
      throw InputError(options.restart->string() + ": /restart/stepper of frame " +
                       std::to_string(r.frame) + " holds history for another state size than " +
                       std::to_string(y.size()) + " (this case with " + stepper->name().data() +
                       ")");
    }
    y = r.y;
    t0 = r.t_s;
    step0 = r.step;
    const model::EnergySeries es = model::read_energy(*options.restart);
    if (es.format_version < 4) {
      // Its total_J rows, E(0) among them, are of the state as stepped, not synchronised.
      throw InputError(options.restart->string() + ": written in format_version " +
                       std::to_string(es.format_version) +
                       ", whose energy rows are not synchronised (format 4); run the case "
                       "again to restart from it");
    }
    if (es.rows.empty()) throw InputError(options.restart->string() + ": no energy rows");
    e0 = es.rows.front()[4];  // total_J at t = 0
    if (options.write_output) writer = std::make_unique<model::RunWriter>(*options.restart, r);
    summary.output = *options.restart;
  } else {
    e0 = row_energies(dyn, *stepper, 0.0, y, dt).sync.total_J();
    if (options.write_output) {
      if (config.output.file.empty()) config.output.file = config.name + ".h5";
      writer = std::make_unique<model::RunWriter>(
          config.output.file, options.overwrite,
          model::RunMetadata{config.name, config.time.integrator, config.effective_parameters(),
                             model::thread_count(),
                             config.time.reference_date.empty()
                                 ? std::string()
                                 : cases::cf_reference_date(config.time.reference_date)},
          world, config.output.deflate_level);
      summary.output = config.output.file;
    }
  }
  summary.initial = row_energies(dyn, *stepper, t0, y, dt).sync;

  Progress progress(options.progress, t0, config.time.t_end_s);
  progress.set_first(step0);
  cases::ChecksConfig checks = config.checks;
  checks.strict = checks.strict || options.strict;
  if (options.budget_tolerance) checks.budget_tolerance = *options.budget_tolerance;
  Recorder rec(dyn, *stepper, writer.get(), config.output.interval_s,
               config.output.energy_interval_s, dt, e0, progress, summary, checks);
  StepHook hook = options.on_step;
  if (options.check_contacts) {
    hook = [inner = options.on_step](model::WorldDynamics& d, double t, const model::Vector& v) {
      model::require_contacts(d.world(), t, v);
      if (inner) inner(d, t, v);
    };
  }
  rec.set_hook(hook);
  if (!options.restart) {
    try {
      rec.record_energy(0, 0.0, y);
      if (writer) writer->write_frame(0, 0.0, y, dyn, stepper->save_state());
    } catch (const RunFault&) {
      // Not even the first frame is complete: the file holds nothing to restart from or to
      // read, and would only block the next run from the same output name.
      writer.reset();
      std::error_code ec;
      std::filesystem::remove(summary.output, ec);
      throw;
    }
  }
  if (hook) hook(dyn, t0, y);
  rec.start_at(t0);
  const auto wall0 = std::chrono::steady_clock::now();
  integrators::RunResult result;
  try {
    result =
        integrators::integrate(*stepper, dyn, y, t0, config.time.t_end_s, dt, &rec, step0, 0.0);
  } catch (const RunFault&) {
    // y holds the last good state (or, for a fault found at the end of a step, that step's
    // whole state: Recorder::on_fault_step); save it so the file shows where the run stopped.
    progress.finish();
    if (writer && !writer->broken() && rec.last_step_ > rec.last_frame_step_ &&
        rec.last_step_ >= 0) {
      writer->write_frame(rec.last_step_, rec.last_t_, y, dyn, stepper->save_state(),
                          model::FrameKind::stop);
    }
    throw;
  }
  progress.finish();
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  summary.steps = result.steps;
  summary.t_end_s = result.t_s;
  summary.rhs_evaluations = result.rhs_evaluations;
  // A run that reached t_end ends with an energy row and a frame there, as every run of the case
  // does. An interrupted one saves its state in a stop frame, off the output schedule (and no
  // energy row off the schedule), which a restart from it replaces: the restarted file is then
  // bitwise the file of the run that was never interrupted.
  if (result.stopped_by_observer) {
    if (writer && rec.last_frame_step_ != result.steps) {
      writer->write_frame(result.steps, result.t_s, y, dyn, stepper->save_state(),
                          model::FrameKind::stop);
    }
  } else {
    if (rec.last_energy_step_ != result.steps) rec.record_energy(result.steps, result.t_s, y);
    if (writer && rec.last_frame_step_ != result.steps) {
      writer->write_frame(result.steps, result.t_s, y, dyn, stepper->save_state());
    }
  }
  if (writer) {
    writer->write_events(world);
    writer->flush();
    summary.frames = writer->frames();
    // The diagnostics read the finished file and write their own group into it, so the writer
    // closes it first.
    writer.reset();
    if (config.arch.enabled) {
      summary.diagnostics =
          cases::analyse_arch_run(summary.output, config.arch, config.params.planet.radius_m,
                                  config.source.string())
              .scalars();
    }
  }
  summary.bonds_final = static_cast<int>(world.bonds().size());
  check_summary(checks, summary);
  return summary;
}

}  // namespace qusi::app
