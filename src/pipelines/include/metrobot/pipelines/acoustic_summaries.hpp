#pragma once
// What each `metrobot acoustic ...` command returns: a typed Summary whose
// to_json() is the command's JSON (sidecar or summary.json) and whose
// brief_report() is what the CLI prints. The jobs fill them; nothing reads
// them back by key. Units m, Hz, Pa; p(t) = Re{P e^{+i w t}}.
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/acoustics/evaluation.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/pipelines/acoustic_predict.hpp"
#include "metrobot/signal/recordings.hpp"

namespace metrobot::pipelines {

/// Mesh figures both mesh commands report.
struct MeshFigures {
  std::string mesh, points_file;  ///< files written
  std::string elements;           ///< P0 | P1
  size_t vertices = 0, triangles = 0, points = 0;
  acoustics::EdgeStats edges;
};

/// `acoustic mesh sphere`.
struct SphereMeshSummary : MeshFigures {
  double diameter_m = 0;
  Vec3 center_m = Vec3::Zero();
  int frequency = 0;  ///< geodesic subdivision frequency
  nlohmann::json to_json() const;
  std::string brief_report() const;
};

/// `acoustic mesh offset`.
struct OffsetMeshSummary : MeshFigures {
  std::string object;
  double distance_m = 0, min_angle_deg = 0, max_level_error_m = 0;
  Vec3 center_m = Vec3::Zero();
  nlohmann::json to_json() const;
  std::string brief_report() const;
};

/// `acoustic simulate` (the sidecar).
struct AcousticSimulateSummary {
  std::string csv, mesh, points_file;   ///< mesh or points_file (the other empty)
  std::string elements, elements_rule;  ///< with a mesh
  std::string source, source_canonical;
  std::vector<double> frequencies_hz;
  size_t points = 0, rows = 0;
  unsigned long seed = 0;
  acoustics::Medium medium;
  acoustics::MicrophoneOptions microphone;
  std::string version;
  nlohmann::json to_json() const;
  std::string brief_report() const;
};

/// `acoustic predict` (the sidecar).
struct PredictSummary {
  std::string csv, measurements, targets, method;
  nlohmann::json setup;                     ///< FieldReconstructor::setup_json (method's own fields, merged at the top)
  std::vector<nlohmann::json> frequencies;  ///< FieldReconstructor::fit_json per frequency (the method's record)
  ValidityVerdict validity;                 ///< targets outside the method's validity, reliability issues
  acoustics::Medium medium;
  size_t rows = 0;
  std::string version;
  bool reliable() const { return validity.reliable(); }
  nlohmann::json to_json() const;
  std::string brief_report() const;  ///< a line per frequency (BEM: solver figures; else regularisation)
};

/// `acoustic evaluate`.
struct EvaluateSummary {
  std::string predicted, reference;
  double tolerance_m = 0;
  acoustics::PredictionError error;
  nlohmann::json to_json() const;
  std::string brief_report() const;
};

/// `acoustic collect` (the sidecar).
struct CollectSummary {
  std::string journal, output;
  size_t measured = 0, samples = 0, failed = 0, pending = 0;
  std::vector<std::pair<int, std::string>> skipped;  ///< waypoint, reason
  nlohmann::json device;                             ///< the campaign's device section
  std::string campaign_id;
  nlohmann::json to_json() const;
  std::string brief_report() const;
};

/// `acoustic transfer` (the sidecar).
struct TransferSummary {
  std::string csv, recordings, manifest, config;  ///< config empty: no recordings.yaml
  bool farina = true;
  double sample_rate_hz = 0;
  std::vector<double> frequencies_hz;
  signal::RecordingsConfig settings;  ///< as used (command-line overrides applied)
  using Point = signal::TransferredPoint;

  std::vector<Point> points;
  size_t rows = 0;
  std::string version;
  nlohmann::json to_json() const;
  std::string brief_report() const;
};

/// `acoustic campaign` (summary.json).
struct AcousticCampaignSummary {
  bool finished = false;                ///< false: paused or stopped (to_json: exit_status, journal, status only)
  int exit_status = 0;                  ///< of the campaign run (0 finished, 3 paused, 4 finished with failures, ...)
  nlohmann::json status;                ///< the campaign's status when not finished
  std::string config, journal, output;  ///< output: the command's DIR (brief_report, not in to_json)
  size_t points = 0, measured = 0, skipped = 0, failed = 0;
  double campaign_time_s = 0;
  std::string method, regularisation;
  double source_radius_m = 0, circle_radius_m = 0;
  Vec3 center_m = Vec3::Zero();
  struct Frequency {
    double frequency_hz = 0;
    size_t points = 0;
    double relative_l2_error = 0, lambda = 0, condition = 0, residual_rel = 0;
    int order = 0;
  };
  std::vector<Frequency> frequencies;
  nlohmann::json device;  ///< the microphone's options (MicrophoneDeviceOptions::to_json)
  std::vector<std::string> reliability_issues;
  bool reliable() const { return reliability_issues.empty(); }
  nlohmann::json to_json() const;
  std::string brief_report() const;
};

}  // namespace metrobot::pipelines
