#include "app/commands.hpp"

namespace qusi::app {

void register_commands(CLI::App& app, Commands& commands) {
  register_check_elements(app, commands);
  register_run(app, commands);
  register_list(app, commands);
  register_audit(app, commands);
  register_mesh(app, commands);
  register_suite(app, commands);
  register_compare(app, commands);
  register_plot(app, commands);
  register_diagnose(app, commands);
  register_ensemble(app, commands);
}

}  // namespace qusi::app
