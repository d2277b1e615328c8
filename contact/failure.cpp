#include "contact/failure.hpp"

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

}  // namespace qusi::contact
