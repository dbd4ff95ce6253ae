#pragma once
// `metrobot calibrate measure CONFIG --output DIR` (issue 13.2): the arm is
// moved through the calibration configurations by the campaign runner (any
// driver; the journal in DIR/journal makes a SIGKILL and the same command
// again lose nothing) while the tracker device (`device: {type: natnet}`,
// devices/natnet_device.hpp, or the simulated `tracker`, tracker_device.hpp,
// as `metrobot run` uses it) averages its frames at each one; then the
// measurement CSV `calibrate identify` reads is assembled from the journal:
// DIR/measurements.csv (q1..qN from the joint state the driver reported when
// the arm stopped, markers in the tracker frame, NaN when not seen) and
// DIR/measure.json (per configuration: markers seen, spread; the campaign's
// counts). CONFIG is a campaign YAML (docs/CONFIG.md) whose trajectory is
// `{type: joints, file: CONFIGS.csv}`, e.g. `calibrate select`'s output.
#include <atomic>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/pipelines/campaign_run.hpp"

namespace metrobot::jobs {

struct CalibrateMeasureSummary {
  pipelines::CampaignRunSummary campaign;
  int configurations = 0, rows = 0, markers = 0;
  int observations = 0, missing = 0;  ///< marker observations written / NaN
  double max_spread_m = 0, median_spread_m = 0;
  std::vector<int> row_waypoints;  ///< measurements.csv's rows: the waypoint (configs.csv row) each measures
  std::string config, output;
  bool written = false;  ///< measurements.csv written (the campaign finished and measured something)
  int exit_status() const { return campaign.exit_status; }
  nlohmann::json to_json() const;
  std::string brief_report() const;
};

/// InputError (exit 2) for a config that is not a tracker campaign (device
/// type natnet or tracker), or the campaign's own refusals (campaign_jobs.hpp).
CalibrateMeasureSummary calibrate_measure(const std::string& config_path, const std::string& output_dir,
                                          const std::atomic<bool>* stop_flag = nullptr);

}  // namespace metrobot::jobs
