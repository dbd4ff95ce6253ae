#pragma once
// The configuration of a simulated scan campaign (`metrobot scan run CONFIG`,
// examples/scan-bunny.yaml; docs/CONFIG.md lists every key): its keys are
// declared once in serialize() (core/config_archive.hpp), which reads the
// YAML strictly, writes the effective configuration and lists the keys for
// the documentation test. Units m, rad; frames: the robot base.
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/geometry.hpp"
#include "metrobot/handeye/handeye.hpp"
#include "metrobot/scan/reconstruct.hpp"

namespace metrobot::pipelines {

/// The camera stations of the scan: one ring at `latitude`, or a half-sphere
/// of rings at `latitudes` (scan/scan_campaign.hpp).
enum class ScanTrajectory { Ring, HalfSphere };
/// How the camera reaches its stations: the robot on the campaign runner (IK,
/// paths, simulated driver, journal) or flange poses set directly (no robot).
enum class ScanPlacement { Runner, Direct };

const char* to_string(ScanTrajectory t);
const char* to_string(ScanPlacement p);
/// The value named `name`; InputError(field) listing the names, with a
/// "did you mean" for a near miss.
ScanTrajectory scan_trajectory_from_string(const std::string& name, const std::string& field = "trajectory.type");
ScanPlacement scan_placement_from_string(const std::string& name, const std::string& field = "robot.placement");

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
  ScanTrajectory trajectory = ScanTrajectory::Ring;
  double latitude_rad = M_PI / 4;
  std::vector<double> latitudes_rad = {M_PI / 3, M_PI / 4, M_PI / 6};
  double radius_m = 0.2;
  int count = 10;
  // hand-eye
  Vec3 handeye_xyz = Vec3(0.035, -0.02, 0.06), handeye_rpy = Vec3(0.05, -0.08, 1.6);  ///< truth
  double handeye_error_translation_m = 0.002, handeye_error_rotation_rad = 0.0045;
  bool calibrate = true;
  handeye::Method handeye_method = handeye::Method::Refined;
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
  std::string robot = "panda";  ///< the model the software believes (nominal or calibrated URDF)
  /// The robot that really moves (simulation truth, e.g. calibration's
  /// simulation/true.urdf); "" = the believed model (no kinematic error).
  std::string true_robot;
  ScanPlacement placement = ScanPlacement::Runner;
  /// Noise of every flange pose the robot reports (repeatability, per axis at
  /// the flange): the scan frames and the hand-eye calibration poses alike.
  /// The defaults are the arm's repeatability (calibration/cell_survey.hpp's kRobotRepeatability*).
  double robot_sigma_translation_m = 1e-4;
  double robot_sigma_rotation_rad = 5e-4;
  /// Positional error (RMS, m) of the believed model itself; -1: from
  /// calibration.json next to robot.urdf (its validation RMS), else a nominal
  /// model's (5 mm). Sets the registration priors and the residual check of
  /// the cell survey.
  double model_error_m = -1;
  double time_scale = 1e-3;
  // processing
  scan::ReconstructOptions reconstruction;
  bool priors_given = false;  ///< reconstruction.prior_sigma_* set in the YAML (else derived from the noise)
  int evaluation_samples = 100000;
  bool noise_floor = false;  ///< also reconstruct with the true camera poses (the noise floor)
  std::string source;        ///< config file

