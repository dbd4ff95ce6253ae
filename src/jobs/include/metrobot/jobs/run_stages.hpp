#pragma once
// The stages of the main job (`metrobot run`), each taking the run's context
// and returning what it produced (issue 11.3). run_main() chains them:
//   calibration -> cell -> scan -> acoustics -> outputs,
// every stage appending its section to the one HTML report and what it can
// tell is wrong to `reliability_issues` (exit 5). Stages run in this order
// from one seeded generator, so a stage run on its own after the stages
// before it gives the same figures as the whole run.
#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/core/geometry.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/run_job.hpp"
#include "metrobot/pipelines/run_report.hpp"
#include "metrobot/report/html.hpp"

namespace metrobot::jobs {

/// What every stage reads and appends to.
struct RunContext {
  RunContext(const RunConfig& config, const std::string& output);
  RunConfig cfg;
  std::chrono::steady_clock::time_point t0;
  std::string markers;          ///< resolved markers YAML
  std::string cell_path;        ///< resolved cell YAML ("" when the cell stage is off)
  std::string trajectory_path;  ///< resolved trajectory YAML
  RobotInputs in;               ///< the believed (nominal) robot
  std::filesystem::path out, caldir;
  Rng rng;
  report::HtmlReport html;
  std::vector<std::string> reliability_issues;  ///< "stage: why", collected over all stages

  /// What a stage mostly uses, by reference:
  ///   auto [cfg, in, out, caldir, html, reliability_issues] = ctx.view();
  struct View {
    const RunConfig& cfg;
    const RobotInputs& in;
    const std::filesystem::path& out;
    const std::filesystem::path& caldir;
    report::HtmlReport& html;
    std::vector<std::string>& reliability_issues;
  };
  View view() { return {cfg, in, out, caldir, html, reliability_issues}; }
};

/// Selection, simulated tracker measurements of the true robot, identification
/// (the `calibrate identify` path), accuracy versus budget. Writes
/// out/calibration/ (calibrated.urdf, true.urdf, measurements, report).
pipelines::RunCalibrationSummary run_calibration_stage(RunContext& ctx);
/// Section 1 of the report from the stage's result.
void report_calibration_stage(RunContext& ctx, const pipelines::RunCalibrationSummary& calibration);

/// Reachability of the spherical campaign with the calibrated URDF and a short
/// durable ring campaign on the simulated driver (needs the calibration stage's files).
struct CellStage {
  nlohmann::json plan;      ///< total, reachable, counts, median IK/planning times
  nlohmann::json campaign;  ///< total, measured, skipped, failed, exit status, journal
};
CellStage run_cell_stage(RunContext& ctx);

/// Hand-eye calibration and scan believing the calibrated URDF, then believing
/// the nominal one (what calibration changes); the scan summary (null when off).
nlohmann::json run_scan_stage(RunContext& ctx);
/// `characterize` on the embedded cabinet with the calibrated arm (the
/// calibration's simulated true robot moves); its summary.json (null when off).
nlohmann::json run_characterize_stage(RunContext& ctx);
/// Microphone campaign, reconstruction and noise study; the acoustic summary (null when off).
nlohmann::json run_acoustics_stage(RunContext& ctx);

/// A path as a report shows it: relative to the report's folder when inside
/// it, `data/...` for a shipped file, else its file name (a report is read on
/// other machines: no absolute paths of this one).
std::string shown_path(const std::filesystem::path& p, const std::filesystem::path& report_dir);

}  // namespace metrobot::jobs
