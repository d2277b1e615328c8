// arkode-erk, arkode-erk-adaptive and arkode-imex behind the Stepper interface (arkode.hpp says
// what each does and why; docs/integrators.md lists options and defaults).
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>  // before arkode_butcher.h (pulled in by the step modules), which uses FILE
#include <cstdlib>
#include <exception>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include <arkode/arkode.h>
#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_iterative.h>
#include <sunlinsol/sunlinsol_spgmr.h>

#include "core/model/errors.hpp"
#include "integrators/arkode.hpp"

namespace qusi::integrators {

namespace {

enum class Mode { erk_fixed, erk_adaptive, imex_fixed };

constexpr std::uint32_t kExplicitGroups = model::kAllGroups & ~kArkodeImplicitGroups;

// Newton iterations per implicit stage before a fixed step is declared failed. ARKODE's default
// (3) is tuned for adaptive runs that can shrink the step instead; a fixed step cannot, and the
// quadratic drag law may need a few more iterations from the trivial predictor.
constexpr int kMaxNewtonIterations = 10;
// Krylov subspace dimension of SPGMR. Without a preconditioner the Newton matrix I − γ J_I is
// the identity plus −γ J_I, which is positive semi-definite on the velocities (dissipation) and
// block-diagonal per element (drag, control) or coupled only between contact neighbours (bond
// and collision damping), so a few directions suffice; ARKODE's default (5) leaves little room
// for the coupled case.
constexpr int kKrylovDimension = 10;
// Largest step growth per step in the adaptive mode: ARKODE's default for every step after the
// first (SUNDIALS 6.4 ERKStepSetMaxGrowth).
constexpr double kMaxStepGrowth = 20.0;
// Starting step (see starting_step): the probes' growth bound, ARKODE's own for the first step
// of a run (SUNDIALS 6.4.1 ERKStepSetMaxFirstGrowth); the most probes; and the growth below which
// the controller is taken to have settled, ARKODE's bound for keeping a step unchanged
// (ERKStepSetFixedStepBounds, upper bound 1.5).
constexpr double kProbeGrowth = 1e4;
constexpr int kMaxProbes = 10;
constexpr double kProbeSettled = 1.5;

// Absolute floor of the energy channels (accumulated work, J). Budgets of real cases are large
// (a pair of 1 km hexagons drifting apart at 1 cm/s holds 1e5 J), so 1 J is below 1e-5 of any
// term. The channels do not feed back into the motion: their accuracy follows from that of q and
// Ω, and a tighter floor only makes the error and Newton tests chase the rounding of accumulated
// work (the bond-damped verification case fails Newton with ARK_CONV_FAILURE at 1e-6 J).
constexpr double kDefaultAtolEnergy_J = 1.0;

struct Config {
  Mode mode = Mode::erk_fixed;
  std::string stepper_name;
  std::string table;           ///< the option `table` (an ERK table, or an ARK pair for ImEx)
  std::string explicit_table;  ///< ERK table (the explicit half for arkode-imex)
  std::string implicit_table;  ///< DIRK table (arkode-imex only)
  int order = 0;
  int embedding_order = 0;  ///< order of the embedded method (adaptive mode), 0 without one
  double rtol = 0.0;        ///< relative tolerance (adaptive error test; Newton test for ImEx)
  double atol = 0.0;        ///< absolute tolerance of the q (dimensionless) and Ω (rad/s) blocks
  double atol_energy_J = 0.0;  ///< absolute tolerance of the energy channels (J)
};

// ---- options -----------------------------------------------------------------------------------

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

[[noreturn]] void option_error(const Config& c, const std::string& what) {
  throw InputError("integrator " + c.stepper_name + ": " + what);
}

double parse_tolerance(const Config& c, const std::string& key, const std::string& text) {
  double v = 0.0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || ptr != last || text.empty()) {
    option_error(c, "option " + key + " = '" + text + "' is not a number (expected a finite " +
                        "positive number, e.g. 1e-8)");
  }
  if (!std::isfinite(v) || v <= 0.0) {
    option_error(c, "option " + key + " = '" + text + "' must be finite and > 0");
  }
  if (key == "rtol" && v >= 1.0) {
    option_error(c, "option rtol = '" + text + "' must be < 1 (it is a relative error)");
  }
  return v;
}

void check_keys(const Config& c, const StepperOptions& options,
                std::initializer_list<std::string_view> allowed) {
  for (const auto& [key, value] : options) {
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string list;
      for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      option_error(c, "unknown option '" + key + "' (allowed: " + list + ")");
    }
  }
}

