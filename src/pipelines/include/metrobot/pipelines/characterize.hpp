#pragma once
// `metrobot characterize CONFIG --output DIR` as one pipeline (issue 12): an
// object the software knows nothing about stands on a turntable in the cell;
// the arm scans it at several table angles (turntable_scan.hpp), the scan
// becomes the closed surface the acoustics work on, a conformal measurement
// surface is built around the *scanned* mesh, the software assigns its points
// to turntable set-ups (characterize_coverage.hpp, the scanned object grown
// by a safety distance as a collision object), measures each set-up with a
// microphone campaign on the durable runner, maps the measurements back to
// the angle-0 frame by the commanded angle and reconstructs by near-field
// holography on the scanned surface (characterize_acoustics.hpp).
//
// Files under DIR (robot base frame, turntable at angle 0):
//   characterize.json            the effective configuration (a different one is refused)
//   geometry/object.ply          the scanned closed surface at the acoustic resolution
//   geometry/scan/angle_K/       each angle's scan campaign (journal, frames)
//   acoustics/setup_K/           each set-up's campaign: campaign.yaml, cell.yaml,
//                                object_grown.ply (the collision object at its angle), journal/
//   acoustics/measurements.csv   x,y,z,frequency,re,im of every point measured, set-ups merged
//   acoustics/surface_velocity.csv, acoustics/model.json + object.ply (characterize_model.hpp)
//   coverage.svg, summary.json, report.html
// Durable: the scan's and every set-up's campaign are journaled; a stop
// pauses after the current measurement (exit 3) and the same call resumes
// (everything before the campaigns is recomputed deterministically).
//
// Simulation: the true object (mesh, pose, sources) makes the camera's frames
// and the microphone's pressures only; the true turntable angles are the
// commanded ones plus a seeded error. Truth is read again only to score.
#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/pipelines/campaign_run.hpp"
#include "metrobot/pipelines/characterize_acoustics.hpp"
#include "metrobot/pipelines/characterize_config.hpp"
#include "metrobot/pipelines/characterize_coverage.hpp"
#include "metrobot/pipelines/stage_times.hpp"
#include "metrobot/pipelines/turntable_scan.hpp"

namespace metrobot::pipelines {

/// The configuration with every path resolved by the caller (the jobs layer
/// knows the shipped data): absolute files that exist.
struct CharacterizeInputs {
  CharacterizeConfig config;
  std::string config_path;
  std::string robot_urdf;       ///< the believed model
  std::string true_robot_urdf;  ///< "" : the believed model is exact
  std::string cell;             ///< cell YAML without the object
  std::string object_mesh;      ///< simulation: the true object, object frame
  std::string sources;          ///< simulation: object frame, acoustic simulate's grammar
};

/// The shipped cabinet's drivers (object frame: origin at the centre of the
/// bottom face, z up): two monopoles and a point dipole inside the
/// 18 x 15 x 25 cm cabinet, at least 4 cm from every wall.
std::string cabinet_example_sources();

/// Runs one set-up's campaign file on the runner (the jobs layer's
/// `campaign run CONFIG --journal DIR`, durable); returns its summary.
using CampaignFileRunner =
    std::function<CampaignRunSummary(const std::string& campaign_file, const std::string& journal_dir)>;

struct CharacterizeSetup {
  double angle_rad = 0;       ///< commanded
  double true_angle_rad = 0;  ///< simulation truth (scoring only)
  int points = 0, measured = 0, skipped = 0, failed = 0;
  std::string journal_dir;
  int exit_status = 0;
};

/// A picture of the report (SVG) and its caption; `section`: "coverage" or "acoustics".
struct CharacterizeFigure {
  std::string section, svg, caption;
};

struct CharacterizeSummary {
  int exit_status = 0;  ///< exit_codes.hpp: 0, 3 paused, 4 some waypoints failed, 5 unreliable
  std::string output, config_path, resume_command;
  unsigned long seed = 0;
  nlohmann::json geometry;        ///< TurntableScanResult::to_json()
  nlohmann::json geometry_truth;  ///< TurntableEvaluation::to_json() (simulation)
  nlohmann::json coverage;        ///< CoverageStage::to_json(): what was planned
  double coverage_measured = 0;   ///< fraction of the surface's points measured in some set-up
  std::string coverage_brief;
  std::vector<CharacterizeSetup> setups;
  nlohmann::ordered_json acoustics;  ///< characterize_acoustics_summary()
  /// The same reconstruction from only the points the angle-0 set-up reaches
  /// (what the turntable adds, measured): {"coverage", "measured", "frequencies": [{frequency_hz, far, near,
  /// velocity}]}.
  nlohmann::ordered_json angle0_only;
  std::vector<std::string> reliability_issues;
  StageTimes times;
  std::vector<CharacterizeFigure> figures;  ///< the report's pictures (not in summary.json)
  nlohmann::ordered_json to_json() const;   ///< summary.json
  std::string brief_report() const;         ///< what the CLI prints
};

/// Runs the chain (see the file comment). InputError naming the config's
/// field (object.mesh, object.sources, turntable.axis_point, acoustics.distance_m ...)
/// before anything is written; a DIR holding another characterisation is refused naming what changed.
CharacterizeSummary run_characterize(const CharacterizeInputs& inputs, const std::string& output,
                                     const CampaignFileRunner& run_campaign, const std::atomic<bool>* stop = nullptr);

}  // namespace metrobot::pipelines
