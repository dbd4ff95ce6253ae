// The command line as a whole: the dispatcher, the exit-status table, the
// global flags and the verbs (commands.hpp).
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "metrobot/core/exit_codes.hpp"
#include "metrobot/jobs/common.hpp"

using namespace metrobot;

void Commands::on(CLI::App* cmd, Handler run) { handlers_[cmd] = std::move(run); }

const Commands::Handler* Commands::handler(const CLI::App* cmd) const {
  auto it = handlers_.find(cmd);
  return it == handlers_.end() ? nullptr : &it->second;
}

const CLI::App* Commands::parsed_leaf(const CLI::App& app) {
  const CLI::App* leaf = &app;
  for (auto subs = leaf->get_subcommands(); !subs.empty(); subs = leaf->get_subcommands()) leaf = subs.front();
  return leaf;
}

int Commands::run_parsed(const CLI::App& app) const {
  const CLI::App* leaf = parsed_leaf(app);
  const Handler* h = handler(leaf);
  if (!h) throw std::logic_error("command '" + leaf->get_name() + "' has no handler");
  return (*h)();
}

const std::vector<ExitStatusDoc>& exit_status_docs() {
  static const std::vector<ExitStatusDoc> docs = {
      {exit_code::kOk, "finished; every output written and trusted"},
      {exit_code::kInternal, "internal error (a bug: please report it with the command line)"},
      {exit_code::kBadInput, "bad input or refused request (file:line: field '...': ...); nothing written"},
      {exit_code::kPaused, "paused by Ctrl-C / SIGTERM after the current step; the resume command is printed"},
      {exit_code::kPartial, "finished, but some waypoints or targets failed (listed); the rest is written"},
      {exit_code::kUnreliable,
       "written but unreliable: the tool can tell the result is not to be trusted; its JSON says \"reliable\": "
       "false with reliability_issues"},
      {exit_code::kNotReady,
       "hardware not ready (hardware check): a configured driver or device is unreachable or not ready to run a "
       "campaign; each verdict says why; nothing moved or written"},
  };
  return docs;
}

void build_cli(CLI::App& app, Commands& commands, bool& quiet) {
  std::string footer = "Exit statuses (every command):";
  for (const auto& d : exit_status_docs()) footer += "\n  " + std::to_string(d.code) + " " + d.meaning;
  app.description(
      "metrobot: robotized metrology: kinematic calibration, robot cells and durable campaigns, hand-eye "
      "calibration and 3D scans, acoustic field reconstruction.\n"
      "Units: m, rad, s, Hz, Pa unless a flag says otherwise; a pose flag takes x,y,z,roll,pitch,yaw or "
      "x,y,z,qx,qy,qz,qw (scalar last).");
  app.require_subcommand(1);
  app.fallthrough();  // -q/--quiet also after the subcommand (inherited by every subcommand added below)
  app.add_flag("-q,--quiet", quiet, "no progress messages");
  app.set_version_flag("--version", jobs::version_string());

  // The order only sets the order of the help listing.
  for (auto* add : {&add_run_verb, &add_calibrate_verb, &add_plan_verb, &add_tool_verb, &add_campaign_verb,
                    &add_acoustic_verb, &add_handeye_verb, &add_scan_verb, &add_characterize_verb, &add_hardware_verb})
    (*add)(app, commands);
  app.footer(footer);  // after the verbs: subcommands copy the footer when added
}
