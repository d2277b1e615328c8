// qusi audit convergence|energy [--quick] [--cases A,B] [--integrators X,Y] --out DIR
#include <iostream>

#include "app/commands.hpp"
#include "app/exit_codes.hpp"
#include "verification/audits.hpp"

namespace qusi::app {

void register_audit(CLI::App& app, Commands& commands) {
  auto* cmd = app.add_subcommand("audit",
                                 "Run the convergence or energy audit over the analytic "
                                 "verification cases and the registered integrators");
  cmd->footer(std::string(kExitCodeHelp) +
              "\nOutputs: DIR/convergence.{json,md} or "
              "DIR/energy.{json,md}; exit 4 when a row fails.");
  struct Args {
    std::string what, out;
    bool quick = false;
    std::vector<std::string> cases, integrators;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("WHAT", args->what, "convergence | energy")
      ->required()
      ->check(CLI::IsMember({"convergence", "energy"}));
  cmd->add_option("--out", args->out, "Output folder")->required();
  cmd->add_flag("--quick", args->quick, "The fast subset (under a minute)");
  cmd->add_option("--cases", args->cases, "Only these cases (qusi list cases)")->delimiter(',');
  cmd->add_option("--integrators", args->integrators,
                  "Only these integrators (qusi list integrators; arkode-erk:TABLE for one ERK "
                  "table, arkode-erk-tables for all)")
      ->delimiter(',');
  cmd->callback([args, &commands] {
    commands.action = [args] {
      verification::AuditOptions o{args->quick, args->cases, args->integrators};
      bool ok = false;
      std::size_t rows = 0, failed = 0;
      if (args->what == "convergence") {
        const auto r = verification::convergence_audit(o);
        ok = verification::write_convergence(r, args->out);
        rows = r.size();
        for (const auto& x : r) failed += !x.pass;
      } else {
        const auto r = verification::energy_audit(o);
        ok = verification::write_energy(r, args->out);
        rows = r.size();
        for (const auto& x : r) failed += !x.pass;
      }
      std::cout << args->what << " audit: " << rows << " rows, " << failed << " failed; see "
                << args->out << "/" << args->what << ".md\n";
      return ok ? static_cast<int>(kOk) : static_cast<int>(kChecksFailed);
    };
  });
}

}  // namespace qusi::app
