// Element attitude as a unit quaternion, and the one place that moves an element.
//
// Convention (DESIGN.md "Conventions"): the code stores p, Eigen's active rotation that maps
// element-local vectors to global ones, global = p * local. The model text's q (eq 42,
// A = q̄ ∘ a ∘ q) is its conjugate: q_text = conj(p). With body-frame angular velocity Ω
// (element-local, rad/s) the kinematics of eq 43 reads ṗ = ½ p ∘ Ω, and a force along local +x
// accelerates the centroid towards local +x (eq 37 as meant). Signs are pinned by physical tests
// (tests/unit/test_quaternion.cpp), not by symbolic identities.
//
// Element-local frame: origin at the centroid, z radial outward, x/y spanning the tangent plane.
// The centroid's global unit vector is p * z; its velocity in local x/y is R (Ω_y, −Ω_x).
#pragma once

#include "core/geom/types.hpp"

namespace qusi::geom {

/// eq 38-40: the rotation that carries the north pole to the centroid along the great circle.
/// centroid need not be normalised but must be non-zero. At the south pole, where the great
/// circle is not unique, the rotation about the global +x axis is used.
Quat initial_attitude(const Vec3& centroid) noexcept;

/// Centroid unit vector of an element with attitude p (the image of local +z).
inline Vec3 centroid_unit(const Quat& p) noexcept {
  return p * Vec3::UnitZ();
}

/// Columns: local x, y, z axes in global components (eq 42 as a matrix).
inline Mat3 local_frame(const Quat& p) noexcept {
  return p.toRotationMatrix();
}

/// eq 43 in code convention: ṗ = ½ p ∘ (0, Ω). Returned as a (non-unit) quaternion.
Quat attitude_rate(const Quat& p, const Vec3& omega_body_rad_s) noexcept;

/// Exponential map of a rotation vector theta (rad): rotation by |theta| about theta/|theta|.
/// Accurate for |theta| -> 0 (Taylor branch).
Quat exp_map(const Vec3& theta_rad) noexcept;

/// Inverse of exp_map for a unit quaternion, choosing the rotation angle in [0, pi].
Vec3 log_map(const Quat& p) noexcept;

/// Inverse of the right Jacobian of SO(3): if p(t) = p0 ∘ exp_map(θ(t)) and ṗ = ½ p ∘ Ω, then
/// θ̇ = right_jacobian_inverse(θ) Ω. Used by the Lie-group (RKMK) integrators.
Mat3 right_jacobian_inverse(const Vec3& theta_rad) noexcept;

/// How an element is moved over a step at constant body angular velocity.
enum class Retraction {
  exponential,        ///< p ∘ exp_map(dt Ω): exact for constant Ω
  euler_renormalise,  ///< the text's eq 45-46: p + dt/2 p ∘ Ω, then normalised
};

/// The one function that moves an element: new attitude after dt at body angular velocity Ω.
/// The result is a unit quaternion (asserted in debug builds).
Quat move_element(const Quat& p, const Vec3& omega_body_rad_s, double dt_s,
                  Retraction retraction) noexcept;

/// Rotation matrix taking element-2-local components to element-1-local components
/// (Sect. 4.3: "the rotation matrix R that translates e2's local frame to that of e1").
inline Mat3 relative_rotation(const Quat& p1, const Quat& p2) noexcept {
  return (p1.conjugate() * p2).toRotationMatrix();
}

/// Sect. 4.3 ξ normalisation: drop the small radial component of a force mapped into another
/// element's frame and rescale the in-plane part so the magnitude is unchanged.
Vec2 xi_normalised(const Vec3& force_local) noexcept;

}  // namespace qusi::geom
