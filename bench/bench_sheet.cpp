// Hexagon sheets of N elements (N = 1e3, 1e4, 1e5, 1e6) under a uniform wind, bonded (every
// neighbour a bond) and unbonded (every neighbour a collision candidate): time per step and per
// element-step of the step as a run takes it (the stepper's right-hand sides plus after_step:
// durability, contacts, candidate refresh), with the text's scheme (eq 44-46), at 1 and 2
// threads (wall time: threads share the work); and every fixed-step integrator on the bonded
// 1e4 sheet, one thread (BM_SheetIntegrator). bytes_per_element is the heap the world and its
// dynamics hold (mallinfo2); contact_evals_per_step counts the bond and candidate evaluations.
// Run:
//   build/release/bench/bench_sheet --benchmark_min_time=2
// The 1e6 sheets take about a minute to build each; --benchmark_filter='/(32|100|316)/' skips
// them.
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <random>

#include "cases/lattice.hpp"
#include "core/geom/quaternion.hpp"
#include "core/geom/sfc.hpp"
#include "core/model/parallel.hpp"
#include "core/model/world.hpp"
#include "core/model/world_dynamics.hpp"
#include "integrators/registry.hpp"

namespace {

using namespace qusi;

/// How the sheet's elements are numbered: the lattice's rows (its builder's order), shuffled (as
/// an element file of no particular order would be), or along the Hilbert curve.
enum class Order { rows, shuffled, hilbert };

model::WorldSpec sheet_spec(int n_side, bool bonded, Order order = Order::rows) {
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
  if (!bonded) ws.bondable.assign(ws.elements.size(), 0);
  if (order != Order::rows) {
    std::vector<int> perm(ws.elements.size());
    std::iota(perm.begin(), perm.end(), 0);
    if (order == Order::shuffled) {
      std::shuffle(perm.begin(), perm.end(), std::mt19937(11));
    } else {
      std::vector<geom::Vec3> units;
      for (const model::Element& e : ws.elements) units.push_back(geom::centroid_unit(e.attitude0));
      perm = geom::sfc_order(units, geom::SfcCurve::hilbert);
    }
    std::vector<model::Element> sorted;
    for (const int k : perm) sorted.push_back(ws.elements[static_cast<std::size_t>(k)]);
    ws.elements = std::move(sorted);
  }
  return ws;
}

// In-use heap: small blocks (uordblks) and the large ones malloc maps on their own (hblkhd).
std::size_t heap_bytes() {
  const struct mallinfo2 m = mallinfo2();
  return m.uordblks + m.hblkhd;
}

void run_steps(benchmark::State& state, const std::string& integrator, int n_side, bool bonded,
               int threads, Order order = Order::rows) {
  model::set_thread_count(threads);
  const std::size_t heap0 = heap_bytes();
  auto world = std::make_unique<model::World>(sheet_spec(n_side, bonded, order));
  auto dyn = std::make_unique<model::WorldDynamics>(*world);
  model::Vector y = world->initial_state();
  auto stepper = integrators::make_stepper(integrator);
  const double dt = 0.25;  // below the sheet's stiffness limit 1/ω_max = 0.66 s
  // As a run starts: the contacts evaluated at the initial state once.
  dyn->after_step(0.0, y, dt, !stepper->traits().keeps_unit_quaternion);
  const std::int64_t evals0 = dyn->contact_evaluations();
  const std::size_t heap1 = heap_bytes();
  double t = 0.0;
  std::int64_t evals = 0, steps = 0;
  const auto start = std::chrono::steady_clock::now();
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
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double n = world->size();
  state.counters["elements"] = n;
  state.counters["bonds"] = static_cast<double>(world->bonds().size());
  // Wall time per element-step, whatever the thread count (a CPU-time rate would add the
  // threads' times up).
  state.counters["ns_per_element_step"] = 1e9 * wall_s / (n * static_cast<double>(steps));
  state.counters["rhs_per_step"] = static_cast<double>(evals) / static_cast<double>(steps);
  state.counters["bytes_per_element"] = static_cast<double>(heap1 - heap0) / n;
  state.counters["contact_evals_per_step"] =
      static_cast<double>(dyn->contact_evaluations() - evals0) / static_cast<double>(steps);
  state.counters["threads"] = threads;
}

// Arguments: elements per side (32² ≈ 1e3, 100² = 1e4, 316² ≈ 1e5, 1000² = 1e6), bonded (1) or
// unbonded (0), threads. Wall time, since the threads share each step.
void BM_SheetTextEuler(benchmark::State& state) {
  run_steps(state, "text-euler", static_cast<int>(state.range(0)), state.range(1) != 0,
            static_cast<int>(state.range(2)));
}
BENCHMARK(BM_SheetTextEuler)
    ->ArgNames({"side", "bonded", "threads"})
    ->ArgsProduct({{32, 100, 316}, {1, 0}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
// The 1e6 sheets: a fixed number of steps, so the world is built once per variant.
BENCHMARK(BM_SheetTextEuler)
    ->ArgNames({"side", "bonded", "threads"})
    ->ArgsProduct({{1000}, {1, 0}, {1, 2}})
    ->Iterations(5)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Memory locality: the bonded 1e5 sheet, one thread, numbered by rows, shuffled, or along the
// Hilbert curve (0, 1, 2). Contacts are kept in (i, j) order, so they follow the numbering.
void BM_SheetOrder(benchmark::State& state) {
  run_steps(state, "text-euler", 316, true, 1, static_cast<Order>(state.range(0)));
}
BENCHMARK(BM_SheetOrder)
    ->ArgName("order")
    ->DenseRange(0, 2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_SheetIntegrator(benchmark::State& state, const char* name) {
  run_steps(state, name, 100, true, 1);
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
