// The drift of the split steppers (text-euler, symplectic-euler, lie-verlet) and how they treat
// the gyroscopic group of the rigid formulation (docs/integrators.md "The gyroscopic term").
//
// With gyroscopic = "exact" (the default) and a model whose f holds kGyroscopic, the kicks leave
// that group out and the drift is the exact torque-free rigid-body flow, which moves q and Ω
// together (geom::free_rigid_flow): a free spinning floe then keeps its speed and its great circle
// to rounding. With "explicit", or for a model without the group (the paper formulation), the
// kicks hold every force group and the drift moves q at constant Ω: the text's literal scheme.
#pragma once

#include <cstdint>
#include <string_view>

#include "core/geom/quaternion.hpp"
#include "integrators/stepper.hpp"

namespace qusi::integrators {

enum class GyroscopicStep : std::uint8_t {
  exact,     ///< the drift is the exact free rigid-body flow; kicks without kGyroscopic
  explicit_  ///< −Ω × JΩ in the kicks with the other forces; drift at constant Ω
};

/// The option value's name ("exact", "explicit").
std::string_view gyroscopic_step_name(GyroscopicStep g) noexcept;

/// Whether this step's drift carries the gyroscopic group.
inline bool exact_drift(const Dynamics& dynamics, GyroscopicStep g) {
  return g == GyroscopicStep::exact && dynamics.gyroscopic();
}

/// The force groups of a kick: `groups` without kGyroscopic when the drift carries it.
inline std::uint32_t kick_groups(const Dynamics& dynamics, GyroscopicStep g, std::uint32_t groups) {
  return exact_drift(dynamics, g) ? groups & ~model::kGyroscopic : groups;
}

/// The synchronising half kick of the kick-then-drift steppers (text-euler, symplectic-euler;
/// docs/integrators.md "Synchronised energy"): the velocity block of y (Ω and the energy channels)
/// += dt/2 · f(t, y) over the kick's force groups, every group by forward Euler. One evaluation.
int half_kick(Dynamics& dynamics, GyroscopicStep g, Vector& y, double t, double dt);
/// The same with f(t, y) evaluated into `scratch` (its contents on entry do not matter), for a
/// stepper that has a state-sized buffer free between steps: at 10^6 elements a state-sized
/// temporary is 56 MB (docs/scaling.md).
int half_kick(Dynamics& dynamics, GyroscopicStep g, Vector& y, double t, double dt,
              Vector& scratch);

/// A split stepper's traits with gyroscopic = "explicit": its drift then moves q at constant Ω,
/// so it is no longer exact for the free rigid body.
inline StepperTraits explicit_gyroscopic_traits(StepperTraits t) noexcept {
  t.exact_flows &= ~static_cast<std::uint32_t>(kFreeRigidBody);
  return t;
}

/// Advance every body's (q, Ω) over dt with no forces: the exact free flow when the drift carries
/// the gyroscopic group, else q at constant Ω by `retraction` (Ω unchanged).
void drift(const Dynamics& dynamics, GyroscopicStep g, Vector& y, double dt,
           geom::Retraction retraction);

}  // namespace qusi::integrators
