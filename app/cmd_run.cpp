// qusi run CASE.toml [--integrator NAME] [--dt S] [--t-end S] [--out FILE.h5] [--overwrite]
//                    [--force-dt] [--restart FILE.h5 [--frame K]] [--check-contacts] [--quiet]
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>

#include "app/commands.hpp"
#include "app/exit_codes.hpp"
#include "app/runner.hpp"
#include "cases/case_library.hpp"
#include "core/model/errors.hpp"

namespace qusi::app {

void register_run(CLI::App& app, Commands& commands) {
  auto* cmd = app.add_subcommand("run", "Run a case file and write its HDF5 output");
  cmd->footer(std::string(kExitCodeHelp) +
              "\nThe case format is docs/case-format.md; the output layout docs/output-format.md.");
  struct Args {
    std::string case_file;
    std::string integrator, out, restart;
    double dt = 0.0, t_end = 0.0;
    long long frame = -1;
    bool overwrite = false, force_dt = false, quiet = false, check_contacts = false;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("CASE", args->case_file, "Case file (TOML), or the name of a shipped case")
      ->required();
  cmd->add_option("--integrator", args->integrator, "Stepper name (qusi list integrators)");
  cmd->add_option("--dt", args->dt, "Time step, s (overrides time.dt_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--t-end", args->t_end, "End time, s (overrides time.t_end_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", args->out, "Output file (overrides output.file)");
  cmd->add_flag("--overwrite", args->overwrite, "Replace an existing output file");
  cmd->add_flag("--force-dt", args->force_dt, "Run even if dt exceeds the stiffness limit");
  cmd->add_option("--restart", args->restart,
                  "Continue the run saved in this output file (appends to it)");
  cmd->add_option("--frame", args->frame, "Frame to restart from (default: the last)");
  cmd->add_flag("--check-contacts", args->check_contacts,
                "After every step, check by brute force (O(N^2)) that every overlapping pair has a "
                "bond or a collision candidate; a missed contact stops the run (exit code 3)");
  cmd->add_flag("--quiet", args->quiet, "No progress bar or summary");
  cmd->callback([args, &commands] {
    commands.action = [args] {
      // A path to a case file, or the name of a case shipped with the program (qusi list cases).
      const bool is_file = std::filesystem::exists(args->case_file);
      std::optional<cases::CaseConfig> shipped;
      if (!is_file) shipped = cases::find_case(args->case_file);
      if (!is_file && !shipped) {
        throw InputError(args->case_file +
                         ": no such case file, and no shipped case of that name "
                         "(qusi list cases)");
      }
      const cases::CaseConfig config = is_file ? cases::read_case_file(args->case_file) : *shipped;
      RunOptions opt;
      if (!args->integrator.empty()) opt.integrator = args->integrator;
      if (args->dt > 0) opt.dt_s = args->dt;
      if (args->t_end > 0) opt.t_end_s = args->t_end;
      if (!args->out.empty()) opt.output = args->out;
      if (!args->restart.empty()) opt.restart = args->restart;
      opt.restart_frame = args->frame;
      opt.overwrite = args->overwrite;
      opt.force_dt = args->force_dt;
      opt.check_contacts = args->check_contacts;
      opt.progress = !args->quiet && isatty(fileno(stderr));
      const RunSummary s = run_case(config, opt);
      if (!args->quiet) {
        const double e_scale = std::max({std::abs(s.initial.total_J()), std::abs(s.final.total_J()),
                                         s.final.inputs_J(), s.final.losses_J(), 1e-300});
        std::cout << "case " << config.name << ": " << s.steps << " steps to t = " << s.t_end_s
                  << " s with " << s.integrator << " in " << std::setprecision(3) << s.wall_s
                  << " s (" << (s.wall_s > 0 ? static_cast<double>(s.steps) / s.wall_s : 0.0)
                  << " steps/s)\n"
                  << "  output " << s.output.string() << " (" << s.frames << " frames); bonds "
                  << s.bonds_initial << " -> " << s.bonds_final << "\n"
                  << "  energy budget: max |residual| = " << s.max_abs_residual_J << " J ("
                  << s.max_abs_residual_J / e_scale << " of the largest budget term)\n";
      }
      if (s.interrupted) {
        std::cerr << "qusi: run interrupted; the state at the stop is saved in "
                  << s.output.string() << "\n";
        return static_cast<int>(kRunFault);
      }
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace qusi::app
