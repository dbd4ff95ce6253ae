#pragma once
// Acoustic measurement campaigns on the campaign runner.
//
// A campaign YAML (see campaign_jobs.hpp) measures on an acoustic mesh with
//   trajectory:
//     type: acoustic_mesh
//     center: [x, y, z]      # sphere centre (default: the cell's studied object)
//     diameter: 0.5          # geodesic sphere (m) ...
//     resolution: 0.05       # ... with this mean edge (m)
//     mesh: file.msh         # ... or a mesh file (.msh/.ply, base frame), instead of diameter/resolution
//     elements: P0           # P0: one point per triangle, P1: per vertex
// The probe pose at each point has its z axis along the inward normal
// (acoustics::measurement_points), in the mesh's visiting order.
//
// and a simulated microphone with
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
// The device writes data/wp_NNNNN.csv per waypoint: rows x,y,z,frequency,re,im
// at the commanded point (the pose the robot reached), pressure at the
// actual (perturbed) microphone position. With `robot: {true_urdf: FILE}`
// the arm that moves is that robot: the microphone stands where it puts the
// tool link (see sim_arm.hpp), the rows still say where the software
// believes it is. Its random draws depend only on
// (seed, waypoint), so a resumed or retried waypoint reads the same.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/microphone.hpp"
#include "metrobot/execution/device.hpp"
#include "metrobot/jobs/sim_arm.hpp"
#include "metrobot/planning/environment.hpp"
#include "metrobot/planning/trajectories.hpp"

namespace YAML {
class Node;
}

namespace metrobot::jobs {

/// Mesh and probe poses of an `acoustic_mesh` trajectory section.
struct AcousticTrajectory {
  acoustics::TriMesh mesh;
  acoustics::ElementKind elements = acoustics::ElementKind::P0;
  std::vector<plan::MeasurementPose> poses;   ///< id = index in visiting order
  nlohmann::json summary = nlohmann::json::object();
};
/// InputError with file, line and key on bad input.
AcousticTrajectory acoustic_trajectory(const YAML::Node& trajectory, const std::string& config_path,
                                       const plan::Environment& env);

struct MicrophoneDeviceOptions {
  std::string source;
  std::vector<double> frequencies_hz;
  acoustics::MicrophoneOptions microphone;
  acoustics::Medium medium;
  double settle_time_s = 0.2, measure_time_s = 0.5, time_scale = 1.0;
  unsigned long seed = 4;
  /// Simulation truth: the robot that really moves (robot.true_urdf of the
  /// campaign). The microphone then samples the field where the true arm puts
  /// it, while the software records the commanded (believed) point; nullptr:
  /// the believed model is exact. Not part of to_json(): the campaign's
  /// robot section records it.
  std::shared_ptr<const TrueArm> true_arm;
  /// From the raw `device:` section; InputError naming device.<key>.
  static MicrophoneDeviceOptions from_json(const nlohmann::json& section, const std::string& config_path);
  nlohmann::json to_json() const;
};

std::unique_ptr<exec::MeasurementDevice> make_microphone_device(const MicrophoneDeviceOptions& options);
/// Puts the simulated microphone made by make_microphone_device() on the
/// true arm (MicrophoneDeviceOptions::true_arm); false for any other device.
bool attach_true_arm(exec::MeasurementDevice& device, std::shared_ptr<const TrueArm> arm);

/// Measurements of a finished (or partial) acoustic campaign.
struct CollectedMeasurements {
  std::vector<acoustics::PressureSample> samples;  ///< waypoint order, then frequency
  std::vector<int> measured_waypoints;
  std::vector<std::pair<int, std::string>> skipped, failed;
  std::vector<int> pending;
  nlohmann::json campaign;  ///< the recorded definition (config, device section)
};
/// Reads the journal and the data files (checking each SHA-256): InputError
/// naming the file when one is missing, altered or malformed.
CollectedMeasurements collect_acoustic_campaign(const std::string& journal_dir);

/// `metrobot acoustic collect --journal DIR --output CSV`: writes the
/// measurement CSV and its sidecar (counts, skipped waypoints with reasons,
/// the device's source and noise settings). Returns the sidecar.
nlohmann::json run_acoustic_collect(const std::string& journal_dir, const std::string& output_csv);

}  // namespace metrobot::jobs
