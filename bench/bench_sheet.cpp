// A bonded hexagon sheet of N elements (N = 1e3, 1e4, 1e5) under a uniform wind: time per step
// and per element-step for the full right-hand side plus the after-step work (durability,
// detection refresh), with the text's scheme (eq 44-46), one thread; and the same for every
// fixed-step integrator on the 1e4 sheet (BM_SheetIntegrator). Memory per element is the heap
// the world and its dynamics hold (mallinfo2). Run:
//   build/release/bench/bench_sheet --benchmark_min_time=2
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <cmath>
#include <memory>

#include "cases/lattice.hpp"
#include "core/model/world.hpp"
#include "core/model/world_dynamics.hpp"
#include "integrators/registry.hpp"

namespace {

using namespace qusi;

model::WorldSpec sheet_spec(int n_side) {
  cases::HexLatticeSpec ls;
  ls.rows = ls.cols = n_side;
  ls.side_m = 1000.0;
  ls.centre_lon_deg = -170.0;
  ls.centre_lat_deg = 72.0;
  ls.perturbation = 0.1;
  ls.seed = 7;
  model::WorldSpec ws;
  ws.elements = model::make_elements(cases::hex_lattice(ls), ws.params.planet.radius_m);
  model::FieldConfig wind;
  wind.label = "wind";
  wind.uniform = {15.0, 0.0};
  ws.forcing.wind = model::make_forcing_field(wind);
  ws.nominal_dt_s = 0.25;
  return ws;
}

std::size_t heap_bytes() {
  return mallinfo2().uordblks;
}

void run_steps(benchmark::State& state, const std::string& integrator, int n_side) {
  const std::size_t heap0 = heap_bytes();
  auto world = std::make_unique<model::World>(sheet_spec(n_side));
  auto dyn = std::make_unique<model::WorldDynamics>(*world);
  model::Vector y = world->initial_state();
  const std::size_t heap1 = heap_bytes();
  auto stepper = integrators::make_stepper(integrator);
  const double dt = 0.25;  // below the sheet's stiffness limit 1/ω_max = 0.66 s
  double t = 0.0;
  std::int64_t evals = 0, steps = 0;
  for (auto _ : state) {
    const integrators::StepResult r = stepper->step(*dyn, y, t, dt);
    const model::StepReport rep =
        dyn->after_step(t + dt, y, dt, !stepper->traits().keeps_unit_quaternion);
    if (rep.topology_changed) stepper->reset();
    t += dt;
    evals += r.rhs_evaluations;
    ++steps;
    benchmark::DoNotOptimize(y.data());
  }
  const double n = world->size();
  state.counters["elements"] = n;
  state.counters["bonds"] = static_cast<double>(world->bonds().size());
  state.counters["ns_per_element_step"] = benchmark::Counter(
      n * static_cast<double>(steps), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["rhs_per_step"] = static_cast<double>(evals) / static_cast<double>(steps);
  state.counters["bytes_per_element"] = static_cast<double>(heap1 - heap0) / n;
}

void BM_SheetTextEuler(benchmark::State& state) {
  run_steps(state, "text-euler", static_cast<int>(state.range(0)));
}
// 32² ≈ 1e3, 100² = 1e4, 316² ≈ 1e5 elements.
BENCHMARK(BM_SheetTextEuler)->Arg(32)->Arg(100)->Arg(316)->Unit(benchmark::kMicrosecond);

void BM_SheetIntegrator(benchmark::State& state, const char* name) {
  run_steps(state, name, 100);
}
BENCHMARK_CAPTURE(BM_SheetIntegrator, text_euler, "text-euler")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SheetIntegrator, forward_euler, "forward-euler")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SheetIntegrator, symplectic_euler, "symplectic-euler")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SheetIntegrator, ab2, "ab2")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SheetIntegrator, ab3, "ab3")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SheetIntegrator, rk4_project, "rk4-project")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SheetIntegrator, lie_heun, "lie-heun")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SheetIntegrator, lie_rk4, "lie-rk4")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SheetIntegrator, lie_verlet, "lie-verlet")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SheetIntegrator, odeint_rk4, "odeint-rk4")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SheetIntegrator, odeint_velocity_verlet, "odeint-velocity-verlet")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SheetIntegrator, arkode_erk, "arkode-erk")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SheetIntegrator, arkode_imex, "arkode-imex")->Unit(benchmark::kMillisecond);

}  // namespace
