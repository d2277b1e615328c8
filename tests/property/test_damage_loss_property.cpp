// No discrete step books more loss than the elastic energy it releases (issue 11): random small
// bonded rows and lattices with weak random strengths (bonds fail in tension, compression and
// shear), random α, β ≤ 1, both transition rules (solve-32-33, eq34-literal), D_c capped or not,
// random post-failure weakening (Γ, D_t: eq 36 and the residual A_o resets), run with the
// default stepper. Around every after_step the damage loss it books,
//     booked   = Δ world.damage_loss_J(),
// is compared with the drop of the elastic energy at the same (t, y),
//     released = (bond_J + collision_J) before − (bond_J + collision_J) after,
// both from WorldDynamics::energies. after_step moves nothing (the quaternions are renormalised
// before the "before" snapshot, so that renormalisation is not counted as a release), so every
// joule the discrete step takes out of the elastic terms must be booked, and nothing more:
// booked ≥ 0 and booked = released, to rounding.
//
// Tolerance: unchanged contacts are recomputed bitwise identically (same inputs, same code), so
// the two sides differ only by the rounding of the terms that changed and of the summations.
// A bond energy is a sum of four products of up to five factors (≤ ~10 ε relative), and a
// changed contact enters three times (W before, W after, and the booked W (1 − D'/D) of eq 28 or
// W_b − W^c of a transition): ≤ ~30 ε of its energy. Summing n contacts adds ≤ n ε Σ|W| per
// side. And the booked loss is read as the difference of the accumulated damage_loss_J L, whose
// addition rounds to ε L. Hence tol = (n + 32) ε (E_before + E_after) + 2 ε L_after, with
// E = bond_J + collision_J: equality to rounding (~1e-14 relative), far below any booking error
// (a whole W_b, or a W_b − β W⊥_b term).
//
// Breaking the booking once (the transition booking W_b twice, r.energy_J counted two times in
// after_step) makes this property fail at the first compressive failure: booked exceeds
// released by W_b.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <utility>
#include <vector>

#include "core/model/world.hpp"
#include "core/model/world_dynamics.hpp"
#include "integrators/driver.hpp"
#include "integrators/registry.hpp"
#include "tests/support/breaking_packs.hpp"

namespace qusi::model {
namespace {

using testing::uniform;

// WorldDynamics with an audit around every after_step.
class AuditedDynamics final : public Dynamics {
 public:
  explicit AuditedDynamics(WorldDynamics& d) : d_(d) {}
  StateLayout layout() const override { return d_.layout(); }
  void rhs(double t, const Vector& y, Vector& dydt, std::uint32_t groups) override {
    d_.rhs(t, y, dydt, groups);
  }
  std::optional<std::string> state_fault(const Vector& y) const override {
    return d_.state_fault(y);
  }
  StepReport after_step(double t, Vector& y, double dt, bool normalise) override {
    const StateLayout l = layout();
    if (normalise) {
      for (int k = 0; k < l.bodies; ++k) y.segment<4>(l.q_offset() + 4 * k).normalize();
    }
    World& w = d_.world();
    std::map<std::pair<int, int>, contact::CollisionState> memory;
    for (const CollisionContact& c : w.collisions()) memory[{c.i, c.j}] = c.state;
    const std::size_t contacts = w.bonds().size() + w.collisions().size();
    const EnergySnapshot before = d_.energies(t, y);
    const StepReport r = d_.after_step(t, y, dt, false);
    const EnergySnapshot after = d_.energies(t, y);
    const double booked = after.damage_loss_J - before.damage_loss_J;
    const double e0 = before.bond_J + before.collision_J;
    const double e1 = after.bond_J + after.collision_J;
    const double released = e0 - e1;
    const double eps = std::numeric_limits<double>::epsilon();
    const double tol = (static_cast<double>(contacts) + 32.0) * eps * (e0 + e1) +
                       2.0 * eps * std::abs(after.damage_loss_J);
    // Which kinds of discrete change this step made (for the classification).
    failures_ += r.bonds_failed;
    for (const CollisionContact& c : w.collisions()) {
      const auto it = memory.find({c.i, c.j});
      if (it == memory.end()) continue;
      if (c.state.durability < it->second.durability) ++weakenings_;
      if (c.state.overlap_offset_m2 != it->second.overlap_offset_m2 && c.state.durability < 1.0 &&
          c.state.durability == it->second.durability) {
        ++resets_;
      }
    }
    if (booked > 0.0) ++lossy_steps_;
    if (first_.empty() && (booked < -tol || std::abs(booked - released) > tol)) {
      std::ostringstream m;
      m.precision(17);
      m << "t = " << t << " s: booked " << booked << " J, released " << released << " J (elastic "
        << e0 << " -> " << e1 << " J, tolerance " << tol << " J, " << r.bonds_failed
        << " bond(s) failed)";
      first_ = m.str();
    }
    return r;
  }
  const std::string& first() const { return first_; }
  int failures() const { return failures_; }
  int weakenings() const { return weakenings_; }
  int resets() const { return resets_; }
  int lossy_steps() const { return lossy_steps_; }

