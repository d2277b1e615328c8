#include "core/geom/sfc.hpp"

#include <algorithm>
#include <cmath>

namespace qusi::geom {

std::uint64_t hilbert_index(std::array<std::uint32_t, 3> x, int bits) noexcept {
  // Skilling (2004), AxesToTranspose: undo the excess work of the inverse transform, then Gray
  // encode. x becomes the "transposed" index, whose bits interleaved give the curve index.
  const std::uint32_t m = std::uint32_t{1} << (bits - 1);
  for (std::uint32_t q = m; q > 1; q >>= 1) {
    const std::uint32_t p = q - 1;
    for (int i = 0; i < 3; ++i) {
      if (x[i] & q) {
        x[0] ^= p;  // invert the low bits of x[0]
      } else {
        const std::uint32_t t = (x[0] ^ x[i]) & p;  // exchange the low bits of x[0] and x[i]
        x[0] ^= t;
        x[i] ^= t;
      }
    }
  }
  for (int i = 1; i < 3; ++i) x[i] ^= x[i - 1];
  std::uint32_t t = 0;
  for (std::uint32_t q = m; q > 1; q >>= 1) {
    if (x[2] & q) t ^= q - 1;
  }
  for (int i = 0; i < 3; ++i) x[i] ^= t;
  std::uint64_t key = 0;
  for (int b = bits - 1; b >= 0; --b) {
    for (int i = 0; i < 3; ++i) key = (key << 1) | ((x[i] >> b) & 1u);
  }
  return key;
}

std::uint64_t morton_index(std::array<std::uint32_t, 3> x, int bits) noexcept {
  std::uint64_t key = 0;
  for (int b = bits - 1; b >= 0; --b) {
    for (int i = 0; i < 3; ++i) key = (key << 1) | ((x[i] >> b) & 1u);
  }
  return key;
}

std::array<std::uint32_t, 3> sfc_cell(const Vec3& unit, int bits) noexcept {
  const double n = std::ldexp(1.0, bits);
  std::array<std::uint32_t, 3> c{};
  for (int i = 0; i < 3; ++i) {
    const double v = std::floor(0.5 * (unit[i] + 1.0) * n);
    // Clamp in double before the cast (NaN maps to cell 0).
    c[i] = v >= n    ? static_cast<std::uint32_t>(n - 1.0)
           : v > 0.0 ? static_cast<std::uint32_t>(v)
                     : 0u;
  }
  return c;
}

std::uint64_t sfc_key(const Vec3& unit, SfcCurve curve) noexcept {
  const std::array<std::uint32_t, 3> c = sfc_cell(unit, kSfcBits);
  return curve == SfcCurve::hilbert ? hilbert_index(c, kSfcBits) : morton_index(c, kSfcBits);
}

std::vector<int> sfc_order(std::span<const Vec3> units, SfcCurve curve) {
  std::vector<std::pair<std::uint64_t, int>> keyed(units.size());
  for (std::size_t k = 0; k < units.size(); ++k) {
    keyed[k] = {sfc_key(units[k], curve), static_cast<int>(k)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<int> order(units.size());
  for (std::size_t k = 0; k < keyed.size(); ++k) order[k] = keyed[k].second;
  return order;
}

}  // namespace qusi::geom
