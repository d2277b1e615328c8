// Synchronised energy of the leapfrog-type steppers (issue 12; docs/integrators.md "Synchronised
// energy"): text-euler and symplectic-euler leave Ω half a step behind q, so the energy of the
// state as stepped swings by O(dt) on a conservative run; Stepper::synchronise moves Ω to the time
// of q, and the energy of that state stays within O(dt²). These tests fail if synchronise is a
// no-op, if a stepper's declaration is not the one derived, if the map is not pure, or if
// sampling energy changes the run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <string_view>

#include "cases/case_config.hpp"
#include "core/model/element.hpp"
#include "core/model/world_dynamics.hpp"
#include "integrators/driver.hpp"
#include "integrators/registry.hpp"
#include "verification/analytic_cases.hpp"

namespace qusi::verification {
namespace {

using model::Vector;

// The derivation in integrators/text_euler.cpp: kick-then-drift steppers hold Ω of the half step;
// kick-drift-kick ones end each step synchronised. Every other stepper integrates (q, Ω) together.
const std::set<std::string, std::less<>> kStaggered = {"text-euler", "symplectic-euler"};

// Calls synchronise on a copy of every post-step state, and keeps the last one.
class Synchroniser final : public integrators::StepObserver {
 public:
  Synchroniser(const integrators::Stepper& s, model::Dynamics& d, double dt)
      : stepper_(s), dyn_(d), dt_(dt) {}
  bool on_step(std::int64_t, double t, const Vector& y, const model::StepReport&) override {
    synced = y;
    evaluations += stepper_.synchronise(dyn_, synced, t, dt_);
    return true;
  }
  Vector synced;
  int evaluations = 0;

