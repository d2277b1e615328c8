// Joint failure and durability (Sect. 2.3 "Onset of joint failure", Sect. 3.2; eq 17, 18, 27-29).
//
// Signs: compressive stress positive, tensile negative (eq 17), so σ_t < 0 < σ_c. Eq 27 as
// printed gives the compressive/shear rate −f_r σ_t/σ_c, which is positive for σ_t < 0 and would
// heal the joint; DESIGN.md item 2 fixes it to −f_r |σ_t|/σ_c so that durability never increases.
// Eq 29 lists a scaled shear strength σ̃_s; the shear criterion (eq 18) has no separate shear
// strength (its cohesion is μ|σ̃_t|), so it is read as |σ_s| > μ(σ_n − σ̃_t) with the stress σ_s.
// The checks are inline: they run once per bond per accepted step, next to bond_force.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string_view>

namespace qusi::contact {

/// How a joint is failing (or has failed).
enum class FailureMode : std::uint8_t {
  none,
  tension,            ///< σ_n < σ̃_t
  compression,        ///< σ_n > σ̃_c, shear criterion not met
  shear,              ///< Coulomb criterion met with σ_n ≤ 0
  compressive_shear,  ///< Coulomb criterion met with σ_n > 0
};

std::string_view to_string(FailureMode mode) noexcept;

/// True for the modes after which a failed bond becomes a collision contact (Sect. 2.1 (9):
/// "failed in pure compression or shear under compression").
inline bool becomes_collision(FailureMode mode) noexcept {
  return mode == FailureMode::compression || mode == FailureMode::compressive_shear;
}

/// Gradual weakening over many steps, or failure on the first step a criterion is exceeded.
enum class DurabilityMode : std::uint8_t { gradual, abrupt };

struct Strength {
  double compressive_Pa = 2.0e6;      ///< σ_c > 0
  double tensile_Pa = -0.5e6;         ///< σ_t < 0
  double friction_coefficient = 0.7;  ///< μ in eq 18
  double failure_rate_per_s = 1.0;    ///< f_r in eq 27
  DurabilityMode mode = DurabilityMode::gradual;
  double threshold = 0.0;  ///< D_c°: at or below this durability the joint has failed (≥ 0)
};

/// eq 17-18 with the strengths scaled by D_b (eq 29).
inline FailureMode failure_mode(double sigma_n_Pa, double sigma_s_Pa, double durability,
                                const Strength& strength) noexcept {
  const double sigma_t = strength.tensile_Pa * durability;      // eq 29
  const double sigma_c = strength.compressive_Pa * durability;  // eq 29
  if (sigma_n_Pa < sigma_t) return FailureMode::tension;        // eq 17
  const bool shear = std::abs(sigma_s_Pa) > strength.friction_coefficient * (sigma_n_Pa - sigma_t);
  if (shear)
    return sigma_n_Pa > 0.0 ? FailureMode::compressive_shear : FailureMode::shear;  // eq 18
  if (sigma_n_Pa > sigma_c) return FailureMode::compression;                        // eq 17
  return FailureMode::none;
}

/// eq 27 (sign fixed, see header): dD_b/dt for a joint in the given mode, 1/s (≤ 0).
inline double durability_rate(FailureMode mode, const Strength& strength) noexcept {
  switch (mode) {
    case FailureMode::none:
      return 0.0;
    case FailureMode::tension:
      return -strength.failure_rate_per_s;  // eq 27, second case
    case FailureMode::compression:
    case FailureMode::shear:
    case FailureMode::compressive_shear:
      // eq 27, third case, with |σ_t| (DESIGN.md item 2).
      return -strength.failure_rate_per_s * std::abs(strength.tensile_Pa) / strength.compressive_Pa;
  }
  return 0.0;
}

struct DurabilityStep {
  double durability = 1.0;  ///< D_b after the step
  FailureMode mode = FailureMode::none;
  double rate_per_s = 0.0;  ///< eq 27 rate used
  bool failed = false;      ///< D_b reached the threshold D_c°: the joint is no longer a bond
};

/// Advance D_b over an accepted step of length dt from the stresses at the end of the step.
/// Gradual: D_b + rate dt, stopped at D_c°. Abrupt: straight to D_c° when any criterion is met.
inline DurabilityStep advance_durability(double durability, double sigma_n_Pa, double sigma_s_Pa,
                                         const Strength& strength, double dt_s) noexcept {
  DurabilityStep out;
  out.mode = failure_mode(sigma_n_Pa, sigma_s_Pa, durability, strength);
  out.rate_per_s = durability_rate(out.mode, strength);
  if (out.mode == FailureMode::none) {
    out.durability = durability;
    return out;
  }
  const double next = strength.mode == DurabilityMode::abrupt ? strength.threshold
                                                              : durability + out.rate_per_s * dt_s;
  out.failed = next <= strength.threshold;
  out.durability = std::max(next, strength.threshold);
  return out;
}

}  // namespace qusi::contact
