// qusi run CASE.toml [--integrator NAME] [--dt S] [--t-end S] [--out FILE.h5] [--overwrite]
//                    [--force-dt] [--restart FILE.h5 [--frame K]] [--check-contacts]
//                    [--strict] [--budget-tolerance F] [--threads N] [--set KEY=VALUE]...
//                    [--quiet]
#include <unistd.h>

#include <cmath>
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
#include "core/model/parallel.hpp"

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
    double budget_tolerance = 0.0;
    int threads = 0;
    bool overwrite = false, force_dt = false, quiet = false, check_contacts = false;
    bool strict = false;
    std::vector<std::string> set;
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
  cmd->add_flag("--strict", args->strict,
                "Fail (exit code 4) when a run check warns: the energy budget does not close, an "
                "overlap is too deep, or the live contacts make dt unstable (that stops the run "
                "at once); docs/cli.md \"Run checks\"");
  cmd->add_option("--budget-tolerance", args->budget_tolerance,
                  "Largest |budget residual| as a fraction of the largest budget term "
                  "(overrides checks.budget_tolerance, default 0.01)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threads", args->threads,
                  "Threads of the run (default: every core, or OMP_NUM_THREADS); results are "
                  "bitwise the same for any count")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--set", args->set,
                  "KEY=VALUE: change a case key before the case is checked, e.g. "
                  "bond.tensile_strength_Pa=-2e5 (repeatable; VALUE is a TOML value; a relative "
                  "path is relative to the working folder; docs/cli.md)")
      ->allow_extra_args(false);
  cmd->add_flag("--quiet", args->quiet, "No progress bar or summary");
  cmd->callback([args, &commands] {
    commands.action = [args] {
      if (args->threads > 0) model::set_thread_count(args->threads);
      std::vector<cases::CaseOverride> overrides;
      for (const std::string& text : args->set) {
        overrides.push_back(cases::parse_case_override(text, "override"));
      }
      // A path to a case file, or the name of a case shipped with the program (qusi list cases).
      const cases::CaseConfig config = cases::load_case(args->case_file, overrides);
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
      opt.strict = args->strict;
      if (args->budget_tolerance > 0) opt.budget_tolerance = args->budget_tolerance;
      opt.progress = !args->quiet && isatty(fileno(stderr));
      const RunSummary s = run_case(config, opt);
      if (!args->quiet) std::cout << run_summary_text(config.name, s);
      for (const std::string& w : s.warnings) std::cerr << "qusi: warning: " << w << "\n";
      if (s.interrupted) {
        std::cerr << "qusi: run interrupted; the state at the stop is saved in "
                  << s.output.string() << "\n";
        return static_cast<int>(kRunFault);
      }
      if (!s.stop_reason.empty()) {
        std::cerr << "qusi: run stopped by a check (--strict) at t = " << s.t_end_s
                  << " s; the state there is saved in " << s.output.string() << "\n";
      }
      if (s.checks_failed) {
        std::cerr << "qusi: the run's checks failed (--strict): exit code 4\n";
        return static_cast<int>(kChecksFailed);
      }
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace qusi::app
