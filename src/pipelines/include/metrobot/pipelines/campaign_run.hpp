#pragma once
// The campaign's execution stage: the planned waypoints run on a driver and a
// device, journaled (execution/runner.hpp), with progress and an honest ETA;
// and the typed results the `campaign` commands print.
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/core/exit_codes.hpp"
#include "metrobot/execution/journal.hpp"
#include "metrobot/execution/runner.hpp"
#include "metrobot/pipelines/campaign_config.hpp"

namespace metrobot::pipelines {

/// Exit statuses of a campaign run (besides 2 = bad input, 1 = internal error).
inline constexpr int kCampaignFinished = exit_code::kOk;    ///< every waypoint measured or skipped
inline constexpr int kCampaignPaused = exit_code::kPaused;  ///< SIGINT/SIGTERM (or stop_on_failure): resume
inline constexpr int kCampaignFinishedFailed =
    exit_code::kPartial;  ///< finished, some waypoints failed (resume retries them)

/// Driver and device, created before anything is written.
struct Hardware {
  std::unique_ptr<exec::RobotDriver> driver;
  std::unique_ptr<exec::MeasurementDevice> device;
};

/// What one run of a campaign did and where the campaign stands.
struct CampaignRunSummary {
  int exit_status = kCampaignFinished;
  exec::RunSummary run;        ///< this run's outcomes
  exec::CampaignState status;  ///< the whole campaign at the end
  std::string journal_dir;
  /// `campaign status --json`: {"total", "measured", "skipped", "failed", "pending"}.
  nlohmann::ordered_json to_json() const { return status.to_json(); }
  /// The lines `campaign run | resume` print (counts, then paused / finished and what to do).
  std::string brief_report() const;
};

/// Where a campaign stands, from its journal.
struct CampaignStatus {
  std::string campaign_id, journal_dir;
  exec::CampaignState state;
  size_t events = 0;
  nlohmann::ordered_json to_json() const { return state.to_json(); }
  /// `campaign status`: counts, percentage, state, and each skipped / failed waypoint.
  std::string brief_report() const;
};
CampaignStatus campaign_status(const CampaignRecord& record, const std::vector<exec::JournalEvent>& events,
                               const std::string& journal_dir);

/// The plan's waypoints as the runner takes them.
std::vector<exec::CampaignWaypoint> runner_waypoints(const CampaignPlan& plan);

/// Runs (or resumes: `first_event` "resumed") the campaign on `journal`:
/// appends `first_event` with `run_info` and the run's facts, removes partial
/// data files a crash left, runs every waypoint not done, and logs progress.
CampaignRunSummary execute_campaign(const CampaignConfig& config, const CampaignPlan& plan, Hardware& hardware,
                                    exec::Journal& journal, const std::string& journal_dir,
                                    const std::string& first_event, const nlohmann::json& run_info,
                                    const std::atomic<bool>* stop_flag);

}  // namespace metrobot::pipelines
