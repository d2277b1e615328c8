// qusi diagnose CASE RUN.h5: (re)compute a case's diagnostics ([diagnostics.arch]) on a run's
// output, e.g. after changing the section or the thresholds, without running it again.
#include <iostream>
#include <memory>

#include "app/commands.hpp"
#include "app/exit_codes.hpp"
#include "cases/arch_diagnostics.hpp"
#include "cases/case_config.hpp"
#include "cases/case_library.hpp"
#include "core/model/errors.hpp"

namespace qusi::app {

void register_diagnose(CLI::App& app, Commands& commands) {
  auto* cmd = app.add_subcommand(
      "diagnose",
      "Compute the case's diagnostics ([diagnostics.arch]: area flux, arch formation and "
      "position, damage maps, stresses) on a run's output and write them into it");
  cmd->footer(std::string(kExitCodeHelp) +
              "\nWrites RUN.h5:/diagnostics/arch (replacing an earlier one); docs/"
              "arch-diagnostics.md.");
  struct Args {
    std::string case_file, run_file;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("CASE", args->case_file, "Case file (TOML) or shipped case name")->required();
  cmd->add_option("RUN", args->run_file, "The run's HDF5 output")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->callback([args, &commands] {
    commands.action = [args] {
      const cases::CaseConfig config = cases::load_case(args->case_file);
      if (!config.arch.enabled) {
        throw InputError(args->case_file +
                         ": the case has no diagnostics to compute; allowed: a case with a "
                         "[diagnostics.arch] table (docs/case-format.md)");
      }
      const cases::ArchSummary s = cases::analyse_arch_run(
          args->run_file, config.arch, config.params.planet.radius_m, args->case_file);
      std::cout << "diagnostics of " << args->run_file << " (" << s.frames << " frames):";
      for (const auto& [name, value] : s.scalars()) std::cout << " " << name << " = " << value;
      std::cout << "\n";
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace qusi::app
