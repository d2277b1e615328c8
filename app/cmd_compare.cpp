// qusi compare BASELINE NEW [--bless]: the regression compare of two suite summaries
// (docs/suite.md). Prints every metric with its baseline and new value, the change, the
// tolerance and the reason for it; exit code 4 when a metric moved beyond its tolerance or
// disappeared. --bless then writes NEW's metrics over BASELINE (and exits 0).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "app/commands.hpp"
#include "app/exit_codes.hpp"
#include "core/model/errors.hpp"
#include "reports/regression.hpp"

namespace qusi::app {

void register_compare(CLI::App& app, Commands& commands) {
  auto* cmd = app.add_subcommand(
      "compare", "Compare the metrics of a suite summary with the regression baseline");
  cmd->footer(std::string(kExitCodeHelp) +
              "\nExit 4 when a metric moved beyond its tolerance or is missing (docs/suite.md).");
  struct Args {
    std::string baseline, current;
    bool bless = false;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("BASELINE", args->baseline, "The baseline (reports/baseline/summary.json)")
      ->required();
  cmd->add_option("NEW", args->current, "A new summary (DIR/summary.json of qusi suite)")
      ->required();
  cmd->add_flag("--bless", args->bless, "Write NEW's metrics over BASELINE after comparing");
  cmd->callback([args, &commands] {
    commands.action = [args] {
      std::ifstream in(args->current);
      if (!in) throw InputError(args->current + ": cannot open the summary file");
      std::ostringstream text;
      text << in.rdbuf();
      const reports::MetricTable now = reports::parse_metrics(text.str(), args->current);
      const bool have_baseline = std::filesystem::exists(args->baseline);
      if (!have_baseline && !args->bless) {
        throw InputError(args->baseline + ": no such baseline (create it with --bless)");
      }
      const reports::MetricTable old =
          have_baseline ? reports::read_metrics(args->baseline) : reports::MetricTable{};
      const reports::CompareResult r = reports::compare_metrics(old, now);
      std::cout << "regression compare: " << args->baseline << " -> " << args->current << "\n"
                << reports::format_compare(r);
      if (args->bless) {
        std::ofstream out(args->baseline);
        out << reports::baseline_text(text.str(), args->current);
        if (!out) throw InputError(args->baseline + ": cannot write");
        std::cout << "blessed: " << args->baseline << " (" << now.size() << " metrics)\n";
        return static_cast<int>(kOk);
      }
      return r.pass() ? static_cast<int>(kOk) : static_cast<int>(kChecksFailed);
    };
  });
}

}  // namespace qusi::app
