// The contact laws, named once. Case files and reports refer to laws and their variants by these
// stable names; `qusi list laws` prints the table; docs/equations.md maps every equation number to
// its function. Adding a variant is one enum value and one row here.
#pragma once

#include <optional>
#include <span>
#include <string_view>

#include "contact/bond.hpp"
#include "contact/collision.hpp"
#include "contact/failure.hpp"
#include "contact/transition.hpp"

namespace qusi::contact {

struct LawInfo {
  std::string_view name;       ///< stable name
  std::string_view equations;  ///< equation numbers of Part I it implements
  std::string_view function;   ///< implementing function
  std::string_view summary;
};

/// Every contact law, in the order of the text.
std::span<const LawInfo> laws() noexcept;

/// A named value of a selectable variant.
template <class Enum>
struct VariantName {
  Enum value;
  std::string_view name;
  std::string_view summary;
};

std::span<const VariantName<BondNormal>> bond_normal_names() noexcept;
std::span<const VariantName<BondCouple>> bond_couple_names() noexcept;
std::span<const VariantName<DurabilityMode>> durability_mode_names() noexcept;
std::span<const VariantName<TransitionRule>> transition_rule_names() noexcept;
std::span<const VariantName<TransitionDurability>> transition_durability_names() noexcept;
std::span<const VariantName<FrictionCap>> friction_cap_names() noexcept;
std::span<const VariantName<FrictionLaw>> friction_law_names() noexcept;

/// Look a variant up by name; nullopt if unknown (the caller lists the allowed names).
template <class Enum>
std::optional<Enum> find_variant(std::span<const VariantName<Enum>> table,
                                 std::string_view name) noexcept {
  for (const auto& row : table) {
    if (row.name == name) return row.value;
  }
  return std::nullopt;
}

template <class Enum>
std::string_view variant_name(std::span<const VariantName<Enum>> table, Enum value) noexcept {
  for (const auto& row : table) {
    if (row.value == value) return row.name;
  }
  return "unknown";
}

}  // namespace qusi::contact
