#pragma once
// The simulated optical tracker (device type `tracker`): what `calibrate
// measure` reads from the NatNet tracker (natnet_device.hpp), made from the
// simulation truth, so `metrobot run` measures its calibration on the same
// path as a lab does (issue 13.2):
//   device:
//     type: tracker
//     truth: calibration/truth.json   # the tracker's pose and the tool's true markers
//     noise_m: 0.0002                  # per axis and frame
//     frames: 1                        # averaged per configuration
//     occlusion_probability: 0.0       # per marker and configuration
//     outlier_probability: 0.0         # per marker and configuration
//     outlier_magnitude_m: 0.005
//     settle_time_s: 0.5  measure_time_s: 0.05   # simulated s (scaled by driver.time_scale)
//     seed: 1
// `truth` is the truth.json `calibrate simulate` and `metrobot run` write
// (T_tracker_base, 4x4 rows: the tracker frame from the true robot's base;
// markers: the true marker positions, tool-link frame, m). With an ArmTruth
// (the campaign's robot.true_urdf) the markers are where the true arm puts
// them, FK_true(q) in the true robot's own base frame (ArmTruth::true_flange);
// without one, where the believed model does. data/wp_NNNNN.csv is the
// NatNet device's (marker,x,y,z,spread_m,frames; NaN when occluded), so
// calibrate measure reads both alike. Draws depend only on (seed, waypoint):
// a retried or resumed waypoint reads the same. Fewer than three markers
// seen is a Failed measurement, as with the real tracker.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/core/geometry.hpp"
#include "metrobot/devices/arm_truth.hpp"
#include "metrobot/execution/device.hpp"

namespace metrobot::dev {

struct TrackerDeviceOptions {
  std::string truth;  ///< as written (relative to the config)
  double noise_m = 0.2e-3;
  int frames = 1;
  double occlusion_probability = 0.0, outlier_probability = 0.0, outlier_magnitude_m = 5e-3;
  double settle_time_s = 0.5, measure_time_s = 0.05, time_scale = 1.0;
  unsigned long seed = 1;

  /// Read from `truth` by from_json (simulation truth; not in to_json()).
  std::string truth_path;
  Iso3 T_tracker_base = Iso3::Identity();
  std::vector<Vec3> markers;
  ArmTruth arm;

  template <class A>
  void serialize(A& a);
  /// From the raw `device:` section, the truth file resolved against the
  /// config's directory and read: InputError naming device.<key>, or the
  /// truth file and its field.
  static TrackerDeviceOptions from_json(const nlohmann::json& section, const std::string& config_path);
  nlohmann::json to_json() const;
};

std::unique_ptr<exec::MeasurementDevice> make_tracker_device(const TrackerDeviceOptions& options);

}  // namespace metrobot::dev
