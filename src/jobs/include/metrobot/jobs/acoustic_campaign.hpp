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
// and a simulated microphone, `device: {type: microphone, ...}`
// (devices/microphone_device.hpp). With `robot: {true_urdf: FILE}` the arm
// that moves is that robot: the microphone stands where it puts the tool
// link (see pipelines/calibration_sim_arm.hpp), the rows still say where the software believes it is.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/microphone.hpp"
#include "metrobot/execution/device.hpp"
#include "metrobot/pipelines/acoustic_summaries.hpp"
#include "metrobot/pipelines/acoustic_trajectory.hpp"
#include "metrobot/pipelines/campaign_data.hpp"
#include "metrobot/planning/environment.hpp"
#include "metrobot/planning/trajectories.hpp"

namespace metrobot::jobs {

using pipelines::acoustic_trajectory;        // pipelines/acoustic_trajectory.hpp
using pipelines::collect_acoustic_campaign;  // pipelines/campaign_data.hpp
using pipelines::CollectedMeasurements;

/// `metrobot acoustic collect --journal DIR --output CSV`: writes the
/// measurement CSV and its sidecar (counts, skipped waypoints with reasons,
/// the device's source and noise settings). Returns the sidecar.
pipelines::CollectSummary run_acoustic_collect(const std::string& journal_dir, const std::string& output_csv);

}  // namespace metrobot::jobs
