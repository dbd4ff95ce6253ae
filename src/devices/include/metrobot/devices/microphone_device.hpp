#pragma once
// Simulated microphone for acoustic campaigns (device type `microphone`):
//   device:
//     type: microphone
//     source: "monopole:0.55,0,0.2"   # acoustics::parse_source_spec, base frame
//     frequencies: "500,1000,2000"     # Hz
//     sigma_position: 0.0              # m per axis, one draw per point
//     sigma_measure: 0.0               # relative, unbiased (complex circular)
//     biased: false                    # the seed's amplitude/phase model instead
//     sound_speed: 343.0  density: 1.2
//     settle_time_s: 0.2  measure_time_s: 0.5   # simulated s (scaled by driver.time_scale)
//     seed: 4
//     probe: pressure                  # or pu: a pressure-velocity probe (pu_probe.hpp)
//     sigma_velocity: 0.0              # pu: relative noise on the velocity (unbiased)
// It writes data/wp_NNNNN.csv per waypoint: rows x,y,z,frequency,re,im at the
// commanded point (the pose the robot reached), pressure at the actual
// (perturbed) microphone position, p(t) = Re{P e^{+i w t}} (acoustics'
// convention). With an ArmTruth (a campaign's robot.true_urdf) the microphone
// stands where the true arm puts the tool link; the rows still say where the
// software believes it is. Its random draws depend only on (seed, waypoint),
// so a resumed or retried waypoint reads the same. With `probe: pu` the file
// is pu_probe.hpp's (the same first six columns, then the probe axis, the
// commanded tool z axis, and the particle velocity along the axis the
// probe really has), so every pressure reader still reads it.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/acoustics/microphone.hpp"
#include "metrobot/acoustics/pu_probe.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/devices/arm_truth.hpp"
#include "metrobot/execution/device.hpp"

namespace metrobot::dev {

struct MicrophoneDeviceOptions {
  std::string source;
  std::vector<double> frequencies_hz;
  acoustics::MicrophoneOptions microphone;
  acoustics::Medium medium;
  double settle_time_s = 0.2, measure_time_s = 0.5, time_scale = 1.0;
  unsigned long seed = 4;
  acoustics::ProbeKind probe = acoustics::ProbeKind::Pressure;
  double sigma_velocity = 0.0;  ///< pu: relative, unbiased
  /// Simulation truth (the robot that really moves); not part of to_json():
  /// the campaign's robot section records it.
  ArmTruth arm;
  /// The `device:` keys above, once, for reading and writing
  /// (core/config_json.hpp; defined in microphone_device.cpp).
  template <class A>
  void serialize(A& a);
  /// From the raw `device:` section; InputError naming device.<key>.
  static MicrophoneDeviceOptions from_json(const nlohmann::json& section, const std::string& config_path);
  /// Every key serialize() declares, with "type": "microphone" (from_json
  /// reads it back; `frequencies` as "500,1000,2000").
  nlohmann::json to_json() const;
};

std::unique_ptr<exec::MeasurementDevice> make_microphone_device(const MicrophoneDeviceOptions& options);

}  // namespace metrobot::dev
