#pragma once
// `metrobot acoustic campaign CONFIG --output DIR`: a spherical microphone
// campaign on the campaign runner (trajectory acoustic_mesh, device
// microphone; see acoustic_campaign.hpp), then reconstruction of the radiated
// field from what was measured, prediction on a circle and the far-field
// directivity, error against the analytic source, and an HTML report with
// the pictures acousticians look at: amplitude and phase on the measurement
// mesh, predicted vs reference over the circle, error over frequency, a
// directivity balloon.
//
// Also the noise study of the main job: with unbiased noise the error
// falls as the number of points grows; the seed's biased model shrinks
// amplitudes by exp(-sigma_phi^2/2) whatever the number of points.
#include <atomic>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/pipelines/acoustic_noise_study.hpp"
#include "metrobot/pipelines/acoustic_summaries.hpp"

namespace metrobot::jobs {

struct AcousticCampaignJob {
  std::string config;                ///< campaign YAML
  std::string output;                ///< DIR: journal/, measurements.csv, prediction.csv, report.html, summary.json
  std::string method = "expansion";  ///< acoustics::reconstruction_method_from_string (expansion | equivalent-sources)
  std::string regularisation = "gcv";
  /// Radius (m) about the mesh centre that holds the source, for the
  /// expansion order ceil(k r) + 3; < 0: the half-diagonal of the cell's
  /// studied object, else 0.4 x the mesh radius. A partial sphere (points
  /// the robot cannot reach) needs this physical bound: an order chosen from
  /// the measurement radius leaves the gaps unconstrained.
  double source_radius_m = -1;
  double circle_radius_m = 0.5;  ///< prediction circle about the mesh centre (horizontal plane)
  int circle_points = 100;
  /// SIGINT/SIGTERM flag (exec::install_stop_signal_handlers): the campaign
  /// pauses after the current measurement (summary exit_status 3, nothing but
  /// the journal written); the same call resumes.
  const std::atomic<bool>* stop_flag = nullptr;
};

struct AcousticCampaignResult {
  pipelines::AcousticCampaignSummary summary;
  std::string html;  ///< report body (headings level 3 and below) for embedding in the main report
};

/// Runs (or resumes, when DIR/journal holds an unfinished campaign) the
/// campaign, collects, reconstructs at every frequency and writes the report.
AcousticCampaignResult run_acoustic_campaign(const AcousticCampaignJob& job);

}  // namespace metrobot::jobs
