// Subcommands register themselves, so each issue adds its own cmd_*.cc file
// without touching main.cc. A command's setup adds a CLI11 subcommand and sets
// its callback; the callback's exit code is stored in *exit_code.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace hullcast::app {

struct CommandContext {
  int exit_code = 0;
  std::string config_path;  // --config, empty = embedded default room
};

using CommandSetup = std::function<void(CLI::App& root, CommandContext& context)>;

struct CommandRegistration {
  std::string name;
  CommandSetup setup;
};

std::vector<CommandRegistration>& Commands();

struct RegisterCommand {
  RegisterCommand(std::string name, CommandSetup setup) {
    Commands().push_back({std::move(name), std::move(setup)});
  }
};

}  // namespace hullcast::app
