#include "contact/failure.hpp"

#include <algorithm>
#include <cmath>

namespace qusi::contact {

std::string_view to_string(FailureMode mode) noexcept {
  switch (mode) {
    case FailureMode::none:
      return "none";
    case FailureMode::tension:
      return "tension";
    case FailureMode::compression:
      return "compression";
    case FailureMode::shear:
      return "shear";
    case FailureMode::compressive_shear:
      return "compressive-shear";
  }
  return "unknown";
}

FailureMode failure_mode(double sigma_n_Pa, double sigma_s_Pa, double durability,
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

double durability_rate(FailureMode mode, const Strength& strength) noexcept {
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

DurabilityStep advance_durability(double durability, double sigma_n_Pa, double sigma_s_Pa,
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
