// The named steppers, one row each (STYLE.md "Registries are explicit tables"). Case files,
// the CLI (`--integrator NAME`, `qusi list integrators`) and the conformance tests use this table
// and nothing else; adding a stepper is one file and one row in registry.cpp.
#pragma once

#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "integrators/stepper.hpp"

namespace qusi::integrators {

struct StepperInfo {
  std::string_view name;
  std::string_view description;
  /// Traits are declared once, by the stepper itself (Stepper::traits()).
  std::unique_ptr<Stepper> (*make)(const StepperOptions& options);
};

/// Every stepper, in a fixed order.
std::span<const StepperInfo> steppers() noexcept;

/// Make a stepper by name; an unknown name or option is a qusi::InputError listing what is
/// allowed.
std::unique_ptr<Stepper> make_stepper(std::string_view name, const StepperOptions& options = {});

/// The names, one per entry (for `qusi list integrators`).
std::vector<std::string> stepper_names();

}  // namespace qusi::integrators