 private:
  WorldDynamics& d_;
  std::string first_;
  int failures_ = 0, weakenings_ = 0, resets_ = 0, lossy_steps_ = 0;
};

RC_GTEST_PROP(DamageLoss, NoDiscreteStepBooksMoreThanTheElasticEnergyItReleases, ()) {
  // The weak random packs of tests/support/breaking_packs.hpp (as in the contact-check property:
  // bonds break in tension, compression and shear within the run), with random durability
  // thresholds, transitions and eq 36 crushing of the collision contacts that replace the bonds.
  WorldSpec ws = testing::breaking_pack();
  ws.params.bond.strength.threshold = *rc::gen::arbitrary<bool>() ? 0.0 : uniform(0.1, 0.6);
  contact::TransitionParams& tp = ws.params.bond.transition;
  tp.alpha = uniform(0.05, 1.0);
  tp.beta = uniform(0.0, 1.0);
  tp.rule = *rc::gen::arbitrary<bool>() ? contact::TransitionRule::solve_32_33
                                        : contact::TransitionRule::eq34_literal;
  tp.durability = *rc::gen::arbitrary<bool>() ? contact::TransitionDurability::capped
                                              : contact::TransitionDurability::uncapped;
  ws.params.collision.weakening.gamma = uniform(0.5, 20.0);
  ws.params.collision.weakening.residual_threshold = uniform(0.0, 0.9);
  ws.params.collision.containment = ContainmentPolicy::warn;
  World world(std::move(ws));
  const double dt = 0.2 / std::sqrt(world.max_stiffness_rate2());
  WorldDynamics dyn(world);
  AuditedDynamics audited(dyn);
  const auto stepper = integrators::make_stepper("text-euler");
  Vector y = world.initial_state();
  integrators::integrate(*stepper, audited, y, 0.0, 300 * dt, dt);
  int transitions = 0;
  for (const FailureEvent& e : world.events()) transitions += e.became_collision ? 1 : 0;
  RC_CLASSIFY(transitions > 0, "a bond became a collision contact");
  RC_CLASSIFY(transitions > 0 && tp.alpha < 1.0 && tp.beta < 1.0, "a transition with α, β < 1");
  RC_CLASSIFY(transitions > 0 && tp.rule == contact::TransitionRule::eq34_literal,
              "a transition with eq34-literal");
  RC_CLASSIFY(transitions > 0 && tp.durability == contact::TransitionDurability::uncapped,
              "a transition with D_c uncapped");
  RC_CLASSIFY(audited.weakenings() > 0, "post-failure weakening (eq 36)");
  RC_CLASSIFY(audited.resets() > 0, "a residual-regime A_o reset");
  RC_CLASSIFY(audited.failures() == 0 && audited.lossy_steps() > 0, "loss without failure");
  if (!audited.first().empty()) RC_FAIL(audited.first());
}

}  // namespace
}  // namespace qusi::model
