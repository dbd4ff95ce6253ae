#pragma once
#include <atomic>
// `metrobot scan reconstruct` and `metrobot scan run`.
//
// scan reconstruct --frames DIR --output DIR [--handeye JSON]
//   reads the frame directory (scan/frame_io.hpp), places every frame by
//   T_base_flange * T_flange_camera, registers, fuses and writes (atomically,
//   only once everything is computed) mesh.ply, cloud.ply, poses.csv
//   (corrected T_base_camera per frame, x,y,z,qx,qy,qz,qw) and
//   reconstruction.json (options, per-edge fitness/RMSE, object pose).
//   The hand-eye JSON holds "T_flange_camera" (4x4 row-major) and optionally
//   "std_T_flange_camera" (or "std_X") [wx, wy, wz (rad), tx, ty, tz (m)],
//   which set the pose-graph priors. Without --handeye: OUT/handeye.json when
//   DIR is OUT/campaign/data (where `scan run` writes both), else
//   DIR/handeye.json; neither: InputError naming --handeye (exit 2).
//   `--handeye identity` places the frames with the identity on purpose.
//
// scan run CONFIG --output DIR (simulated; see examples/scan-bunny.yaml)
//   object + camera + trajectory + hand-eye truth and initial error ->
//   optional hand-eye calibration (simulated half-sphere poses, solved by the
//   handeye module) -> a durable campaign on the campaign runner (Panda,
//   simulated driver, depth-camera device: one frame per waypoint with the
//   joint state, in DIR/campaign/data) -> reconstruct with the estimated
//   hand-eye -> evaluate against the reference in the robot frame (absolute
//   and aligned, observability mask) -> DIR/{mesh.ply, cloud.ply, poses.csv,
//   report.json, report.html, config.json}.
#include <string>

#include <nlohmann/json.hpp>

#include "metrobot/core/geometry.hpp"
#include "metrobot/jobs/sim_arm.hpp"
#include "metrobot/scan/reconstruct.hpp"

