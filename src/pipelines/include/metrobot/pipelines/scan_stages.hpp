#pragma once
// The simulated scan campaign (`metrobot scan run`) as stages, each taking
// structs and returning one, testable alone (tests/pipelines/test_scan_*):
//
//   make_scan_world       object, camera, hand-eye truth and initial error, stations
//   calibrate_hand_eye    on the robot (stations around a target) or directly
//   run_scan_campaign_stage  one depth frame per station on the campaign runner,
//                         durable and resumable through the campaign store
//   reconstruct_scan      registration (kept across a pause) and fusion
//   evaluate_scan         against the reference in the robot frame, observability mask
//   scan_report_html      the HTML report of a finished run
//
// The job (jobs/scan_jobs.cpp) reads the YAML and the robot files, builds the
// arm (ScanArm: the believed model and the true robot under it) and writes
// the outputs. Frames: the robot base; T_a_b maps b to a; units m, rad. No
// stage reads simulated truth except to simulate a measurement or to score.
#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "metrobot/core/geometry.hpp"
#include "metrobot/handeye/handeye.hpp"
#include "metrobot/pipelines/scan_config.hpp"
#include "metrobot/robot/kinematics.hpp"
#include "metrobot/scan/camera.hpp"
#include "metrobot/scan/metrics.hpp"
#include "metrobot/scan/raycast.hpp"
#include "metrobot/scan/reconstruct.hpp"

namespace metrobot::plan {
class CollisionWorld;
}