std::string option_or(const StepperOptions& options, const std::string& key,
                      const std::string& fallback) {
  const auto it = options.find(key);
  return it == options.end() ? fallback : it->second;
}

void parse_tolerances(Config& c, const StepperOptions& options, double rtol, double atol,
                      double atol_energy_J) {
  c.rtol = options.count("rtol") ? parse_tolerance(c, "rtol", options.at("rtol")) : rtol;
  c.atol = options.count("atol") ? parse_tolerance(c, "atol", options.at("atol")) : atol;
  c.atol_energy_J = options.count("atol_energy_J")
                        ? parse_tolerance(c, "atol_energy_J", options.at("atol_energy_J"))
                        : atol_energy_J;
}

Config erk_config(Mode mode, const StepperOptions& options) {
  Config c;
  c.mode = mode;
  const bool adaptive = mode == Mode::erk_adaptive;
  c.stepper_name = adaptive ? "arkode-erk-adaptive" : "arkode-erk";
  if (adaptive) {
    check_keys(c, options, {"table", "rtol", "atol", "atol_energy_J"});
  } else {
    check_keys(c, options, {"table"});
  }
  const std::string table =
      option_or(options, "table", adaptive ? kArkodeAdaptiveDefaultTable : kArkodeErkDefaultTable);
  std::vector<std::string> allowed;
  const ErkTableInfo* found = nullptr;
  for (const ErkTableInfo& t : arkode_erk_tables()) {
    if (!adaptive || t.embedding_order > 0) allowed.push_back(t.name);
    if (t.name == table) found = &t;
  }
  if (found == nullptr) {
    option_error(c, "unknown Butcher table '" + table + "' (allowed: " + join(allowed) + ")");
  }
  if (adaptive && found->embedding_order == 0) {
    option_error(c, "Butcher table '" + table + "' has no embedded method, so it cannot estimate " +
                        "its error (allowed: " + join(allowed) + ")");
  }
  c.table = found->name;
  c.explicit_table = found->name;
  c.order = found->order;
  c.embedding_order = found->embedding_order;
  // Defaults: q components are O(1), so rtol = 1e-8 bounds the local position error near
  // 1e-8 R (6 cm on Earth); atol = 1e-14 floors q and Ω (1e-14 rad/s ~ 6e-8 m/s on Earth).
  if (adaptive) parse_tolerances(c, options, 1e-8, 1e-14, kDefaultAtolEnergy_J);
  return c;
}

Config imex_config(const StepperOptions& options) {
  Config c;
  c.mode = Mode::imex_fixed;
  c.stepper_name = "arkode-imex";
  check_keys(c, options, {"table", "rtol", "atol", "atol_energy_J"});
  const std::string table = option_or(options, "table", kArkodeImexDefaultTable);
  std::vector<std::string> allowed;
  const ImexTableInfo* found = nullptr;
  for (const ImexTableInfo& t : arkode_imex_tables()) {
    allowed.push_back(t.name);
    if (t.name == table) found = &t;
  }
  if (found == nullptr) {
    option_error(c, "unknown ARK table pair '" + table + "' (allowed: " + join(allowed) + ")");
  }
  c.table = found->name;
  c.explicit_table = found->explicit_table;
  c.implicit_table = found->implicit_table;
  c.order = found->order;
  // In fixed-step mode the tolerances only set the Newton convergence test (ARKODE stops when
  // the weighted update norm is below 0.1, i.e. at a tenth of rtol |y| + atol). They default to
  // well below the truncation error of any useful step so that the declared order is observed.
  parse_tolerances(c, options, 1e-10, 1e-14, kDefaultAtolEnergy_J);
  return c;
}

// ---- SUNDIALS handles --------------------------------------------------------------------------

