// qusi check-elements FILE: read and validate an element file (docs/element-format.md), detect
// the initial bonds (Sect. 2.1 step 2) and print a summary. Bad input (overlapping elements too)
// throws qusi::InputError, which main() turns into exit code 2; bond-restriction violations are
// warnings unless --strict.
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "app/commands.hpp"
#include "app/exit_codes.hpp"
#include "core/geom/types.hpp"
#include "core/model/bond_detection.hpp"
#include "core/model/contact_check.hpp"
#include "core/model/element_file.hpp"
#include "core/model/errors.hpp"

namespace qusi::app {
namespace {

struct CheckElementsOptions {
  std::string file;
  double radius_m = geom::kEarthRadius_m;
  double bond_rel_tol = model::BondDetectionParams{}.rel_tol;
  bool strict = false;
  int max_warnings = 20;
};

std::string number(double v, const char* fmt = "%.6g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

std::string describe(const model::BondViolation& v, const model::ElementFile& file) {
  std::ostringstream m;
  m << "element " << v.i << " (line " << file.records[v.i].line << ") side " << v.side_i
    << " and element " << v.j << " (line " << file.records[v.j].line << ") side " << v.side_j
    << ": " << model::to_string(v.kind);
  if (v.kind != model::BondViolationKind::ambiguous) {
    m << " (overlap " << number(v.overlap_m) << " m)";
  }
  m << "; not bonded (Sect. 2.3: bonds only between sides of equal length with aligned vertex "
       "pairs)";
  return m.str();
}

int run_check_elements(const CheckElementsOptions& opt) {
  const model::ElementFile file = model::read_element_file(opt.file);
  const std::vector<model::Element> elements = model::make_elements(file, opt.radius_m);
  const std::vector<std::uint8_t> flags = model::bond_flags(file);
  // A set that `qusi run` would refuse is bad input here too, and it is refused before bond
  // detection, whose seeds among N identical elements grow as N².
  if (const auto o = model::find_initial_overlap(elements, opt.radius_m)) {
    throw InputError(file.source + " (lines " + std::to_string(file.records[o->i].line) + " and " +
                     std::to_string(file.records[o->j].line) + "): " + model::describe(*o));
  }
  model::BondDetectionParams params;
  params.rel_tol = opt.bond_rel_tol;
  const model::BondDetectionResult bonds =
      model::detect_bonds(elements, flags, opt.radius_m, params);

  if (opt.strict && !bonds.violations.empty()) {
    throw InputError(
        file.source + ": " + std::to_string(bonds.violations.size()) +
        " bond-restriction violation(s), first: " + describe(bonds.violations.front(), file) +
        "; allowed with --strict: none (shared sides must match vertex for vertex)");
  }

  int count[3] = {0, 0, 0};
  double area_m2 = 0.0;
  int no_bond = 0;
  for (std::size_t e = 0; e < elements.size(); ++e) {
    ++count[static_cast<int>(elements[e].kind)];
    area_m2 += elements[e].area_m2();
    no_bond += flags[e] == 0;
  }
  std::cout << "file                " << file.source << "\n"
            << "sphere radius       " << number(opt.radius_m) << " m\n"
            << "elements            " << elements.size() << " (ice " << count[0] << ", coast "
            << count[1] << ", control " << count[2] << "; " << no_bond
            << " labelled bond = false)\n"
            << "total area          " << number(area_m2) << " m2 (" << number(area_m2 * 1e-6)
            << " km2; sum of the elements' gnomonic areas)\n"
            << "bonds               " << bonds.bonds.size() << "\n"
            << "max vertex mismatch " << number(bonds.max_mismatch_m, "%.3g") << " m (tolerance "
            << number(opt.bond_rel_tol, "%.3g") << " of the smaller element's mean side)\n"
            << "violations          " << bonds.violations.size() << "\n";
  int shown = 0;
  for (const model::BondViolation& v : bonds.violations) {
    if (shown == opt.max_warnings) {
      std::cerr << "qusi: warning: " << file.source << ": "
                << bonds.violations.size() - static_cast<std::size_t>(shown)
                << " more violation(s) not shown\n";
      break;
    }
    std::cerr << "qusi: warning: " << file.source << ": " << describe(v, file) << "\n";
    ++shown;
  }
  return kOk;
}

}  // namespace

void register_check_elements(CLI::App& app, Commands& commands) {
  auto opt = std::make_shared<CheckElementsOptions>();
  CLI::App* sub = app.add_subcommand(
      "check-elements",
      "Validate an element file (docs/element-format.md) and report elements, area and the "
      "initial bonds (Sect. 2.1 step 2)");
  sub->add_option("FILE", opt->file, "Element file (TOML)")->required();
  sub->add_option("--radius-m", opt->radius_m, "Sphere radius in metres")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--bond-tolerance", opt->bond_rel_tol,
                  "Vertex coincidence tolerance for bonds, relative to the smaller element's mean "
                  "side length, in (0, 0.1]")
      ->check(CLI::Range(1e-15, 0.1))
      ->capture_default_str();
  sub->add_flag("--strict", opt->strict,
                "Treat bond-restriction violations as bad input (exit code 2)");
  sub->footer(kExitCodeHelp);
  sub->callback([&commands, opt] { commands.action = [opt] { return run_check_elements(*opt); }; });
}

}  // namespace qusi::app
