// Series spring constants of a contact between two elements (eq 6-10).
#pragma once

namespace qusi::contact {

/// eq 8: springs in series, 1/k* = 1/k1 + 1/k2, written for stiffnesses per unit length.
/// Each side's stiffness is modulus * thickness / lever (eq 6-7: E h / d or G h / d), N/m².
/// eq 9 (modulus = E) and eq 10 (modulus = G) are this formula.
inline constexpr double series_stiffness(double modulus1_Pa, double thickness1_m, double lever1_m,
                                         double modulus2_Pa, double thickness2_m,
                                         double lever2_m) noexcept {
  const double a = modulus1_Pa * thickness1_m;
  const double b = modulus2_Pa * thickness2_m;
  return a * b / (a * lever2_m + b * lever1_m);
}

}  // namespace qusi::contact