  /// The YAML keys, once, for reading, writing and docs/CONFIG.md.
  template <class A>
  void serialize(A& a) {
    a.section("scan", [&] {
      a("id", id, "campaign name (journal events, report title); default: the file's stem");
      a("seed", seed, "master seed: camera noise, hand-eye error direction, calibration noise");
    });
    a.section("object", [&] {
      a("mesh", object, "reference object: bunny, sphere:R, box:SX,SY,SZ, cylinder:R,H, composite[:L] or a mesh file");
      a("size_m", object_size_m, "largest extent after scaling (0: keep)");
      pose6(a, "pose", "object.pose", object_xyz, object_rpy, "T_base_object [x, y, z, roll, pitch, yaw]");
    });
    a.section("camera", [&] {
      a("model", camera, "camera preset: d435 or d405");
      a("min_range_m", min_range_m, "near clip (m)");
      a("max_range_m", max_range_m, "far clip (m; -1: the preset's)");
      a("noise", camera_noise, "stereo depth noise, dropouts and flying pixels");
    });
    a.section("trajectory", [&] {
      named(a, "type", trajectory, &scan_trajectory_from_string, "trajectory.type", "ring or half-sphere");
      a("latitude", latitude_rad, "ring latitude (rad)");
      a("latitudes", latitudes_rad, "half-sphere latitudes (rad)");
      a("radius", radius_m, "view distance (m)");
      a("count", count, "views per ring");
    });
    a.section("handeye", [&] {
      pose6(a, "truth", "handeye.truth", handeye_xyz, handeye_rpy, "simulated true T_flange_camera");
      a("error_translation_m", handeye_error_translation_m, "error of the initial guess (m)");
      a("error_rotation_rad", handeye_error_rotation_rad, "error of the initial guess (rad)");
      a("calibrate", calibrate, "calibrate the hand-eye transform on the robot first");
      named(a, "method", handeye_method, &handeye::method_from_string, "handeye.method",
            "refined, park, daniilidis or shah");
      a("calibration_azimuths", calibration_azimuths, "stations per latitude");
      a("calibration_latitudes", calibration_latitudes_rad, "station latitudes (rad)");
      a("calibration_rolls", calibration_rolls_rad, "camera rolls about the optical axis at every station (rad)");
      a("calibration_tilt", calibration_tilt_rad, "optical axis tilt off the target (rad)");
      a("calibration_radius_m", calibration_radius_m, "station distance (m)");
    });
    a.section("robot", [&] {
      a("urdf", robot, "the model the software believes");
      a("true_urdf", true_robot, "simulation: the robot that really moves");
      named(a, "placement", placement, &scan_placement_from_string, "robot.placement", "runner or direct");
      a("sigma_translation_m", robot_sigma_translation_m, "repeatability per axis at the flange (m)");
      a("sigma_rotation_rad", robot_sigma_rotation_rad, "repeatability per axis at the flange (rad)");
      a("model_error_m", model_error_m, "the believed model's own error (m; -1: calibration.json, else 5 mm)");
      a("time_scale", time_scale, "simulated driver time scale");
    });
    a.section("reconstruction", [&] {
      auto& r = reconstruction.registration;
      std::string method = scan::to_string(r.method);
      a("method", method, "pose-graph, sequential or none");
      r.method = scan::registration_method_from_string(method, "reconstruction.method");
      a("voxel_m", r.preprocess.voxel_m, "registration voxel (m)");
      a("icp_max_correspondence_m", r.icp.max_correspondence_m, "ICP correspondence distance (m)");
      a("tukey_k_m", r.icp.tukey_k_m, "ICP robust kernel (m)");
      a("tsdf_voxel_m", reconstruction.fusion.voxel_m, "fusion grid (m)");
      a("tsdf_truncation_m", reconstruction.fusion.truncation_m, "fusion truncation (m)");
      // Absent means derived (priors_given): the effective configuration writes them only when given.
      if (!std::is_same_v<A, config::YamlWriter> || priors_given) {
        a("prior_sigma_translation_m", r.prior_sigma_translation_m, "pose-graph prior (m); absent: from the noise");
        a("prior_sigma_rotation_rad", r.prior_sigma_rotation_rad, "pose-graph prior (rad); absent: from the noise");
      }
      a("noise_floor", noise_floor, "also reconstruct with the true camera poses");
    });
    a.section("evaluation", [&] { a("samples", evaluation_samples, "reference samples of the metrics"); });
  }

  /// The YAML's values into a configuration: InputError naming file, line and
  /// `section.key` (unknown key, wrong type, invalid value). `root` is the
  /// document read from `path`; relative robot paths resolve against the
  /// file's folder first.
  static ScanRunConfig from_yaml_node(const YAML::Node& root, const std::string& path);
  /// The configuration echo of report.json (and the frames' definition hash).
  nlohmann::json to_json() const;
  /// The effective configuration as YAML (every key).
  std::string to_yaml() const;
  void validate() const;  ///< InputError naming `section.key`

 private:
  template <class A>
  static void pose6(A& a, const char* key, const char* field, Vec3& xyz, Vec3& rpy, const char* doc) {
    std::vector<double> v = {xyz.x(), xyz.y(), xyz.z(), rpy.x(), rpy.y(), rpy.z()};
    a(key, v, doc);
    if (v.size() != 6) throw InputError("", 0, field, "expected 6 numbers");
    xyz = Vec3(v[0], v[1], v[2]);
    rpy = Vec3(v[3], v[4], v[5]);
  }
  template <class A, class E>
  static void named(A& a, const char* key, E& value, E (*from)(const std::string&, const std::string&),
                    const char* field, const char* doc) {
    std::string s = to_string(value);
    a(key, s, doc);
    value = from(s, field);
  }
};

}  // namespace metrobot::pipelines
