// Subcommand registry: each cmd_*.cpp defines one register_* function that adds its CLI11
// subcommand and, when that subcommand is chosen, sets the action to run.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace qusi::app {

struct Commands {
  std::function<int()> action;  ///< set by the parsed subcommand's callback
  int run() const { return action ? action() : 0; }
};

void register_check_elements(CLI::App& app, Commands& commands);
void register_run(CLI::App& app, Commands& commands);
void register_list(CLI::App& app, Commands& commands);
void register_audit(CLI::App& app, Commands& commands);
void register_mesh(CLI::App& app, Commands& commands);
void register_suite(CLI::App& app, Commands& commands);
void register_compare(CLI::App& app, Commands& commands);
void register_plot(CLI::App& app, Commands& commands);
void register_diagnose(CLI::App& app, Commands& commands);
void register_ensemble(CLI::App& app, Commands& commands);

/// Adds every subcommand (one line each in commands.cpp).
void register_commands(CLI::App& app, Commands& commands);

}  // namespace qusi::app
