// `metrobot campaign run|resume|status` (durable measurement campaigns).
// Exit status: 0 finished, 3 paused (SIGINT/SIGTERM or stop_on_failure: run
// `campaign resume`), 4 finished with failed waypoints, 2 bad input (including
// a journal directory that holds another campaign, a changed input file, or a
// measurement device that is not reachable: then the robot has not moved).
#include <cstdio>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "metrobot/jobs/campaign_jobs.hpp"

using namespace metrobot;

namespace {
struct CampaignArgs {
  std::string config, journal;
  bool json = false;
};

int report(const pipelines::CampaignRunSummary& r) {
  std::fputs(r.brief_report().c_str(), stdout);
  return r.exit_status;
}
}  // namespace

void add_campaign_verb(CLI::App& app, Commands& commands) {
  auto args = std::make_shared<CampaignArgs>();
  auto* camp = app.add_subcommand("campaign", "durable measurement campaigns (journal, resume after crash or stop)");
  camp->require_subcommand(1);

  auto* run = camp->add_subcommand("run", "plan and execute a campaign, journaling every event durably");
  run->add_option("config", args->config, "campaign YAML")->required()->check(CLI::ExistingFile);
  run->add_option("--journal", args->journal,
                  "journal directory (one that holds the same campaign is resumed; another campaign is refused)")
      ->required();

  auto* resume = camp->add_subcommand("resume",
                                      "continue a campaign after a crash, kill or pause, from the plan and the copies "
                                      "of the input files stored in the journal");
  resume->add_option("--journal", args->journal, "journal directory")->required();

  auto* status = camp->add_subcommand("status", "progress of a campaign");
  status->add_option("--journal", args->journal, "journal directory")->required();
  status->add_flag("--json", args->json, "machine-readable JSON on stdout");

  commands.on(run, [args] {
    const auto* stop = exec::install_stop_signal_handlers();
    return report(jobs::campaign_run(args->config, args->journal, stop));
  });
  commands.on(resume, [args] {
    const auto* stop = exec::install_stop_signal_handlers();
    return report(jobs::campaign_resume(args->journal, stop));
  });
  commands.on(status, [args] {
    const auto status = jobs::campaign_status(args->journal);
    if (args->json)
      std::printf("%s\n", status.to_json().dump(1).c_str());
    else
      std::fputs(status.brief_report().c_str(), stdout);
    return 0;
  });
}
