// The dynamics seam (DESIGN.md): the continuous part of a step is an ODE y' = f(t, y), evaluated
// for frozen contact topology and damage; the discrete part runs once per accepted step in
// after_step. Integrators see the model only through this interface.
//
// State layout, for n free elements and k auxiliary channels:
//   y = [ q_0 .. q_{n-1} (4 each, Eigen order x y z w) | Ω_0 .. Ω_{n-1} (3 each) | a_0 .. a_{k-1} ]
// q is the attitude (local -> global, core/geom/quaternion.hpp), Ω the body-frame angular
// velocity (rad/s), a the accumulated work of each energy channel (J): a' = power. The q block is
// the "position" block and the Ω and a blocks the "velocity" block of split (symplectic) schemes.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "core/geom/quaternion.hpp"

namespace qusi::model {

using Vector = Eigen::VectorXd;

struct StateLayout {
  int bodies = 0;  ///< free elements
  int aux = 0;     ///< energy channels
  int q_offset() const noexcept { return 0; }
  int omega_offset() const noexcept { return 4 * bodies; }
  int aux_offset() const noexcept { return 7 * bodies; }
  int size() const noexcept { return 7 * bodies + aux; }
};

/// Additive groups of the right-hand side. A stepper may evaluate a subset (the text's scheme
/// treats Coriolis with AB2, IMEX treats the dissipative groups implicitly); the sum over all
/// groups is f. The kinematics group is q' = ½ q ∘ Ω; every other group contributes to Ω' and
/// to the power of its energy channels.
enum ForceGroup : std::uint32_t {
  kKinematics = 1u << 0,
  kElastic = 1u << 1,             ///< bond and collision elastic forces (conservative)
  kContactDissipation = 1u << 2,  ///< bond viscosity, collision friction and damping
  kDrag = 1u << 3,                ///< wind and ocean drag (eq 3)
  kCoriolis = 1u << 4,            ///< eq 4 with the physical sign
  kSlope = 1u << 5,               ///< eq 5
  kControl = 1u << 6,             ///< control-element traction and damping (Sect. 2.5)
  kGyroscopic = 1u << 7,          ///< −Ω × JΩ of the rigid formulation
  kAllGroups = 0xffu,
};

/// What after_step did; multistep steppers restart after a topology change.
struct StepReport {
  bool topology_changed = false;  ///< a bond failed, or a collision contact began or ended
  int bonds_failed = 0;
  int contacts_started = 0;
  int contacts_ended = 0;
};

class Dynamics {
 public:
  virtual ~Dynamics() = default;
  virtual StateLayout layout() const = 0;
  /// f restricted to `groups`, at (t, y). Calling it twice gives bitwise the same dydt; it never
  /// changes the model's state. dydt is resized to layout().size().
  virtual void rhs(double t, const Vector& y, Vector& dydt, std::uint32_t groups = kAllGroups) = 0;
  /// Discrete part after an accepted step ending at (t, y) of length dt: durability, bond ->
  /// collision transitions, contacts that begin or end, candidate refresh, and renormalisation
  /// of the quaternions when normalise_quaternions is set (for steppers that leave |q| = 1).
  virtual StepReport after_step(double t, Vector& y, double dt, bool normalise_quaternions) = 0;
  /// A description of what is wrong with y (a NaN, a quaternion that left the unit sphere),
  /// naming the element, or nothing when y is sound.
  virtual std::optional<std::string> state_fault(const Vector& y) const = 0;
  /// Whether f holds the gyroscopic group, kGyroscopic = −J⁻¹(Ω × JΩ) (the rigid formulation).
  /// A split stepper may then leave that group out of its kicks and move (q, Ω) of every body by
  /// the exact torque-free flow instead (geom::free_rigid_flow). A model that does not say so
  /// gets the explicit treatment, which is right for any f.
  virtual bool gyroscopic() const { return false; }
  /// J of free body k (0 ≤ k < layout().bodies) in its local frame (kg m²): the matrix of the
  /// gyroscopic group, symmetric with local z principal. Asked only when gyroscopic() holds.
  virtual Eigen::Matrix3d body_inertia(int k) const {
    throw std::logic_error("Dynamics::body_inertia(" + std::to_string(k) +
                           ") of a model without a gyroscopic group");
  }
  /// geom::rigid_axes of body_inertia(k), which a model may keep rather than derive each step.
  virtual geom::RigidAxes body_axes(int k) const { return geom::rigid_axes(body_inertia(k)); }
};

}  // namespace qusi::model
