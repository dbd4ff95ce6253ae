#pragma once
// Simulated depth camera on the arm (device type `depth_camera`): renders a
// reference object placed in the base frame (scan::render, the scan module's
// stereo noise model) from where the robot really puts the camera, and
// writes one frame per waypoint (scan/frame_io.hpp: depth PNG + JSON with the
// joint state and the mount pose the robot reports).
//   device:
//     type: depth_camera
//     camera: d435                # preset: d435 | d405
//     min_range_m: 0.11           # near clip (m); max_range_m: the preset's unless > 0
//     noise: true                 # false: ideal depth
//     object: bunny               # scan::reference_object spec or a mesh file (relative to the YAML)
//     object_size_m: 0.1          # largest extent after scaling (0: keep)
//     object_pose: [0.45, 0, 0.1, 0, 0, 0]     # T_base_object [x, y, z, roll, pitch, yaw] (m, rad)
//     T_tool_camera: [0, 0, 0, 0, 0, 0]         # the camera on the tool link (truth)
//     sigma_translation_m: 0.0    # noise of the reported mount pose, per axis
//     sigma_rotation_rad: 0.0
//     settle_time_s: 0.0  measure_time_s: 0.0  # simulated s (scaled by driver.time_scale)
//     seed: 1
// The camera sees the scene from true_mount(q) * T_tool_camera (ArmTruth;
// unset: the request's T_base_tool); the frame records reported_mount(q)
// (unset: T_base_tool) with the configured noise. Every draw depends only on
// (seed, waypoint): a retried or resumed waypoint gives the same frame.
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "metrobot/core/geometry.hpp"
#include "metrobot/devices/arm_truth.hpp"
#include "metrobot/execution/device.hpp"
#include "metrobot/scan/camera.hpp"
#include "metrobot/scan/types.hpp"

namespace metrobot::dev {

struct DepthCameraDeviceOptions {
  std::string camera = "d435";
  double min_range_m = 0.11, max_range_m = -1;  ///< -1: the preset's
  bool noise = true;
  std::string object = "bunny";
  double object_size_m = 0.1;
  Iso3 T_base_object = make_transform(Vec3(0.45, 0.0, 0.1), Vec3::Zero());
  Iso3 T_tool_camera = Iso3::Identity();
  double sigma_translation_m = 0, sigma_rotation_rad = 0;
  double settle_time_s = 0, measure_time_s = 0, time_scale = 1.0;
  unsigned long seed = 1;
  std::string bunny_path;  ///< the shipped data/objects/bunny.ply (object spec "bunny"); set by the caller
  ArmTruth arm;            ///< simulation truth; not in to_json()
  /// The `device:` keys above, once, for reading and writing
  /// (core/config_json.hpp; defined in depth_camera_device.cpp).
  template <class A>
  void serialize(A& a);
  /// From the raw `device:` section; a relative object file is taken relative
  /// to `config_path`'s folder. InputError naming device.<key>.
  static DepthCameraDeviceOptions from_json(const nlohmann::json& section, const std::string& config_path);
  /// Every key serialize() declares, with "type": "depth_camera" (from_json
  /// reads it back; the object file as resolved).
  nlohmann::json to_json() const;
  /// The camera model (preset with this range and noise), validated.
  scan::DepthCameraModel camera_model() const;
  /// The object placed in the base frame (the scene the camera renders).
  scan::TriMesh scene_mesh() const;
};

/// Loads the object and the camera model (InputError naming device.<key>).
std::unique_ptr<exec::MeasurementDevice> make_depth_camera_device(const DepthCameraDeviceOptions& options);

}  // namespace metrobot::dev