namespace metrobot::jobs {

struct ScanReconstructJob {
  std::string frames;   ///< directory of frames
  std::string output;   ///< directory (created)
  std::string handeye;  ///< hand-eye JSON, "identity", or "" (found next to the frames, else InputError)
  std::string method = "pose-graph";  ///< none | sequential | pose-graph
  std::string reference;              ///< optional reference object for the object pose (spec or mesh file)
  std::string reference_pose;         ///< "x,y,z,roll,pitch,yaw" initial object pose for the reference ICP
};

/// Returns the summary (also written as reconstruction.json). With `stop` set
/// (SIGINT/SIGTERM) it throws scan::StopRequested within a unit of work,
/// nothing written.
nlohmann::json run_scan_reconstruct(const ScanReconstructJob& job, const std::atomic<bool>* stop = nullptr);

/// Reads T_flange_camera (and its stds, if any) from a hand-eye JSON.
struct HandEyeInput {
  Iso3 T_flange_camera = Iso3::Identity();
  bool has_std = false;
  double std_rotation_rad = 0, std_translation_m = 0;  ///< RMS over the three axes
  /// "prior_sigma_translation_m" / "prior_sigma_rotation_rad" (written by
  /// `scan run`: the camera-pose priors it used, robot and model error included).
  bool has_priors = false;
  double prior_sigma_translation_m = 0, prior_sigma_rotation_rad = 0;
};

HandEyeInput read_hand_eye_json(const std::string& path);

struct ScanRunConfig {
  std::string id = "scan";
  unsigned long seed = 1;  ///< master seed: camera noise, hand-eye error direction, calibration noise
  // object
  std::string object = "bunny";  ///< reference_object spec ("bunny", "sphere:R", a mesh path, ...)
  double object_size_m = 0.1;    ///< largest extent after scaling (0: keep)
  Vec3 object_xyz = Vec3(0.45, 0.0, 0.1), object_rpy = Vec3::Zero();  ///< T_base_object
  // camera
  std::string camera = "d435";
  double min_range_m = 0.11, max_range_m = -1;  ///< -1: the preset's
  bool camera_noise = true;
  // trajectory
  std::string trajectory = "ring";  ///< ring | half-sphere
  double latitude_rad = M_PI / 4;
  std::vector<double> latitudes_rad = {M_PI / 3, M_PI / 4, M_PI / 6};
  double radius_m = 0.2;
  int count = 10;
  // hand-eye
  Vec3 handeye_xyz = Vec3(0.035, -0.02, 0.06), handeye_rpy = Vec3(0.05, -0.08, 1.6);  ///< truth
  double handeye_error_translation_m = 0.002, handeye_error_rotation_rad = 0.0045;
  bool calibrate = true;
  std::string handeye_method = "refined";
  // Calibration poses: azimuths x latitudes x rolls stations on a half-sphere
  // around a target. Default: the issue's 24 stations (latitudes pi/3, pi/4,
  // pi/6, 8 azimuths), each at three rolls 120 deg apart = 72 poses
  // (build/bench/handeye_design: 99th percentile 0.51 mm / 0.90 mrad, against
  // 2.8 mm / 5.0 mrad for the 24 look-at poses, rolls {0}, tilt 0).
  // With placement runner the robot moves to them (IK on the believed model,
  // the true robot's pose seen by the camera); with direct the poses are exact.
  int calibration_azimuths = 8;
  std::vector<double> calibration_latitudes_rad = {M_PI / 3, M_PI / 4, M_PI / 6};
  std::vector<double> calibration_rolls_rad = {0.0, 2.1, -2.1};  ///< every station at every roll about the optical axis
  double calibration_tilt_rad = 0.0;                             ///< optical axis +-tilt off the target
  double calibration_radius_m = 0.2;
  // robot
  std::string robot = "panda";       ///< the model the software believes (nominal or calibrated URDF)
  /// The robot that really moves (simulation truth, e.g. calibration's
  /// simulation/true.urdf); "" = the believed model (no kinematic error).
  std::string true_robot;
  std::string placement = "runner";  ///< runner (IK, paths, simulated driver, journal) | direct (flange poses set)
  /// Noise of every flange pose the robot reports (repeatability, per axis at
  /// the flange): the scan frames and the hand-eye calibration poses alike.
  double robot_sigma_translation_m = kRobotRepeatabilityTranslation_m;
  double robot_sigma_rotation_rad = kRobotRepeatabilityRotation_rad;
  /// Positional error (RMS, m) of the believed model itself; -1: from
  /// calibration.json next to robot.urdf (its validation RMS), else
  /// kUncalibratedModelError_m (a nominal URDF). Sets the registration priors
  /// and the residual check of the cell survey.
  double model_error_m = -1;
  double time_scale = 1e-3;
  // processing
  scan::ReconstructOptions reconstruction;
  bool priors_given = false;  ///< reconstruction.prior_sigma_* set in the YAML (else derived, see registration_priors)
  int evaluation_samples = 100000;
  bool noise_floor = false;  ///< also reconstruct with the true camera poses (the noise floor)
  std::string source;        ///< config file

  static ScanRunConfig from_yaml(const std::string& path);
  nlohmann::json to_json() const;
  void validate() const;
};

/// robot.model_error_m when set (>= 0); direct placement: 0 (no kinematics);
/// else calibration.json in the believed URDF's folder: validation.after.rms_mm
/// (it includes the tracker noise: conservative), else its calibration RMS;
/// else kUncalibratedModelError_m (a nominal URDF).
ModelError believed_model_error(const ScanRunConfig& cfg, const std::string& believed_urdf, double lever_m);

/// Prior sigmas of the camera poses in the pose graph: the hand-eye
/// uncertainty (its std after calibration, else the configured error), the
/// robot noise and the believed model's error, in quadrature; the YAML's
/// reconstruction.prior_sigma_* when given.
struct RegistrationPriors {
  double translation_m = 0, rotation_rad = 0;
  std::string source;
};
RegistrationPriors registration_priors(const ScanRunConfig& cfg, const ModelError& model, double handeye_std_translation_m,
                                       double handeye_std_rotation_rad);

/// Returns the report (also written as report.json). With `stop` set during
/// the campaign (SIGINT/SIGTERM through exec::install_stop_signal_handlers)
/// the runner finishes the current frame and pauses: the report then has
/// "paused": true and nothing else is written; the same call resumes.
nlohmann::json run_scan_campaign(const ScanRunConfig& config, const std::string& output,
                                 const std::atomic<bool>* stop = nullptr);

}  // namespace metrobot::jobs
