#include "integrators/registry.hpp"

#include <vector>

#include "core/model/errors.hpp"
#include "integrators/arkode.hpp"
#include "integrators/explicit.hpp"
#include "integrators/odeint_steppers.hpp"
#include "integrators/text_euler.hpp"

namespace qusi::integrators {

namespace {

void no_options(std::string_view name, const StepperOptions& options) {
  if (!options.empty()) {
    throw InputError("integrator " + std::string(name) + " takes no options (got '" +
                     options.begin()->first + "')");
  }
}

template <class T>
std::unique_ptr<Stepper> make_simple(const StepperOptions& options) {
  auto s = std::make_unique<T>();
  no_options(s->name(), options);
  return s;
}

// The split steppers' one option: gyroscopic = "exact" (default) or "explicit" (drift.hpp).
template <class T>
std::unique_ptr<Stepper> make_split(const StepperOptions& options) {
  GyroscopicStep g = GyroscopicStep::exact;
  const std::string_view name = T().name();
  for (const auto& [key, value] : options) {
    if (key != "gyroscopic") {
      throw InputError("integrator " + std::string(name) + ": unknown option '" + key +
                       "' (allowed: gyroscopic)");
    }
    if (value == "exact") {
      g = GyroscopicStep::exact;
    } else if (value == "explicit") {
      g = GyroscopicStep::explicit_;
    } else {
      throw InputError("integrator " + std::string(name) + ": gyroscopic = '" + value +
                       "' (allowed: exact, explicit)");
    }
  }
  return std::make_unique<T>(g);
}

template <int Order>
std::unique_ptr<Stepper> make_ab(const StepperOptions& options) {
  auto s = std::make_unique<AdamsBashforth>(Order);
  no_options(s->name(), options);
  return s;
}

template <ExplicitRungeKutta::Mode M, int Order>
std::unique_ptr<Stepper> make_rk(const StepperOptions& options) {
  const char* table = Order == 2 ? "heun" : (Order == 3 ? "kutta3" : "rk4");
  const char* names[2][3] = {{"rk2-project", "rk3-project", "rk4-project"},
                             {"lie-heun", "lie-rk3", "lie-rk4"}};
  const std::string name = names[M == ExplicitRungeKutta::Mode::lie ? 1 : 0][Order - 2];
  no_options(name, options);
  return std::make_unique<ExplicitRungeKutta>(builtin_tableau(table), M, name);
}

// One row per stepper. Rows of steppers that live behind an optional adapter (SUNDIALS) are
// appended from that adapter's own table.
std::vector<StepperInfo> build_table() {
  std::vector<StepperInfo> t = {
      {"text-euler",
       "the model text's scheme (eq 44-46): Ω by Euler with AB2 Coriolis, then q, renormalised",
       &make_split<TextEuler>},
      {"forward-euler", "explicit Euler on (q, Ω), q projected", &make_simple<ForwardEuler>},
      {"symplectic-euler", "Ω first, then q by the exponential map with the new Ω",
       &make_split<SymplecticEuler>},
      {"ab2", "Adams-Bashforth 2 (Heun start-up), q projected", &make_ab<2>},
      {"ab3", "Adams-Bashforth 3 (Kutta-3 start-up), q projected", &make_ab<3>},
      {"rk4-project", "classical RK4 in R^4, q projected",
       &make_rk<ExplicitRungeKutta::Mode::project, 4>},
      {"lie-heun", "Heun (RK2) as RKMK on the unit quaternions",
       &make_rk<ExplicitRungeKutta::Mode::lie, 2>},
      {"lie-rk3", "Kutta's RK3 as RKMK on the unit quaternions",
       &make_rk<ExplicitRungeKutta::Mode::lie, 3>},
      {"lie-rk4", "classical RK4 as RKMK on the unit quaternions",
       &make_rk<ExplicitRungeKutta::Mode::lie, 4>},
      {"lie-verlet", "Stormer-Verlet on the Lie group (kick-drift-kick)", &make_split<LieVerlet>},
      {"odeint-rk4", "Boost.Odeint runge_kutta4, q projected", &make_odeint_rk4},
      {"odeint-dopri5", "Boost.Odeint controlled Dormand-Prince 5(4), adaptive (rtol, atol)",
       &make_odeint_dopri5},
      {"odeint-velocity-verlet", "Boost.Odeint velocity_verlet on the second-order form in R^4",
       &make_odeint_velocity_verlet},
  };
  t.insert(t.end(), arkode_steppers().begin(), arkode_steppers().end());
  return t;
}

}  // namespace

std::span<const StepperInfo> steppers() noexcept {
  static const std::vector<StepperInfo> table = build_table();
  return table;
}

std::unique_ptr<Stepper> make_stepper(std::string_view name, const StepperOptions& options) {
  for (const StepperInfo& s : steppers()) {
    if (s.name == name) return s.make(options);
  }
  std::string allowed;
  for (const StepperInfo& s : steppers())
    allowed += (allowed.empty() ? "" : ", ") + std::string(s.name);
  throw InputError("unknown integrator '" + std::string(name) + "' (allowed: " + allowed + ")");
}

std::vector<std::string> stepper_names() {
  std::vector<std::string> out;
  for (const StepperInfo& s : steppers()) out.emplace_back(s.name);
  return out;
}

}  // namespace qusi::integrators
