#include "app/commands.hpp"

namespace qusi::app {
void register_check_elements(CLI::App& app, Commands& commands) {
  (void)app;
  (void)commands;
}
}  // namespace qusi::app
