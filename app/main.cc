// hullcast: one executable, one subcommand per daemon or tool (DESIGN.md §5).
#include <algorithm>
#include <iostream>

#include "app/command.h"
#include "core/log.h"

namespace hullcast::app {
std::vector<CommandRegistration>& Commands() {
  static std::vector<CommandRegistration> commands;
  return commands;
}
}  // namespace hullcast::app

int main(int argc, char** argv) {
  using namespace hullcast::app;
  CLI::App root{"hullcast: live 3D capture studio (exact visual hulls, tracking, streaming)"};
  root.require_subcommand(1);
  root.set_version_flag("--version", "hullcast 0.1.0");
  CommandContext context;
  std::string log_spec;
  root.add_option("--log", log_spec, "log levels, e.g. 'info' or 'recon:debug,capture:warn' (also HULLCAST_LOG)");

  auto& commands = Commands();
  std::sort(commands.begin(), commands.end(),
            [](const CommandRegistration& a, const CommandRegistration& b) { return a.name < b.name; });
  for (auto& c : commands) c.setup(root, context);

  root.parse_complete_callback([&] {
    if (!log_spec.empty()) hullcast::SetLogLevels(log_spec);
  });
  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return root.exit(e);
  }
  return context.exit_code;
}
