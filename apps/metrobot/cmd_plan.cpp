// `metrobot plan` (reachability of a measurement trajectory in a cell).
#include "commands.hpp"

std::vector<CommandHook> add_plan_commands(CLI::App& app) {
  (void)app;
  return {};
}

std::vector<CommandHook> add_tool_commands(CLI::App& app) {
  (void)app;
  return {};
}
