#pragma once
// What `metrobot scan run` returns: the stages' results, typed. to_json() is
// report.json; brief_report() is what the CLI prints.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/pipelines/scan_stages.hpp"

namespace metrobot::pipelines {

struct ScanRunSummary {
  /// Stopped (SIGINT/SIGTERM) before the end: only seed and campaign
  /// (dir, measured, remaining) are set; nothing else was written.
  bool paused = false;
  unsigned long seed = 0;
  std::string version;   ///< metrobot's version
  ScanRunConfig config;  ///< echoed as report.json "config"
  ScanCampaign campaign;
  // hand-eye
  Iso3 X_true = Iso3::Identity(), X_initial = Iso3::Identity(), X_used = Iso3::Identity();
  handeye::PoseError initial_error, used_error;  ///< against the truth
  /// With a true robot the estimate also absorbs the constant tool error E:
  /// its errors against E X_true, the truth the believed model can hold.
  bool has_model_equivalent = false;
  handeye::PoseError initial_error_vs_model_equivalent, used_error_vs_model_equivalent;
  std::optional<HandEyeCalibration> calibration;
  double handeye_std_translation_m = 0, handeye_std_rotation_rad = 0;
  std::optional<ScanKinematics> kinematics;  ///< placement runner
  RegistrationPriors priors;
  nlohmann::json reconstruction;   ///< the reconstruction record (registration, fusion, object pose)
  std::string registration_brief;  ///< the registration's brief report
  ScanEvaluation evaluation;
  std::optional<double> handeye_s;  ///< stage times (s)
  double campaign_s = 0, reconstruction_s = 0, evaluation_s = 0, time_s = 0;
  std::vector<std::string> reliability_issues;

  bool reliable() const { return reliability_issues.empty(); }
  /// The headline figures: the mesh in the robot frame (absolute, observed part).
  double chamfer_m() const { return evaluation.mesh.absolute.chamfer_m; }
  double fscore_0_5mm() const { return fscore_at(evaluation.mesh.absolute, 0.5e-3); }
  double fscore_1mm() const { return fscore_at(evaluation.mesh.absolute, 1e-3); }
  double hausdorff95_m() const { return evaluation.mesh.absolute.hausdorff95_m; }
  /// report.json "summary".
  nlohmann::json summary_json() const;
  nlohmann::json to_json() const;
  /// handeye.json: the hand-eye used, its std and the priors (for `scan reconstruct`).
  nlohmann::json handeye_json() const;
  /// The lines the CLI prints (registration, hand-eye, metrics; or the pause).
  std::string brief_report() const;
};

}  // namespace metrobot::pipelines

namespace metrobot::pipelines {

/// report.html of a finished run: the set-up, the hand-eye errors, the fused
/// mesh coloured by its distance to the reference (robot frame), the
/// reconstruction and the quality metrics.
std::string scan_report_html(const ScanRunSummary& summary, const ScanWorld& world, const scan::Reconstruction& rec,
                             size_t frames);

}  // namespace metrobot::pipelines