 private:
  const integrators::Stepper& stepper_;
  model::Dynamics& dyn_;
  double dt_;
};

// Every stepper of the registry, on a bonded pair and on a drifting floe with drag and Coriolis
// (text-euler's AB2 history): staggered exactly when derived; then synchronise changes Ω and the
// channels only, costs one evaluation, is repeatable bitwise, leaves the stepper's restart state
// alone and the run bitwise the run without it. Non-staggered steppers: y unchanged, no cost.
TEST(SynchronisedEnergy, OnlyTheKickThenDriftSteppersMoveTheirVelocitiesAndTheMapIsPure) {
  for (const char* case_name : {"verify-bond-oscillation", "verify-drag-terminal-coriolis"}) {
    const AnalyticCase* c = find_analytic_case(case_name);
    ASSERT_NE(c, nullptr);
    const cases::CaseConfig config = analytic_config(*c);
    const double dt = config.time.dt_s;
    const double t_end = 10.0 * dt;
    for (const integrators::StepperInfo& info : integrators::steppers()) {
      SCOPED_TRACE(std::string(case_name) + " " + std::string(info.name));
      const auto run = [&](bool sync, Vector& y, std::vector<double>& state, Vector& synced) {
        model::World world(cases::make_world_spec(config));
        model::WorldDynamics dyn(world);
        auto stepper = info.make({});
        y = world.initial_state();
        Synchroniser obs(*stepper, dyn, dt);
        integrators::integrate(*stepper, dyn, y, 0.0, t_end, dt, sync ? &obs : nullptr);
        state = stepper->save_state();
        if (!sync) return 0;
        const std::vector<double> before = stepper->save_state();
        Vector again = y;
        const int n = stepper->synchronise(dyn, again, t_end, dt);
        EXPECT_EQ(stepper->save_state(), before) << "synchronise changed the stepper's state";
        EXPECT_EQ(again, obs.synced) << "synchronise is not repeatable bitwise";
        synced = obs.synced;
        return n;
      };
      Vector y_plain, y_sync, synced, unused;
      std::vector<double> state_plain, state_sync;
      run(false, y_plain, state_plain, unused);
      const int n = run(true, y_sync, state_sync, synced);
      EXPECT_EQ(y_sync, y_plain) << "synchronising changed the run";
      EXPECT_EQ(state_sync, state_plain) << "synchronising changed the stepper's history";
      auto stepper = info.make({});
      const bool staggered = kStaggered.count(info.name) > 0;
      EXPECT_EQ(stepper->traits().staggered_velocity, staggered);
      const model::StateLayout l = model::World(cases::make_world_spec(config)).layout();
      if (!staggered) {
        EXPECT_EQ(n, 0);
        EXPECT_EQ(synced, y_sync) << "a stepper without staggered velocities moved its state";
        continue;
      }
      EXPECT_EQ(n, 1);
      const Eigen::Index w0 = l.omega_offset(), nw = 3 * l.bodies;
      EXPECT_EQ(synced.head(w0), y_sync.head(w0)) << "synchronise moved the positions";
      // The half kick (dt/2) Ω̇ is orders of magnitude above the rounding of Ω: a no-op fails.
      EXPECT_GT((synced.segment(w0, nw) - y_sync.segment(w0, nw)).norm(),
                1e-6 * y_sync.segment(w0, nw).norm())
          << "synchronise left Ω where it was";
    }
  }
}

struct Drift {
  double sync = 0.0, raw = 0.0;
};

Drift drift(const AnalyticCase& c, double dt_s, const char* integrator) {
  RunSettings s;
  s.integrator = integrator;
  s.dt_s = dt_s;
  s.record_trace = false;
  s.compute_error = false;
  const CaseRun r = run_analytic(c, s);
  EXPECT_FALSE(r.failed) << r.failure;
  return {r.max_rel_energy_drift, r.max_rel_energy_drift_raw};
}

// The swings of text-euler at dt, dt/2, dt/4 (printed: the table of docs/integrators.md), raw
// against synchronised. Both cases start with no force (bond at rest length, elements apart), so
// the synchronised run is exactly Störmer-Verlet's from the same initial state.
TEST(SynchronisedEnergy, TextEulerSwingFallsAtSecondOrderAndTheRawOneAtFirst) {
  for (const char* name : {"verify-bond-oscillation", "verify-collision-head-on"}) {
    const AnalyticCase* c = find_analytic_case(name);
    ASSERT_NE(c, nullptr);
    const cases::CaseConfig config = analytic_config(*c);
    const double dt = config.time.dt_s;
    Drift d[3];
    for (int k = 0; k < 3; ++k) {
      const double h = dt / std::pow(2.0, k);
      d[k] = drift(*c, h, "text-euler");
      const Drift verlet = drift(*c, h, "lie-verlet");
      std::printf("%-25s dt %-6g raw %.3e  synchronised %.3e  lie-verlet %.3e\n", name, h, d[k].raw,
                  d[k].sync, verlet.raw);
      // Conjugacy: the synchronised text-euler state is the Verlet state (the retractions differ
      // by O(dt³) a step: euler-renormalise against the exponential map). Measured equal to 5
      // digits at every level of both cases.
      EXPECT_NEAR(d[k].sync, verlet.raw, 1e-3 * verlet.raw) << name << " dt " << h;
    }
    const double order_sync = std::log2(d[0].sync / d[1].sync);
    const double order_raw = std::log2(d[0].raw / d[1].raw);
    std::printf(
        "%-25s order dt -> dt/2: raw %.2f, synchronised %.2f; dt/2 -> dt/4: raw %.2f, "
        "synchronised %.2f\n",
        name, order_raw, order_sync, std::log2(d[1].raw / d[2].raw),
        std::log2(d[1].sync / d[2].sync));
    // Second order in the synchronised energy, and the raw energy not (measured 1.11 and 1.02: a
    // hook that did nothing would leave the synchronised order there too).
    EXPECT_GE(order_sync, 1.8) << name;
    EXPECT_LT(order_raw, 1.5) << name;
    // The raw swing is ~8 (bond) and ~58 (collision) times the synchronised one at the case dt.
    EXPECT_LT(d[0].sync, 0.25 * d[0].raw) << name;
    // The bound, from Störmer-Verlet on x'' = −ω²x, which keeps ½v² + ½ω²(1 − x)x² exactly with
    // x = (ωh)²/4: from a start at x = 0 the relative energy is off by up to x/(1 − x) at the
    // turning points. Both pairs are the same hexagons, and face on the collision's overlap is
    // A = b_w δ with b_w = s̄ = the side, so eq 31's potential is the spring K = k* b_w²/s̄ =
    // k* w_b of the bond (eq 9): ω² = K/(m/2) for both. In the bond case half the energy is the
    // centre of mass's drift (one element starts at rest), which the scheme carries exactly:
    // half of x/(1 − x) there. Measured 1.00755e-2 against 1.00755e-2 predicted (bond, dt 0.4 s)
    // and 3.0879e-4 against 3.0874e-4 (collision, dt 0.05 s); ±2 % for the bond's geometric
    // nonlinearity (~1e-6) and the touch falling inside a step.
    const double side = config.elements.builder_params.count("side_m")
                            ? config.elements.builder_params.at("side_m")
                            : 1000.0;
    const double youngs = config.elements.builder_params.count("youngs_modulus_Pa")
                              ? config.elements.builder_params.at("youngs_modulus_Pa")
                              : 1.0e9;
    const double apothem = 0.5 * std::sqrt(3.0) * side;
    const double area = 1.5 * std::sqrt(3.0) * side * side;
    // Per unit thickness: k* w_b = E h w_b/(2 a) (eq 9 with apothem levers), m = ρ h A.
    const double w2 =
        (youngs * side / (2.0 * apothem)) / (0.5 * model::Material{}.density_kg_m3 * area);
    const bool pair_at_rest = std::string_view(name) == "verify-collision-head-on";
    const double x = 0.25 * w2 * dt * dt;
    const double predicted = (pair_at_rest ? 1.0 : 0.5) * x / (1.0 - x);
    std::printf("%-25s predicted %.5e\n", name, predicted);
    EXPECT_LT(d[0].sync, 1.02 * predicted) << name;
    EXPECT_GT(d[0].sync, 0.98 * predicted) << name;
  }
}

}  // namespace
}  // namespace qusi::verification
