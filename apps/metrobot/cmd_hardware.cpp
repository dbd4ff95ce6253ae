// `metrobot hardware check CONFIG [--json]` (docs/HARDWARE.md): connects to
// the campaign YAML's driver and device, prints what each reports and a
// one-line verdict; nothing moves, nothing is played, nothing is written.
// Exit status: 0 every one ready, 6 (kNotReady) one is unreachable or not
// ready (the verdict says why), 2 a configuration that does not parse or a
// robot that does not load (file:line: field).
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "metrobot/jobs/hardware_check_job.hpp"

using namespace metrobot;

namespace {
struct HardwareArgs {
  std::string config;
  bool json = false;
};
}  // namespace

void add_hardware_verb(CLI::App& app, Commands& commands) {
  auto args = std::make_shared<HardwareArgs>();
  auto* hw = app.add_subcommand("hardware", "real hardware: check the configured robot and device before a campaign");
  hw->require_subcommand(1);
  auto* check = hw->add_subcommand(
      "check",
      "connect to the campaign's driver and device, print their versions, modes and rates and a one-line verdict "
      "for each (exit 6 when one is not ready); nothing moves, nothing is written");
  check->add_option("config", args->config, "campaign YAML (as `campaign run` reads it)")
      ->required()
      ->check(CLI::ExistingFile);
  check->add_flag("--json", args->json, "machine-readable JSON on stdout");
  commands.on(check, [args] {
    const jobs::HardwareCheckResult r = jobs::hardware_check(args->config);
    if (args->json)
      std::printf("%s\n", r.to_json().dump(1).c_str());
    else
      std::fputs(r.brief_report().c_str(), stdout);
    return r.exit_status();
  });
}