struct ContextDeleter {
  void operator()(SUNContext c) const noexcept { SUNContext_Free(&c); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const noexcept { N_VDestroy(v); }
};
struct SolverDeleter {
  void operator()(SUNLinearSolver s) const noexcept { SUNLinSolFree(s); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using SolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SolverDeleter>;
// ARKODE's memory is a void*; its free functions take void**.
using MemoryPtr = std::unique_ptr<void, void (*)(void*)>;
void free_erk(void* m) {
  ERKStepFree(&m);
}
void free_ark(void* m) {
  ARKStepFree(&m);
}

// The calls whose signatures ERKStep and ARKStep share; the step loop is written once over them.
struct StepModule {
  const char* name;
  int (*reset)(void*, sunrealtype, N_Vector);
  int (*set_fixed_step)(void*, sunrealtype);
  int (*set_init_step)(void*, sunrealtype);
  int (*set_interpolant_degree)(void*, int);
  int (*evolve)(void*, sunrealtype, N_Vector, sunrealtype*, int);
  char* (*flag_name)(long int);
};

constexpr StepModule kErkStep{.name = "ERKStep",
                              .reset = &ERKStepReset,
                              .set_fixed_step = &ERKStepSetFixedStep,
                              .set_init_step = &ERKStepSetInitStep,
                              .set_interpolant_degree = &ERKStepSetInterpolantDegree,
                              .evolve = &ERKStepEvolve,
                              .flag_name = &ERKStepGetReturnFlagName};
constexpr StepModule kArkStep{.name = "ARKStep",
                              .reset = &ARKStepReset,
                              .set_fixed_step = &ARKStepSetFixedStep,
                              .set_init_step = &ARKStepSetInitStep,
                              .set_interpolant_degree = &ARKStepSetInterpolantDegree,
                              .evolve = &ARKStepEvolve,
                              .flag_name = &ARKStepGetReturnFlagName};

std::string flag_name(const StepModule& m, int flag) {
  // ARKODE returns a malloc'ed string that the caller frees.
  std::unique_ptr<char, decltype(&std::free)> s(m.flag_name(flag), &std::free);
  return s ? std::string(s.get()) : "flag " + std::to_string(flag);
}

// What the C callbacks share with the stepper. Exceptions stop at the callback boundary and
// wait here until the ARKODE call has returned.
struct CallbackData {
  Dynamics* dynamics = nullptr;
  Vector y, dydt;  ///< scratch: Dynamics::rhs takes Eigen vectors, ARKODE hands out N_Vectors
  std::exception_ptr error;
  int evaluations = 0;
  bool non_finite = false;    ///< a derivative was NaN or infinite during this step
  double non_finite_t = 0.0;  ///< the first time at which it was
  std::string last_message;   ///< ARKODE's text for the last error it reported
};

template <std::uint32_t Groups>
int rhs_callback(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) noexcept {
  auto* data = static_cast<CallbackData*>(user_data);
  try {
    const Eigen::Index n = static_cast<Eigen::Index>(N_VGetLength(y));
    data->y = Eigen::Map<const Vector>(N_VGetArrayPointer(y), n);
    ++data->evaluations;
    data->dynamics->rhs(t, data->y, data->dydt, Groups);
    if (data->dydt.size() != n) {
      throw std::logic_error("Dynamics::rhs returned " + std::to_string(data->dydt.size()) +
                             " derivatives for a state of " + std::to_string(n));
    }
    Eigen::Map<Vector>(N_VGetArrayPointer(ydot), n) = data->dydt;
    // A non-finite derivative is what too large a trial step produces (an overflowing stage):
    // recoverable, so that an adaptive step is retried shorter. A fixed step then fails.
    if (data->dydt.allFinite()) return 0;
    if (!data->non_finite) data->non_finite_t = t;
    data->non_finite = true;
    return 1;
  } catch (...) {
    // Keep the first exception: later ones are consequences.
    if (!data->error) data->error = std::current_exception();
    return -1;
  }
}

void error_handler(int code, const char* module, const char* function, char* msg,
                   void* user_data) noexcept {
  if (code == ARK_WARNING) return;  // warnings ("t + h = t") precede a failure flag if they matter
  auto* data = static_cast<CallbackData*>(user_data);
  try {
    std::string where = module ? module : "ARKODE";
    if (function && where != function) where += std::string(" ") + function;
    data->last_message = where + ": " + (msg ? msg : "");
  } catch (...) {
    // Out of memory while keeping a message: the flag still reports the failure.
  }
}

// ---- the stepper -------------------------------------------------------------------------------

class ArkodeStepper final : public Stepper {
 public:
  explicit ArkodeStepper(Config config)
      : config_(std::move(config)),
        module_(config_.mode == Mode::imex_fixed ? kArkStep : kErkStep) {
    traits_.order = config_.order;
    traits_.multistep = false;
    traits_.adaptive = config_.mode == Mode::erk_adaptive;
    traits_.symplectic = false;
    traits_.keeps_unit_quaternion = false;  // integrates q in R⁴; the driver renormalises
  }

  std::string_view name() const noexcept override { return config_.stepper_name; }
  const StepperTraits& traits() const noexcept override { return traits_; }
  // The options in force, defaults filled in (the run records them in /params; the convergence
  // audit scales the absolute tolerances a stepper reports here with rtol).
  StepperOptions options() const override;

  StepResult step(Dynamics& dynamics, Vector& y, double t, double dt) override;

  // No multistep history. The adaptive step-size proposal is kept across a topology change:
  // it is only the first trial, and the error test rejects it if the new right-hand side
  // needs a shorter step.
  void reset() override {}

  // Fixed-step modes carry nothing beyond y. The adaptive mode's whole state is its step-size
  // proposal: every step starts ARKODE from it with an empty controller history (see step()),
  // so a restart from the proposal continues bit for bit.
  std::vector<double> save_state() const override {
    if (config_.mode != Mode::erk_adaptive) return {};
    return {next_step_s_};
  }

  void restore_state(std::span<const double> state) override {
    if (config_.mode != Mode::erk_adaptive) {
      if (!state.empty()) {
        throw std::invalid_argument(config_.stepper_name +
                                    ": restart state must be empty for a fixed-step stepper");
      }
      return;
    }
    if (state.size() != 1 || !std::isfinite(state[0]) || state[0] < 0.0) {
      throw std::invalid_argument(config_.stepper_name +
                                  ": restart state must be one finite step size >= 0");
    }
    next_step_s_ = state[0];
  }

 private:
  void ensure_memory(const model::StateLayout& layout, double t);
  // The first step to attempt, and whether the last probe already took exactly that step (ARKODE
  // then holds its result, and reached the time returned).
  struct Start {
    double h_s = 0.0;
    bool taken = false;
    double t_reached = 0.0;
  };
  Start starting_step(Dynamics& dynamics, const Vector& y, double t, double dt);
  // Copy y to ARKODE and restart it at t (adaptive mode: attempting h_init first), take one step
  // and return the time reached. Throws as step() does; dt is the driver's, for messages.
  double one_step(const Vector& y, double t, double h_init, double t_out, double dt);
  void check(int flag, const char* call) const;
  [[noreturn]] void step_failed(int flag, double t, double dt) const;

  Config config_;
  StepModule module_;
  StepperTraits traits_;
  CallbackData data_;
  // Destruction runs bottom-up: ARKODE's memory before the solver and vectors it refers to,
  // and everything before the context.
  ContextPtr context_;
  VectorPtr y_nv_, atol_nv_;
  SolverPtr linear_solver_;
  MemoryPtr memory_{nullptr, &free_erk};
  model::StateLayout layout_;
  bool ready_ = false;        ///< memory_ is fully set up for layout_
  double next_step_s_ = 0.0;  ///< adaptive: ARKODE's proposal for the next step (0: estimate)
};

void ArkodeStepper::check(int flag, const char* call) const {
  if (flag == ARK_SUCCESS) return;
  std::string msg = config_.stepper_name + ": " + call + " failed with " + flag_name(module_, flag);
  if (!data_.last_message.empty()) msg += " (" + data_.last_message + ")";
  throw std::runtime_error(msg);
}

// The shortest text that reads back as the same double (so that t and dt in a message can be
// matched against the driver's times exactly).
std::string shortest(double v) {
  std::array<char, 32> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return ec == std::errc() ? std::string(buf.data(), end) : std::to_string(v);
}

StepperOptions ArkodeStepper::options() const {
  StepperOptions o{{"table", config_.table}};
  if (config_.mode != Mode::erk_fixed) {
    o["rtol"] = shortest(config_.rtol);
    o["atol"] = shortest(config_.atol);
    o["atol_energy_J"] = shortest(config_.atol_energy_J);
  }
  return o;
}

void ArkodeStepper::step_failed(int flag, double t, double dt) const {
  std::string msg = config_.stepper_name + ": ARKODE " + module_.name + " step failed with " +
                    flag_name(module_, flag) + " at t = " + shortest(t) +
                    " s, dt = " + shortest(dt) + " s";
  if (data_.non_finite) {
    msg +=
        "; Dynamics::rhs returned a non-finite derivative at t = " + shortest(data_.non_finite_t) +
        " s";
  }
  if (!data_.last_message.empty()) msg += " (" + data_.last_message + ")";
  throw RunFault(msg);
}

void ArkodeStepper::ensure_memory(const model::StateLayout& layout, double t) {
  if (ready_ && layout.bodies == layout_.bodies && layout.aux == layout_.aux) return;
  // A new state size (or the first step): build ARKODE afresh for it.
  ready_ = false;
  data_.last_message.clear();
  memory_.reset();
  linear_solver_.reset();
  y_nv_.reset();
  atol_nv_.reset();
  if (!context_) {
    SUNContext ctx = nullptr;
    if (SUNContext_Create(nullptr, &ctx) != 0 || ctx == nullptr) {
      throw std::runtime_error(config_.stepper_name + ": SUNContext_Create failed");
    }
    context_.reset(ctx);
  }
  const auto n = static_cast<sunindextype>(layout.size());
  y_nv_.reset(N_VNew_Serial(n, context_.get()));
  atol_nv_.reset(N_VNew_Serial(n, context_.get()));
  if (!y_nv_ || !atol_nv_)
    throw std::runtime_error(config_.stepper_name + ": N_VNew_Serial failed");
  N_VConst(0.0, y_nv_.get());
  {
    Eigen::Map<Vector> atol(N_VGetArrayPointer(atol_nv_.get()), layout.size());
    atol.head(layout.aux_offset()).setConstant(config_.atol);
    atol.tail(layout.aux).setConstant(config_.atol_energy_J);
  }

  void* mem = nullptr;
  if (config_.mode == Mode::imex_fixed) {
    mem = ARKStepCreate(&rhs_callback<kExplicitGroups>, &rhs_callback<kArkodeImplicitGroups>, t,
                        y_nv_.get(), context_.get());
    if (mem == nullptr) throw std::runtime_error(config_.stepper_name + ": ARKStepCreate failed");
    memory_ = MemoryPtr(mem, &free_ark);
    check(ARKStepSetErrHandlerFn(mem, &error_handler, &data_), "ARKStepSetErrHandlerFn");
    check(ARKStepSetUserData(mem, &data_), "ARKStepSetUserData");
    check(ARKStepSetTableName(mem, config_.implicit_table.c_str(), config_.explicit_table.c_str()),
          "ARKStepSetTableName");
    check(ARKStepSVtolerances(mem, config_.rtol, atol_nv_.get()), "ARKStepSVtolerances");
    linear_solver_.reset(
        SUNLinSol_SPGMR(y_nv_.get(), SUN_PREC_NONE, kKrylovDimension, context_.get()));
    if (!linear_solver_)
      throw std::runtime_error(config_.stepper_name + ": SUNLinSol_SPGMR failed");
    // No matrix: ARKODE then uses its difference-quotient Jacobian-vector product.
    check(ARKStepSetLinearSolver(mem, linear_solver_.get(), nullptr), "ARKStepSetLinearSolver");
    check(ARKStepSetMaxNonlinIters(mem, kMaxNewtonIterations), "ARKStepSetMaxNonlinIters");
  } else {
    mem = ERKStepCreate(&rhs_callback<model::kAllGroups>, t, y_nv_.get(), context_.get());
    if (mem == nullptr) throw std::runtime_error(config_.stepper_name + ": ERKStepCreate failed");
    memory_ = MemoryPtr(mem, &free_erk);
    check(ERKStepSetErrHandlerFn(mem, &error_handler, &data_), "ERKStepSetErrHandlerFn");
    check(ERKStepSetUserData(mem, &data_), "ERKStepSetUserData");
    check(ERKStepSetTableName(mem, config_.explicit_table.c_str()), "ERKStepSetTableName");
    if (config_.mode == Mode::erk_adaptive) {
      check(ERKStepSVtolerances(mem, config_.rtol, atol_nv_.get()), "ERKStepSVtolerances");
    }
  }
  // ARKODE's dense output is never evaluated (no stop time, ARK_ONE_STEP returns the step's own
  // solution), and SUNDIALS 6.4.1 cannot switch it off; the lowest degree keeps any upkeep of it
  // free of right-hand-side evaluations.
  check(module_.set_interpolant_degree(mem, 1), "SetInterpolantDegree");
  if (config_.mode == Mode::erk_adaptive) {
    // The first step of an ARKODE memory may grow 10^4-fold; every step here is such a first
    // step after its Reset, and should grow no more than any other (ARKODE's default, 20).
    // (starting_step raises the first bound for its probes and puts it back.)
    check(ERKStepSetMaxFirstGrowth(mem, kMaxStepGrowth), "ERKStepSetMaxFirstGrowth");
    check(ERKStepSetMaxGrowth(mem, kMaxStepGrowth), "ERKStepSetMaxGrowth");
  }
  layout_ = layout;
  ready_ = true;
}

double ArkodeStepper::one_step(const Vector& y, double t, double h_init, double t_out, double dt) {
  void* mem = memory_.get();
  Eigen::Map<Vector>(N_VGetArrayPointer(y_nv_.get()), y.size()) = y;
  // Restart at the driver's (t, y): after_step may have renormalised y or changed the
  // right-hand side. Reset makes ARKODE evaluate f(t, y) afresh for the first stage. This also
  // keeps SUNDIALS 6.4.1 correct for tables with c_s = 1 that are not FSAL (Heun-Euler,
  // Sayfy-Aburub, Verner, the ARK*_ERK tables): when stepping on, its ERKStep reuses the last
  // stage as f(t_{n+1}, y_{n+1}) for them (llnl/sundials issue #311, fixed in 7.0.0), and their
  // observed order drops to 2-3.
  check(module_.reset(mem, t, y_nv_.get()), "Reset");
  if (config_.mode == Mode::erk_adaptive) {
    // Every adaptive step starts from h_init with the controller history cleared (ARKODE's
    // SetInitStep clears it; 0 lets ARKODE estimate the step). The step is then a function of
    // (t, y, h_init) alone, which is what a restart restores; the history would carry error
    // estimates of a right-hand side that after_step may have changed anyway.
    check(module_.set_init_step(mem, h_init), "SetInitStep");
  } else {
    check(module_.set_fixed_step(mem, h_init), "SetFixedStep");
  }
  // No stop time: ARK_ONE_STEP returns ARKODE's own step, which is h_init or (after an
  // error-test failure) shorter, so the driver's cap holds without one. A stop time would do
  // harm: after every step that ends short of it, ARKODE 6.4.1 clips its proposal for the next
  // step to the time left (arkStopTests), and GetCurrentStep returns that remainder. A step of
  // 35.07 s under a cap of 40 s left a proposal of 4.93 s, the next step was cut again at its own
  // stop time, and the steps alternated 35.07, 4.93, ... (issue 12). It would also return
  // ARKODE's dense output at the stop time instead of the step's own solution.
  sunrealtype t_reached = t;
  const int flag = module_.evolve(mem, t_out, y_nv_.get(), &t_reached, ARK_ONE_STEP);
  if (data_.error) {
    data_.dynamics = nullptr;
    std::rethrow_exception(std::exchange(data_.error, nullptr));
  }
  if (flag < 0) {
    data_.dynamics = nullptr;
    step_failed(flag, t, dt);
  }
  return t_reached;
}

// The first step of the adaptive mode (there is no proposal yet). ARKODE's own estimate
// (SetInitStep 0) is built for any method order from a second-derivative bound and gave 6.6e-7 s on
// verify-bond-oscillation, whose later steps are 0.55 s; the controller then needed seven steps
// growing 20-fold to get there. Instead, in two parts:
// 1. A guess by Hairer, Nørsett and Wanner's rule (Solving ODEs I, 2nd ed., Sect. II.4,
//    "Starting step size"; the rule of dopri5.f and SciPy's solve_ivp), in ARKODE's own error
//    weights w_i = 1/(rtol |y_i| + atol_i) and weighted RMS norm ‖·‖, with one more RHS
//    evaluation than f(t, y): d0 = ‖y‖, d1 = ‖f(t, y)‖, h0 = 0.01 d0/d1 (the time in which y
//    changes by 1 % of its weighted size), d2 = ‖f(t + h0, y + h0 f) − f(t, y)‖/h0 (the second
//    derivative), h1 = (0.01/max(d1, d2))^(1/(p+1)) with p the embedding order, guess =
//    min(100 h0, h1, dt). (HNW's fallbacks of 1e-6 s when a norm vanishes are replaced by dt: in
//    this model nothing has a natural scale of a microsecond.) The guess alone is not enough: h1
//    compares a rate (1/s) with a second derivative (1/s²), so it assumes a time scale of order
//    1 s: it came out at 0.046 s on bond-oscillation, whose steps are 0.55 s, and at 0.035 s on
//    drift-great-circle, which the controller crosses in one step of 4000 s.
// 2. Probes with the method itself: ARKODE takes one step from (t, y) attempting the guess and
//    proposes the next from that step's embedded error estimate, the controller every later step
//    uses (growth bounded by kProbeGrowth instead of kMaxStepGrowth). The probe is discarded
//    and repeated from (t, y) with its proposal until the controller settles (asks for at most
//    kProbeSettled times the probed step) or the cap dt is reached; the settled proposal is the
//    first step. When it is the probed step itself (ARKODE keeps a step whose growth would be
//    below 1.5), that probe is the first step and is kept. A probe costs one step (7 RHS
//    evaluations for Dormand-Prince); the verification cases take one to eight, so the first
//    step costs 16 to 58 evaluations, once per run, all counted in the step's. Everything is a
//    function of (t, y, dt), so a run and its restart agree (a restart starts from the saved
//    proposal and never probes).
// A non-finite f at either point leaves the guess to ARKODE (SetInitStep 0); a non-finite f(t, y)
// then fails the probe as it would fail any step.
ArkodeStepper::Start ArkodeStepper::starting_step(Dynamics& dynamics, const Vector& y, double t,
                                                  double dt) {
  const Eigen::Map<const Vector> atol(N_VGetArrayPointer(atol_nv_.get()), y.size());
  const Vector w = (config_.rtol * y.cwiseAbs() + atol).cwiseInverse();
  const auto norm = [&](const Vector& v) {
    return std::sqrt(v.cwiseProduct(w).squaredNorm() / static_cast<double>(v.size()));
  };
  double h = 0.0;  // the guess; 0: ARKODE's own estimate
  Vector f0, f1;
  dynamics.rhs(t, y, f0, model::kAllGroups);
  ++data_.evaluations;
  if (f0.allFinite()) {
    const double d0 = norm(y), d1 = norm(f0);
    const double h0 = d1 > 0.0 && d0 > 0.0 ? std::min(dt, 0.01 * d0 / d1) : dt;
    dynamics.rhs(t + h0, y + h0 * f0, f1, model::kAllGroups);
    ++data_.evaluations;
    const double d12 = std::max(d1, norm(f1 - f0) / h0);
    const double h1 = d12 > 0.0 ? std::pow(0.01 / d12, 1.0 / (config_.embedding_order + 1.0)) : dt;
    if (f1.allFinite()) h = std::min({100.0 * h0, h1, dt});
  }

  void* mem = memory_.get();
  Start start;
  check(ERKStepSetMaxFirstGrowth(mem, kProbeGrowth), "ERKStepSetMaxFirstGrowth");
  for (int probe = 0; probe < kMaxProbes; ++probe) {
    const double t_reached = one_step(y, t, h, t + (h > 0.0 ? h : dt), dt);
    sunrealtype h_taken = 0.0, h_next = 0.0;
    check(ERKStepGetLastStep(mem, &h_taken), "ERKStepGetLastStep");
    check(ERKStepGetCurrentStep(mem, &h_next), "ERKStepGetCurrentStep");
    start.h_s = std::min(h_next, dt);
    start.taken = start.h_s == h_taken && h_taken == h;
    start.t_reached = t_reached;
    h = start.h_s;
    if (h_next <= kProbeSettled * h_taken || h_taken >= dt) break;
  }
  check(ERKStepSetMaxFirstGrowth(mem, kMaxStepGrowth), "ERKStepSetMaxFirstGrowth");
  return start;
}

StepResult ArkodeStepper::step(Dynamics& dynamics, Vector& y, double t, double dt) {
  if (!std::isfinite(t) || !std::isfinite(dt) || dt <= 0.0) {
    throw std::invalid_argument(config_.stepper_name + ": step needs finite t and dt > 0");
  }
  const model::StateLayout layout = dynamics.layout();
  if (y.size() != layout.size()) {
    throw std::invalid_argument(config_.stepper_name + ": state has " + std::to_string(y.size()) +
                                " entries, the layout " + std::to_string(layout.size()));
  }
  ensure_memory(layout, t);
  void* mem = memory_.get();
  data_.dynamics = &dynamics;
  data_.error = nullptr;
  data_.evaluations = 0;
  data_.non_finite = false;
  data_.last_message.clear();

  if (config_.mode != Mode::erk_adaptive) {
    const double t_out = t + dt;
    const double t_reached = one_step(y, t, dt, t_out, dt);
    data_.dynamics = nullptr;
    if (t_reached != t_out) {
      throw std::runtime_error(config_.stepper_name +
                               ": ARKODE took a step other than dt in fixed-step mode");
    }
    y = Eigen::Map<const Vector>(N_VGetArrayPointer(y_nv_.get()), y.size());
    return {dt, data_.evaluations};
  }

  // The step attempted first: the proposal, capped at dt; before the first step, the starting
  // step, which the last probe may already have taken.
  double t_reached = t;
  bool taken = false;
  if (next_step_s_ == 0.0) {
    const Start start = starting_step(dynamics, y, t, dt);
    next_step_s_ = start.h_s;
    taken = start.taken;
    t_reached = start.t_reached;
  }
  const double proposal = next_step_s_;
  const double h_try = std::min(proposal, dt);
  if (!taken) t_reached = one_step(y, t, h_try, t + h_try, dt);
  data_.dynamics = nullptr;
  y = Eigen::Map<const Vector>(N_VGetArrayPointer(y_nv_.get()), y.size());
  sunrealtype h_taken = 0.0, h_next = 0.0;
  check(ERKStepGetLastStep(mem, &h_taken), "ERKStepGetLastStep");
  check(ERKStepGetCurrentStep(mem, &h_next), "ERKStepGetCurrentStep");
  // A kept probe grew under kProbeGrowth; every proposal after a step grows by kMaxStepGrowth.
  if (taken) h_next = std::min(h_next, kMaxStepGrowth * h_taken);
  // A step cut to dt and accepted as tried says only that the cut step was easy: its proposal
  // (at most kMaxStepGrowth times the cut step) must not replace a longer one, or the step after
  // a short final or capped step would restart short. The cut step's proposal wins when it asks
  // for less than the cut step itself (the solution got harder).
  const bool cut = h_try < proposal && h_taken == h_try;
  next_step_s_ = cut && h_next >= h_try ? std::max(h_next, proposal) : h_next;
  return {t_reached - t, data_.evaluations};
}

std::unique_ptr<Stepper> make_erk(const StepperOptions& options) {
  return std::make_unique<ArkodeStepper>(erk_config(Mode::erk_fixed, options));
}
std::unique_ptr<Stepper> make_erk_adaptive(const StepperOptions& options) {
  return std::make_unique<ArkodeStepper>(erk_config(Mode::erk_adaptive, options));
}
std::unique_ptr<Stepper> make_imex(const StepperOptions& options) {
  return std::make_unique<ArkodeStepper>(imex_config(options));
}

}  // namespace

std::span<const StepperInfo> arkode_steppers() noexcept {
  static const std::array<StepperInfo, 3> rows = {{
      {"arkode-erk",
       "SUNDIALS ARKODE explicit Runge-Kutta, fixed step; option table (any ERK table, default "
       "ARKODE_ZONNEVELD_5_3_4)",
       &make_erk},
      {"arkode-erk-adaptive",
       "SUNDIALS ARKODE explicit Runge-Kutta, adaptive (dt is the maximum step); options table "
       "(embedded ERK, default ARKODE_DORMAND_PRINCE_7_4_5), rtol, atol, atol_energy_J",
       &make_erk_adaptive},
      {"arkode-imex",
       "SUNDIALS ARKODE additive Runge-Kutta, fixed step, drag and contact/control dissipation "
       "implicit (Newton + matrix-free GMRES); options table (default ARK324L2SA), rtol, atol, "
       "atol_energy_J",
       &make_imex},
  }};
  return rows;
}

}  // namespace qusi::integrators
