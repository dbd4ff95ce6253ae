// `metrobot campaign run|resume|status` (robot cell campaigns).
#include "commands.hpp"

std::vector<CommandHook> add_campaign_commands(CLI::App& app) {
  (void)app;
  return {};
}
