// Size limits on user input and the checked conversion of a number to a count or an index.
// Every number a reader turns into a count or an index goes through integral_in_range, and every
// element count is bounded by kMaxElements before anything is allocated, so that a typo or a
// corrupt file fails at once with a message instead of exhausting memory or running for hours
// (issue 10: readers that cannot be crashed).
#pragma once

#include <cstdint>
#include <optional>

namespace qusi::model {

/// Largest number of elements a case may build or an element file may hold
/// (docs/case-format.md, docs/element-format.md). The project aims at 10^6-element cases; 2e7
/// leaves a factor 20 of headroom: 2e7 hexagons of 1 km side cover 5.2e7 km², more than the
/// largest sea-ice cover of both hemispheres together (about 3.4e7 km²), so no physical case
/// needs more at the element sizes the model is meant for. It also keeps every element index far
/// below INT_MAX (element indices are int throughout the model), and a case this big already
/// needs memory of the order of 10 GB for its elements, contacts and state.
inline constexpr std::int64_t kMaxElements = 20'000'000;

/// value as an integer if it is finite, integral and in [lo, hi]; nullopt otherwise (NaN,
/// infinities, fractions, out of range). lo and hi must lie within ±2^53, where every integer
/// is exact as a double, so the comparison is exact and the cast cannot overflow.
constexpr std::optional<std::int64_t> integral_in_range(double value, std::int64_t lo,
                                                        std::int64_t hi) noexcept {
  if (!(value >= static_cast<double>(lo) && value <= static_cast<double>(hi))) {
    return std::nullopt;  // also NaN
  }
  const auto v = static_cast<std::int64_t>(value);
  if (static_cast<double>(v) != value) return std::nullopt;  // a fraction
  return v;
}

}  // namespace qusi::model
