// Boost.Odeint steppers on the model's state vector (Eigen::VectorXd with odeint's
// vector_space_algebra). All three integrate the quaternions in R⁴ and rely on after_step to
// project them back onto |q| = 1.
//  - odeint-rk4: runge_kutta4, fixed step.
//  - odeint-dopri5: controlled runge_kutta_dopri5, adaptive (options rtol, atol). The driver's
//    dt bounds the step. The FSAL derivative is recomputed at every step start, because
//    after_step may change the state (projection) or the right-hand side (damage).
//  - odeint-velocity-verlet: velocity_verlet on the second-order form of the kinematics in R⁴,
//    x = q, v = q̇ = ½ q ∘ Ω, ẍ = ½ v ∘ Ω + ½ x ∘ Ω̇ with Ω = 2 x⁻¹ ∘ v. Odeint evaluates the new
//    acceleration with the old velocity, so it is second order for position-dependent forces and
//    first order in velocity-dependent ones (drag, damping, gyroscopic, and the centripetal
//    ½ v ∘ Ω term, which is O(|Ω|²) and tiny for drifting floes). The energy channels are
//    integrated by the trapezoidal rule with the powers of the two evaluations. Kick-drift-kick
//    in effect (x_{n+1} = x_n + h v_n + h²/2 a_n, v_{n+1} = v_n + h/2 (a_n + a_{n+1})): the
//    velocities and channels it leaves are those of t_{n+1}, already synchronised.
#pragma once

#include <memory>

#include "integrators/registry.hpp"
#include "integrators/stepper.hpp"

namespace qusi::integrators {

std::unique_ptr<Stepper> make_odeint_rk4(const StepperOptions& options);
std::unique_ptr<Stepper> make_odeint_dopri5(const StepperOptions& options);
std::unique_ptr<Stepper> make_odeint_velocity_verlet(const StepperOptions& options);

}  // namespace qusi::integrators
