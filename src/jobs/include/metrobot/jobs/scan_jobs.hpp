#pragma once
// `metrobot scan reconstruct` and `metrobot scan run`.
//
// scan reconstruct --frames DIR --output DIR [--handeye JSON]
//   reads the frames (scan/frame_io.hpp), places each by T_base_flange *
//   T_flange_camera, registers, fuses and writes (atomically, once all is
//   computed) mesh.ply, cloud.ply, poses.csv (corrected T_base_camera per
//   frame) and reconstruction.json. The hand-eye JSON (scan/pose_files.hpp)
//   sets T_flange_camera and the priors; without --handeye: OUT/handeye.json
//   when DIR is OUT/campaign/data (`scan run` writes both), else
//   DIR/handeye.json; neither: InputError naming --handeye. `--handeye
//   identity` places the frames with the identity on purpose.
//
// scan run CONFIG --output DIR (simulated; examples/scan-bunny.yaml): the
//   stages of pipelines/scan_stages.hpp, then DIR/{mesh.ply, cloud.ply,
//   poses.csv, report.json, report.html, config.json, handeye.json}.
#include <atomic>
#include <string>

#include <nlohmann/json.hpp>

#include "metrobot/pipelines/scan_summary.hpp"
#include "metrobot/scan/pose_files.hpp"

namespace metrobot::jobs {

struct ScanReconstructJob {
  std::string frames;                 ///< directory of frames
  std::string output;                 ///< directory (created)
  std::string handeye;                ///< hand-eye JSON, "identity", or "" (found next to the frames, else InputError)
  std::string method = "pose-graph";  ///< none | sequential | pose-graph
  std::string reference;              ///< optional reference object for the object pose (spec or mesh file)
  std::string reference_pose;         ///< "x,y,z,roll,pitch,yaw" initial object pose for the reference ICP
};

/// reconstruction.json (to_json()) and what the CLI prints.
struct ScanReconstructSummary {
  nlohmann::json record;
  std::string brief_report;
  const nlohmann::json& to_json() const { return record; }
};
/// With `stop` set (SIGINT/SIGTERM): scan::StopRequested within a unit of work, nothing written.
ScanReconstructSummary reconstruct_frames(const ScanReconstructJob& job, const std::atomic<bool>* stop = nullptr);
inline nlohmann::json run_scan_reconstruct(const ScanReconstructJob& job, const std::atomic<bool>* stop = nullptr) {
  return reconstruct_frames(job, stop).to_json();
}

/// pipelines::ScanRunConfig read from a YAML file (InputError: file, line, `section.key`).
struct ScanRunConfig : pipelines::ScanRunConfig {
  ScanRunConfig() = default;
  ScanRunConfig(const pipelines::ScanRunConfig& c) : pipelines::ScanRunConfig(c) {}
  static ScanRunConfig from_yaml(const std::string& path);
};

/// Runs the stages and writes the outputs; to_json() is report.json. With
/// `stop` set during the campaign (exec::install_stop_signal_handlers) the
/// runner finishes the current frame and pauses: the summary is `paused` and
/// nothing else is written; the same call resumes.
pipelines::ScanRunSummary run_scan(const pipelines::ScanRunConfig& config, const std::string& output,
                                   const std::atomic<bool>* stop = nullptr);
inline nlohmann::json run_scan_campaign(const pipelines::ScanRunConfig& config, const std::string& output,
                                        const std::atomic<bool>* stop = nullptr) {
  return run_scan(config, output, stop).to_json();
}

}  // namespace metrobot::jobs
