#pragma once
// The main job's (`metrobot run`) report: each stage's section of
// report.html and its part of summary.json, from the stages' summaries, and
// the embedded campaign files the stages run. No file is read or written
// here: the job passes what it read (a figure's SVG, paths as the report
// shows them) and writes what comes back.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/calibration/selection.hpp"
#include "metrobot/calibration/simulation.hpp"
#include "metrobot/pipelines/acoustic_noise_study.hpp"
#include "metrobot/pipelines/acoustic_summaries.hpp"
#include "metrobot/pipelines/calibration_identify.hpp"
#include "metrobot/pipelines/calibration_report.hpp"
#include "metrobot/pipelines/campaign_run.hpp"
#include "metrobot/pipelines/plan_summary.hpp"
#include "metrobot/pipelines/scan_summary.hpp"

namespace metrobot::pipelines {

/// report.html from the sections' `body`: what is not to be trusted as it
/// stands ("stage: why", the exit-5 reasons) first, in a note nobody can miss.
std::string run_report_page(const std::string& body, const std::vector<std::string>& reliability_issues);

// ---- 1. calibration ----

/// The calibration stage's result: selection, simulated tracker measurements
/// of the true robot, identification (the `calibrate identify` path),
/// accuracy versus budget; errors against the simulated truth.
struct RunCalibrationSummary {
  int n_parameters = 0;
  calib::Identifiability selected_index, random_index;  ///< the selected set and a random subset of its size
  BudgetCurve curve;
  IdentifySummary identification;
  std::string identification_html;         ///< calibration_html_section(identification)
  std::string calibrated_urdf, true_urdf;  ///< paths
  /// The tracker campaign (`calibrate measure` with the simulated driver and tracker).
  nlohmann::json measure;                         ///< CalibrateMeasureSummary::to_json()
  int calibration_rows = 0, validation_rows = 0;  ///< configurations measured (a tool not seen is left out)
  // Marker errors on the validation configurations against the simulated truth (mm):
  double before_mean_mm() const { return identification.truth_before.overall.mean_mm; }
  double after_mean_mm() const { return identification.truth_after.overall.mean_mm; }
  double before_rms_mm() const { return identification.truth_before.overall.rms_mm; }
  double after_rms_mm() const { return identification.truth_after.overall.rms_mm; }
  double identification_time_s() const { return identification.result.time_s; }
};
/// What the calibration section says besides the summary.
struct RunCalibrationFacts {
  std::string version;
  unsigned long seed = 0;
  double elapsed_s = 0;  ///< the stage's wall time
  int validation = 0;    ///< validation configurations
  int select = 0;        ///< configurations measured
  int random_draws = 0;  ///< random subsets per budget
  double tracker_noise_m = 0;
  std::string measure_shown;  ///< the measurement campaign's folder, as the report shows it
};
/// The run paragraph, then section 1: accuracy, the identification's
/// section, links, the budget figure and the indices table.
std::string run_calibration_html(const RunCalibrationSummary& s, const RunCalibrationFacts& facts);

/// The calibration's measurement campaign (`calibrate measure`): the arm
/// moved by the simulated driver through configs.csv (beside the YAML), the
/// software believing `nominal_urdf`, the simulated `true_urdf` moving, and
/// the simulated tracker (device type tracker) seeing it with the tracker
/// pose and true markers of `truth_json` and the noise of `simulation`.
std::string run_calibration_campaign_yaml(unsigned long seed, const std::string& nominal_urdf,
                                          const std::string& true_urdf, const std::string& tool_link,
                                          const std::string& truth_json, const calib::SimulationOptions& simulation);

// ---- 2. robot cell ----

/// summary.json "cell": total, reachable, counts, median IK and planning times.
nlohmann::json run_plan_json(const PlanSummary& plan);
/// summary.json "campaign": total, measured, skipped, failed, exit status, journal.
nlohmann::json run_campaign_json(const CampaignRunSummary& campaign, const std::string& journal);
struct RunCellFacts {
  std::string cell_shown, journal_shown;  ///< paths as the report shows them
  std::string reachability_svg;           ///< the plan's figure
};
/// Section 2: reachability of the campaign and the short durable ring campaign.
std::string run_cell_html(const PlanSummary& plan, const CampaignRunSummary& campaign, const RunCellFacts& facts);
/// The ring campaign YAML: 24 half-sphere ring poses around the studied
/// object, simulated robot and device with 10 % failures, both retried.
std::string run_rings_campaign_yaml(unsigned long seed, const std::string& robot_urdf, const std::string& tool_link,
                                    const std::string& cell);

// ---- 3. scan ----

/// summary.json "scan": what was scanned, hand-eye errors before/after
/// (against the truth the believed model can hold when there is a true
/// robot), calibration poses, the headline metrics; with `nominal` (the same
/// scan believing the nominal URDF) both runs' summary_json().
nlohmann::json run_scan_json(const ScanRunSummary& calibrated, const ScanRunSummary* nominal);
/// The scan section's body (after its heading): set-up, metrics table, and
/// with `nominal` what the kinematic calibration changes.
std::string run_scan_html(const ScanRunSummary& calibrated, const ScanRunSummary* nominal);

// ---- 4. acoustics ----

/// summary.json "acoustics": the campaign's to_json(), with "nominal" when
/// both campaigns finished and "noise_study" when `noise` is given.
nlohmann::json run_acoustics_json(const AcousticCampaignSummary& calibrated, const AcousticCampaignSummary* nominal,
                                  const NoiseStudyResult* noise);
/// The acoustic section's body (after its heading): the campaign's section
/// `campaign_html`, the calibrated-vs-nominal error table, links, the noise study.
std::string run_acoustics_html(const AcousticCampaignSummary& calibrated, const std::string& campaign_html,
                               const AcousticCampaignSummary* nominal, const NoiseStudyResult* noise);
/// The acoustic campaign YAML: a 362-point P1 sphere around a source on a
/// stand (monopole + tilted point dipole, off centre), the software believing
/// `believed_urdf`, the simulated `true_urdf` moving.
std::string run_acoustic_campaign_yaml(unsigned long seed, const std::string& believed_urdf,
                                       const std::string& true_urdf, const std::string& tool_link,
                                       const std::string& cell, const std::string& id);

}  // namespace metrobot::pipelines
