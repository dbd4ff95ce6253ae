#pragma once
// `metrobot campaign run | resume | status`: durable measurement campaigns.
// The journal directory DIR holds campaign.json (the definition, written once
// at run), journal.jsonl (append-only events, see execution/journal.hpp) and
// data/ (the device's files).
#include <atomic>
#include <string>

#include <nlohmann/json.hpp>

#include "metrobot/core/exit_codes.hpp"
#include "metrobot/execution/runner.hpp"
#include "metrobot/devices/registry.hpp"

namespace YAML {
class Node;
}

namespace metrobot::jobs {

/// Exit statuses of run/resume (besides 2 = bad input, 1 = internal error).
inline constexpr int kCampaignFinished = exit_code::kOk;            ///< every waypoint measured or skipped
inline constexpr int kCampaignPaused = exit_code::kPaused;          ///< SIGINT/SIGTERM (or stop_on_failure): resume
inline constexpr int kCampaignFinishedFailed = exit_code::kPartial; ///< finished, some waypoints failed (resume retries them)

/// The execution sections of a campaign YAML (campaign, execution, driver,
/// device); robot, cell and trajectory are read by plan_campaign(). The
/// driver and device types and keys are the registry's (devices/registry.hpp).
struct CampaignConfig {
  std::string id;                              ///< campaign.id (default: the file's stem)
  unsigned long seed = 1;                      ///< campaign.seed: planning (IK restarts, OMPL); in the definition hash
  exec::ExecutionOptions execution;
  dev::DriverType driver_type = dev::DriverType::Simulated;
  dev::DriverConfig driver;                    ///< driver section (keys but type), checked by the registry
  dev::DeviceType device_type = dev::DeviceType::Simulated;
  dev::DeviceConfig device;                    ///< device section; device.time_scale = driver.time_scale
  int device_line = 0;                         ///< line of the `device:` section (messages)
  /// InputError with file, line and key: unknown keys, wrong types, negative
  /// times, probabilities outside [0, 1).
  static CampaignConfig from_yaml(const std::string& path);
  /// The same from the file's text (resume reads the copy kept in campaign.json).
  static CampaignConfig from_yaml_string(const std::string& text, const std::string& path);
  nlohmann::json to_json() const;

 private:
  static CampaignConfig from_yaml_node(const YAML::Node& root, const std::string& path);
};

struct CampaignRunResult {
  int exit_status = 0;
  exec::RunSummary summary;
  nlohmann::ordered_json status;  ///< campaign_status() at the end
};

/// `campaign run CONFIG --journal DIR`. InputError if DIR already holds a campaign.
CampaignRunResult campaign_run(const std::string& config_path, const std::string& journal_dir,
                               const std::atomic<bool>* stop_flag = nullptr);
/// `campaign resume --journal DIR`: re-reads and re-plans the recorded config;
/// InputError if it is missing or its definition hash differs.
CampaignRunResult campaign_resume(const std::string& journal_dir, const std::atomic<bool>* stop_flag = nullptr);
/// `campaign status --journal DIR --json`: {"total", "measured", "skipped", "failed", "pending"}.
nlohmann::ordered_json campaign_status(const std::string& journal_dir);
/// Human-readable status with progress.
std::string format_campaign_status(const std::string& journal_dir);

}  // namespace metrobot::jobs
