// `metrobot scan ...` commands (see commands.hpp).
#include "commands.hpp"

std::vector<CommandHook> add_scan_commands(CLI::App& app) {
  (void)app;
  return {};
}
