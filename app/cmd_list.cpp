// qusi list integrators|cases|laws|builders — one name per line (laws and builders also give
// their equations or parameters after a tab).
#include <iostream>

#include "app/commands.hpp"
#include "app/exit_codes.hpp"
#include "cases/builders.hpp"
#include "cases/case_library.hpp"
#include "contact/registry.hpp"
#include "integrators/registry.hpp"

namespace qusi::app {

void register_list(CLI::App& app, Commands& commands) {
  auto* cmd =
      app.add_subcommand("list", "List the registered integrators, cases, laws or builders");
  cmd->footer(kExitCodeHelp);
  auto what = std::make_shared<std::string>();
  cmd->add_option("WHAT", *what, "integrators | cases | laws | builders")
      ->required()
      ->check(CLI::IsMember({"integrators", "cases", "laws", "builders"}));
  cmd->callback([what, &commands] {
    commands.action = [what] {
      if (*what == "integrators") {
        for (const auto& name : integrators::stepper_names()) std::cout << name << "\n";
      } else if (*what == "cases") {
        for (const auto& name : cases::case_names()) std::cout << name << "\n";
      } else if (*what == "laws") {
        for (const auto& law : contact::laws()) {
          std::cout << law.name << "\teq " << law.equations << "\t" << law.function << "\n";
        }
      } else {
        for (const auto& b : cases::builders())
          std::cout << b.name << "\t" << b.description << "\n";
      }
      return static_cast<int>(kOk);
    };
  });
}

}  // namespace qusi::app
