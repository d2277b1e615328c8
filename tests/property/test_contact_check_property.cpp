// No missed contact, ever (issue 10): random small bonded rows and lattices with weak random
// strengths (so that bonds fail in tension, compression and shear), random initial velocities and
// spins, an optional fixed element and a random uniform wind, run for 300 steps with the default
// stepper (text-euler); after every accepted step the brute-force contact check
// (core/model/contact_check.hpp) finds no overlapping pair without a bond or a candidate.
// With the fix of commit 2ea7222 reverted (a pair separated in tension is no candidate until the
// skin runs out) this property fails: an element swung back by its remaining bonds meets the
// neighbour it broke from with no force.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "cases/builders.hpp"
#include "cases/lattice.hpp"
#include "core/model/contact_check.hpp"
#include "core/model/world.hpp"
#include "core/model/world_dynamics.hpp"
#include "integrators/driver.hpp"
#include "integrators/registry.hpp"

namespace qusi::model {
namespace {

double uniform(double lo, double hi) {
  return lo + (hi - lo) * *rc::gen::inRange(0, 10001) / 10000.0;
}

class CheckEveryStep final : public integrators::StepObserver {
 public:
  explicit CheckEveryStep(const World& w) : world_(w) {}
  bool on_step(std::int64_t step, double t, const Vector& y, const StepReport&) override {
    for (const FailureEvent& e : world_.events()) {
      if (e.mode != contact::FailureMode::tension || e.t_s >= t) continue;
      for (const CollisionContact& c : world_.collisions()) {
        met_again_ = met_again_ || (c.i == e.i && c.j == e.j && c.touching);
      }
    }
    const auto v = check_contacts(world_, t, y);
    if (!v.empty() && first_.empty()) {
      std::ostringstream m;
      m << "step " << step << ", t = " << t << " s: elements " << v[0].i << " and " << v[0].j
        << " overlap by " << v[0].overlap_area_m2 << " m2 with no contact (" << v.size()
        << " pair(s))";
      first_ = m.str();
    }
    return first_.empty();
  }
  const std::string& first() const { return first_; }
  /// A pair whose bond failed in tension touched again later: the case of issue 10.
  bool met_again() const { return met_again_; }

 private:
  const World& world_;
  std::string first_;
  bool met_again_ = false;
};

RC_GTEST_PROP(ContactCheck, NoMissedContactInRandomBreakingPacks, ()) {
  WorldSpec ws;
  const double radius = ws.params.planet.radius_m;
  const double side_m = 1000.0;
  const double lat_deg = uniform(-70.0, 70.0);
  if (*rc::gen::arbitrary<bool>()) {
    const cases::BuilderParams p{
        {"count", *rc::gen::inRange(2, 7)}, {"side_m", side_m}, {"lat_deg", lat_deg}};
    ws.elements = make_elements(cases::build_elements("hexagon-row", p, radius), radius);
  } else {
    cases::HexLatticeSpec l;
    l.rows = *rc::gen::inRange(2, 5);
    l.cols = *rc::gen::inRange(2, 5);
    l.side_m = side_m;
    l.centre_lat_deg = lat_deg;
    l.perturbation = uniform(0.0, 0.15);
    l.seed = *rc::gen::inRange(1, 1000);
    ws.elements = make_elements(cases::hex_lattice(l), radius);
  }
  const int n = static_cast<int>(ws.elements.size());
  // Strengths up to 50 times below the defaults (σ_c = 2 MPa, σ_t = −0.5 MPa): against speeds
  // of 0.5 m/s (a bond strain of ~1e-3, a stress of ~1 MPa) bonds break within the run, the
  // tensile ones weaker so that tension, compression and shear all occur.
  contact::Strength& st = ws.params.bond.strength;
  st.compressive_Pa = uniform(1e5, 2e6);
  st.tensile_Pa = -uniform(1e4, 1e5);
  st.friction_coefficient = uniform(0.1, 1.0);
  st.failure_rate_per_s = uniform(0.5, 20.0);
  st.mode = *rc::gen::arbitrary<bool>() ? contact::DurabilityMode::abrupt
                                        : contact::DurabilityMode::gradual;
  ws.params.coriolis = *rc::gen::arbitrary<bool>();
  ws.motion.assign(n, Motion::free);
  if (*rc::gen::inRange(0, 3) == 0) ws.motion[0] = Motion::fixed;
  for (int e = 0; e < n; ++e) {
    if (ws.motion[e] == Motion::fixed) continue;
    const Vec2 v(uniform(-0.5, 0.5), uniform(-0.5, 0.5));
    // Spins up to 5e-4 rad/s move a 1 km element's corners at up to 0.5 m/s too.
    ws.elements[e].omega0_rad_s =
        omega_from_velocity(ws.elements[e].attitude0, v, uniform(-5e-4, 5e-4), radius);
  }
  if (*rc::gen::arbitrary<bool>()) {
    FieldConfig wind;
    wind.label = "wind";
    wind.uniform = {uniform(-20.0, 20.0), uniform(-20.0, 20.0)};
    ws.forcing.wind = make_forcing_field(wind);
  }
  World world(std::move(ws));
  const int bonds0 = static_cast<int>(world.bonds().size());
  // A fifth of the stiffness limit 1/ω_max: text-euler is stable below 2/ω_max.
  const double dt = 0.2 / std::sqrt(world.max_stiffness_rate2());
  WorldDynamics dyn(world);
  const auto stepper = integrators::make_stepper("text-euler");
  Vector y = world.initial_state();
  CheckEveryStep check(world);
  RC_ASSERT(check_contacts(world, 0.0, y).empty());
  integrators::integrate(*stepper, dyn, y, 0.0, 300 * dt, dt, &check);
  int tension = 0, other = 0;
  for (const FailureEvent& e : world.events()) {
    (e.mode == contact::FailureMode::tension ? tension : other) += 1;
  }
  RC_CLASSIFY(tension > 0, "a bond failed in tension");
  RC_CLASSIFY(other > 0, "a bond failed in compression or shear");
  RC_CLASSIFY(static_cast<int>(world.events().size()) == bonds0, "every bond failed");
  RC_CLASSIFY(check.met_again(), "a pair broken in tension met again");
  if (!check.first().empty()) RC_FAIL(check.first());
}

}  // namespace
}  // namespace qusi::model
