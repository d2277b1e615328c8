#include "integrators/registry.hpp"

#include <array>

#include "core/model/errors.hpp"
#include "integrators/text_euler.hpp"

namespace qusi::integrators {

namespace {

void no_options(std::string_view name, const StepperOptions& options) {
  if (!options.empty()) {
    throw InputError("integrator " + std::string(name) + " takes no options (got '" +
                     options.begin()->first + "')");
  }
}

template <class T>
std::unique_ptr<Stepper> make_simple(const StepperOptions& options) {
  auto s = std::make_unique<T>();
  no_options(s->name(), options);
  return s;
}

const std::array kSteppers = {
    StepperInfo{
        "text-euler",
        "the model text's scheme (eq 44-46): Ω by Euler with AB2 Coriolis, then q, renormalised",
        &make_simple<TextEuler>},
};

}  // namespace

std::span<const StepperInfo> steppers() noexcept {
  return kSteppers;
}

std::unique_ptr<Stepper> make_stepper(std::string_view name, const StepperOptions& options) {
  for (const StepperInfo& s : kSteppers) {
    if (s.name == name) return s.make(options);
  }
  std::string allowed;
  for (const StepperInfo& s : kSteppers)
    allowed += (allowed.empty() ? "" : ", ") + std::string(s.name);
  throw InputError("unknown integrator '" + std::string(name) + "' (allowed: " + allowed + ")");
}

std::vector<std::string> stepper_names() {
  std::vector<std::string> out;
  for (const StepperInfo& s : kSteppers) out.emplace_back(s.name);
  return out;
}

}  // namespace qusi::integrators
