// Energy growth per step of the steppers that are unstable on an undamped oscillation at every
// step length: |R(i y)|² with y = ω dt, R the amplification of one step on x' = i ω x (for a
// multistep method, its principal root). StepperTraits points at these; the energy audit
// predicts from them, over a run of N steps, the blow-ups it then accepts (docs/integrators.md
// "Stability on oscillations").
#pragma once

#include <algorithm>
#include <complex>

namespace qusi::integrators::stability {

/// Forward Euler, R = 1 + z: 1 + y².
inline double forward_euler(double y) {
  return 1.0 + y * y;
}

/// Two half kicks, each a forward-Euler step of dt/2 (Coriolis in lie-verlet's kicks):
/// |1 + i y/2|⁴.
inline double two_half_euler(double y) {
  const double g = 1.0 + 0.25 * y * y;
  return g * g;
}

/// Heun (explicit trapezoidal), R = 1 + z + z²/2: |R(i y)|² = 1 + y⁴/4.
inline double heun(double y) {
  return 1.0 + 0.25 * y * y * y * y;
}

/// Adams–Bashforth 2, the larger root of ζ² − (1 + 3z/2) ζ + z/2 = 0: 1 + y⁴/2 + O(y⁶).
inline double adams_bashforth2(double y) {
  const std::complex<double> z(0.0, y);
  const std::complex<double> b = 1.0 + 1.5 * z;
  const std::complex<double> d = std::sqrt(b * b - 2.0 * z);
  return std::max(std::norm(0.5 * (b + d)), std::norm(0.5 * (b - d)));
}

}  // namespace qusi::integrators::stability
