#include "app/commands.hpp"

namespace qusi::app {

void register_commands(CLI::App& app, Commands& commands) {
  register_check_elements(app, commands);
}

}  // namespace qusi::app
