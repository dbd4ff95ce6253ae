#pragma once
// Campaign runner: for each pending waypoint in order, move (retrying after
// protective stops), settle, measure (retrying), verify the files' checksums
// and journal the outcome durably before going on. See journal.hpp for the
// durability rules and jobs/campaign_jobs.hpp for the user's view.
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "metrobot/execution/device.hpp"
#include "metrobot/execution/driver.hpp"
#include "metrobot/execution/journal.hpp"

namespace metrobot::exec {

struct ExecutionOptions {
  double velocity_scaling = 0.3;      ///< (0, 1]
  double acceleration_scaling = 0.3;  ///< (0, 1]
  int move_retries = 2;               ///< extra move attempts after a protective stop / timeout, >= 0
  int measure_retries = 2;            ///< extra measurement attempts, >= 0
  bool stop_on_failure = false;       ///< pause the campaign at the first failed waypoint
  void validate() const;              ///< InputError naming the field (execution.*)
  nlohmann::json to_json() const;
};

struct CampaignWaypoint {
  int id = 0;
  bool reachable = false;
  std::string reason;  ///< why not reachable
  Eigen::VectorXd q;   ///< joint target (rad)
  Eigen::Isometry3d T_base_tool = Eigen::Isometry3d::Identity();
  std::vector<Eigen::VectorXd> path;  ///< planned joint path ending at q
};

struct RunSummary {
  int measured = 0, skipped = 0, failed = 0;  ///< outcomes in this run
  int remaining = 0;                          ///< waypoints not done at the end
  bool paused = false;                        ///< stopped by the stop flag (or stop_on_failure)
  double elapsed_s = 0;
};

struct RunnerContext {
  std::string campaign_id;
  std::string journal_dir;                       ///< data files go to journal_dir/data
  const std::atomic<bool>* stop_flag = nullptr;  ///< checked between steps; interrupts moves
  std::function<void(int done, int total)> on_progress;
};

/// Processes every waypoint that is not done (per the journal's events), in
/// order. The caller has already appended started/resumed. Appends paused or
/// finished at the end. Never loses or duplicates a measurement: `measured`
/// is appended once per waypoint, after its files are verified.
RunSummary run_waypoints(const std::vector<CampaignWaypoint>& waypoints, RobotDriver& driver, MeasurementDevice& device,
                         Journal& journal, const ExecutionOptions& options, const RunnerContext& context);

/// Removes temp files (see is_temp_file_name) left in dir by a crash; returns how many.
int remove_stale_temp_files(const std::string& dir);

/// Installs SIGINT/SIGTERM handlers that only set the returned flag
/// (async-signal-safe); the runner then finishes the current measurement and pauses.
const std::atomic<bool>* install_stop_signal_handlers();

}  // namespace metrobot::exec