namespace metrobot::pipelines {

/// {"translation_m", "rotation_rad"}.
nlohmann::json pose_error_json(const handeye::PoseError& e);
/// The registration and reconstruction records of report.json / reconstruction.json.
nlohmann::json registration_json(const scan::RegistrationResult& r);
nlohmann::json reconstruction_json(const scan::Reconstruction& rec);
nlohmann::json evaluation_json(const scan::EvaluationResult& e);
/// F-score of `q` at threshold `tau_m` (NaN when not computed).
double fscore_at(const scan::QualityMetrics& q, double tau_m);

// ------------------------------------------------------------------ world
struct ScanWorld {
  scan::TriMesh object;  ///< object frame, scaled to its size
  Iso3 T_base_object = Iso3::Identity();
  scan::TriMesh object_base;                   ///< the object in the base frame
  std::shared_ptr<const scan::MeshBvh> scene;  ///< over object_base
  scan::DepthCameraModel camera;
  Iso3 X_true = Iso3::Identity();     ///< T_flange_camera, truth
  Iso3 X_initial = Iso3::Identity();  ///< what the robot believes before calibration (truth + seeded error)
  Vec3 centre = Vec3::Zero();         ///< the object's bounding-box centre (the stations aim at it)
  std::vector<Iso3> stations;         ///< T_base_camera of the trajectory's views
  std::string bunny_path;             ///< the shipped bunny (object "bunny")
};
/// InputError naming `object.mesh` / `camera.model` for a bad object or camera.
ScanWorld make_scan_world(const ScanRunConfig& cfg, const std::string& bunny_path);

// ------------------------------------------------------------------ arm
/// The simulated arm: the model the software believes (it plans with it and
/// reports FK(believed, q)) and the robot that really moves (FK of the true
/// chain, in the believed base frame through the cell survey's base
/// registration). Without a true robot both are the believed model.
struct ScanArm {
  const KinematicChain* believed = nullptr;
  const KinematicChain* truth = nullptr;        ///< nullptr: the believed model is exact
  const plan::CollisionWorld* world = nullptr;  ///< free space around the object
  Iso3 T_world_truebase = Iso3::Identity();
  Iso3 T_tool = Iso3::Identity();  ///< believed flange -> true flange (constant part of the tool error)
  std::string believed_urdf;
  Eigen::VectorXd home;  ///< start configuration (planning and the driver)
  Iso3 true_flange(const Eigen::VectorXd& q) const;
  Iso3 believed_flange(const Eigen::VectorXd& q) const;
};

/// report.json "kinematics": what the job set up (placement runner only).
struct ScanKinematics {
  std::string believed_urdf, tool_link, true_urdf;  ///< true_urdf "": no true robot
  // the cell survey (with a true robot)
  Iso3 T_believed_truebase = Iso3::Identity(), T_believedflange_trueflange = Iso3::Identity();
  int configurations = 0;
  double tracker_noise_m = 0, rms_residual_m = 0, rms_residual_rad = 0, sigma0 = 0;
  std::string survey_brief;
  double model_error_translation_m = 0, model_error_rotation_rad = 0;
  std::string model_error_source;
  /// The believed model's error at the scan's joint states (set by evaluate_scan).
  bool has_view_error = false;
  double view_error_rms_m = 0, view_error_max_m = 0;
  nlohmann::json to_json() const;
};

// ------------------------------------------------------------------ hand-eye
struct HandEyeCalibration {
  bool on_robot = false;  ///< the robot moved to the stations (else simulated exact poses)
  int stations = 0, rerolled = 0;
  std::vector<std::pair<int, std::string>> unreachable;  ///< station, reason
  Iso3 T_base_target_believed = Iso3::Identity(), T_base_target_estimated = Iso3::Identity();
  double target_offset_from_believed_m = 0, target_error_vs_truth_m = 0;
  int poses = 0;
  std::string method, brief_report;
  Iso3 X = Iso3::Identity();
  handeye::PoseError error;
  double time_s = 0;
  nlohmann::json to_json() const;
};
struct HandEyeStage {
  Iso3 X_used = Iso3::Identity();                      ///< what the rest of the scan believes
  double std_translation_m = 0, std_rotation_rad = 0;  ///< its uncertainty (RMS per axis)
  std::optional<HandEyeCalibration> calibration;       ///< when cfg.calibrate
};
/// With `arm` (placement runner) the robot carries the camera to stations
/// around a target placed where the object will be (IK on the believed
/// model; the camera sees from the true robot); without, exact simulated
/// poses. InputError naming handeye.calibration_radius_m when fewer than 6
/// stations are reachable.
HandEyeStage calibrate_hand_eye(const ScanRunConfig& cfg, const ScanWorld& world, const ScanArm* arm);

/// Prior sigmas of the camera poses in the pose graph: the hand-eye
/// uncertainty `he_*` (its std after calibration, else the configured
/// error), the robot noise and the believed model's error `model_*` (at the
/// flange; `model_source` says where it comes from), in quadrature; the
/// YAML's reconstruction.prior_sigma_* when given (cfg.priors_given).
struct RegistrationPriors {
  double translation_m = 0, rotation_rad = 0;
  std::string source;
};
RegistrationPriors registration_priors(const ScanRunConfig& cfg, double model_translation_m, double model_rotation_rad,
                                       const std::string& model_source, double he_translation_m,
                                       double he_rotation_rad);

// ------------------------------------------------------------------ campaign
struct ScanCampaignInput {
  nlohmann::json frames_definition;     ///< what the frames depend on (the store's definition)
  std::string output;                   ///< the run's folder; the campaign is output/campaign
  std::string output_field = "output";  ///< how the user named `output` (messages)
  const std::atomic<bool>* stop = nullptr;
};
struct ScanCampaign {
  bool paused = false;
  std::string dir;
  ScanPlacement placement = ScanPlacement::Runner;
  int measured = 0, remaining = 0;  ///< remaining: when paused
  int reachable = 0, skipped = 0, failed = 0, measured_this_run = 0;
  int resumed_with_measured = -1;                        ///< -1: a fresh start
  std::vector<std::pair<int, std::string>> unreachable;  ///< waypoint, reason
  double time_s = 0;
  nlohmann::json to_json() const;  ///< report.json "campaign"
};
/// The frames of the stations in `output/campaign/data`. With `arm`: the
/// runner (plan, simulated driver, depth-camera device, journal); the same
/// definition resumes, another is refused (field config_hash); the stop flag
/// pauses after the current frame. Without: flange poses set directly.
ScanCampaign run_scan_campaign_stage(const ScanRunConfig& cfg, const ScanWorld& world, const ScanArm* arm,
                                     const Iso3& X_used, const ScanCampaignInput& in);

// ------------------------------------------------------------------ reconstruction
struct ScanReconstruction {
  bool paused = false;  ///< stopped: nothing kept but the registration (campaign/registration.json)
  std::vector<scan::DepthFrame> frames;
  std::vector<Iso3> true_flange;  ///< where each frame's flange really was (scoring only)
  scan::ReconstructOptions options;
  scan::Reconstruction rec;
  nlohmann::json record;           ///< report.json "reconstruction"
  std::string registration_brief;  ///< of the registration (as reported before a pause when kept)
  double time_s = 0;
};
/// Reconstructs the campaign's frames with the hand-eye the robot believes and
/// the priors; the object pose by global registration of the reference.
ScanReconstruction reconstruct_scan(const ScanRunConfig& cfg, const ScanWorld& world, const ScanArm* arm,
                                    const Iso3& X_used, const RegistrationPriors& priors,
                                    const std::string& campaign_dir, const std::atomic<bool>* stop);

// ------------------------------------------------------------------ evaluation
struct ObjectPoseCheck {
  std::string method, failure;
  bool ok = false;
  Iso3 T_base_object = Iso3::Identity(), T_base_object_truth = Iso3::Identity();
  handeye::PoseError error;
  nlohmann::json to_json() const;
};
struct ScanEvaluation {
  bool paused = false;
  ObjectPoseCheck object_pose;
  double camera_rms_kinematic_m = 0, camera_rms_registered_m = 0;  ///< camera position errors vs the truth
  bool has_view_error = false;  ///< the believed model's own error at the views (runner)
  double view_error_rms_m = 0, view_error_max_m = 0;
  scan::EvaluationResult mesh;
  std::optional<scan::EvaluationResult> noise_floor;
  double time_s = 0;
};
/// Scores the reconstruction against the world's truth: the object pose, the
/// camera positions, the mesh (observability from the true views) and, with
/// cfg.noise_floor, the same frames fused at the true camera poses.
ScanEvaluation evaluate_scan(const ScanRunConfig& cfg, const ScanWorld& world, const ScanArm* arm,
                             const ScanReconstruction& r, const std::atomic<bool>* stop = nullptr);

}  // namespace metrobot::pipelines
