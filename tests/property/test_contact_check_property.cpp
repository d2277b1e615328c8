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

#include "core/model/contact_check.hpp"
#include "core/model/world.hpp"
#include "core/model/world_dynamics.hpp"
#include "integrators/driver.hpp"
#include "integrators/registry.hpp"
#include "tests/support/breaking_packs.hpp"

namespace qusi::model {
namespace {

using testing::uniform;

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
  WorldSpec ws = testing::breaking_pack();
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
