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

/// Attitude and body angular velocity of one rigid body.
struct RigidMotion {
  Quat attitude;     ///< local -> global
  Vec3 omega_rad_s;  ///< body frame
};

/// The exact torque-free motion over dt of a rigid body turning about a fixed point (the
/// sphere's centre): J Ω̇ + Ω × JΩ = 0 with ṗ = ½ p ∘ Ω, J the inertia tensor in the body frame
/// (kg m²), symmetric, positive definite and with the local z axis principal (J_xz = J_yz = 0).
/// Moves p only through move_element (exponential retractions).
///
/// Axisymmetric J = diag(A, A, C): the body angular momentum L = JΩ precesses about z at
/// ν = (A − C) Ω_z / A, Ω(t) = (Rz(−νt) (Ω_x, Ω_y), Ω_z), p(t) = p ∘ exp(t (Ω − ν ẑ)) ∘ exp(t ν ẑ):
/// exact to rounding. General J (a polygon without a threefold symmetry axis): with the in-plane
/// principal moments A ≥ B along unit axes u, v, the kinetic energy splits as
/// T = (L_u² + L_v²)/(2A) + L_z²/(2C) + (1/B − 1/A) L_v²/2, a symmetric top plus a rotation about
/// v at the constant rate (1/B − 1/A) L_v; both flows are exact, and Strang's composition
/// (half v-rotation, top, half v-rotation) keeps |L| and the global L to rounding and the energy to
/// O((dt (1 − B/A) Ω)²) without drift (McLachlan 1993, Reich 1994). The splitting error is of
/// relative size (A − B)/A, which is ~ (floor size / R)² on a sphere.
RigidMotion free_rigid_flow(const Quat& p, const Vec3& omega_body_rad_s, const Mat3& inertia_kg_m2,
                            double dt_s) noexcept;

/// What free_rigid_flow derives from J: the in-plane principal moment A, C = J_zz, the axis v of
/// the smaller in-plane moment B, μ = 1/B − 1/A, and the 2 × 2 block for Ω = J⁻¹ L. A body's J
/// is constant, so a caller that steps it many times derives these once (rigid_axes).
struct RigidAxes {
  double a = 0.0, c = 0.0, mu = 0.0;
  Vec3 v = Vec3::Zero();
  double jxx = 0.0, jyy = 0.0, jxy = 0.0, det = 0.0;
};
RigidAxes rigid_axes(const Mat3& inertia_kg_m2) noexcept;
/// free_rigid_flow with the axes of inertia_kg_m2 given (bitwise the same result).
RigidMotion free_rigid_flow(const Quat& p, const Vec3& omega_body_rad_s, const Mat3& inertia_kg_m2,
                            const RigidAxes& axes, double dt_s) noexcept;

/// Rotation matrix taking element-2-local components to element-1-local components
/// (Sect. 4.3: "the rotation matrix R that translates e2's local frame to that of e1").
inline Mat3 relative_rotation(const Quat& p1, const Quat& p2) noexcept {
  return (p1.conjugate() * p2).toRotationMatrix();
}

/// Sect. 4.3 ξ normalisation: drop the small radial component of a force mapped into another
/// element's frame and rescale the in-plane part so the magnitude is unchanged.
Vec2 xi_normalised(const Vec3& force_local) noexcept;

}  // namespace qusi::geom
