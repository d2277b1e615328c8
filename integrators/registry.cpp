#include "integrators/registry.hpp"

#include <vector>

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

// One row per stepper. Rows of steppers that live behind an optional adapter (SUNDIALS) are
// appended from that adapter's own table.
std::vector<StepperInfo> build_table() {
  std::vector<StepperInfo> t = {
      {"text-euler",
       "the model text's scheme (eq 44-46): Ω by Euler with AB2 Coriolis, then q, renormalised",
       &make_simple<TextEuler>},
  };
  return t;
}

}  // namespace

std::span<const StepperInfo> steppers() noexcept {
  static const std::vector<StepperInfo> table = build_table();
  return table;
}

std::unique_ptr<Stepper> make_stepper(std::string_view name, const StepperOptions& options) {
  for (const StepperInfo& s : steppers()) {
    if (s.name == name) return s.make(options);
  }
  std::string allowed;
  for (const StepperInfo& s : steppers()) allowed += (allowed.empty() ? "" : ", ") + std::string(s.name);
  throw InputError("unknown integrator '" + std::string(name) + "' (allowed: " + allowed + ")");
}

std::vector<std::string> stepper_names() {
  std::vector<std::string> out;
  for (const StepperInfo& s : steppers()) out.emplace_back(s.name);
  return out;
}

}  // namespace qusi::integrators
