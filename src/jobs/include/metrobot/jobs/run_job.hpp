#pragma once
// The main job (`metrobot run`): the whole chain that exists so far on the
// embedded simulated default — calibrate the arm (select configurations,
// measure them with the simulated tracker, identify, verify), then scan and
// acoustics when available — and one HTML report.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/calibration/identification.hpp"
#include "metrobot/calibration/sampling.hpp"
#include "metrobot/calibration/simulation.hpp"

namespace metrobot::jobs {

struct RunConfig {
  unsigned long seed = 42;
  // calibration:
  std::string robot = "panda";   ///< shipped name or URDF path
  std::string tool_link;         ///< default: the longest chain's leaf
  std::string markers;           ///< default: shipped tools/markers7.yaml
  int candidates = 600;          ///< reachable candidate pool
  int select = 98;               ///< configurations measured (seed: Panda 98)
  int validation = 60;           ///< fresh validation configurations
  std::vector<int> budgets = {15, 25, 40, 60, 98};  ///< error-vs-budget curve
  int random_draws = 5;          ///< random subsets per budget
  calib::SimulationOptions simulation;
  calib::SamplingOptions sampling;
  calib::IdentifyOptions identify;
  // cell: reachability of a measurement campaign with the calibrated robot
  bool cell_enabled = true;
  std::string cell;        ///< default: shipped cells/table-wall.yaml
  std::string trajectory;  ///< default: shipped trajectories/sphere.yaml
  // scan: 10-view ring scan of the 10 cm bunny, hand-eye calibration first
  bool scan_enabled = true;
  std::string scan_config;  ///< scan run YAML; default: embedded (examples/scan-bunny.yaml's settings)
  // acoustics: microphone campaign with the calibrated robot, reconstruction, noise study
  bool acoustics_enabled = true;
  std::string acoustics_campaign;  ///< campaign YAML; default: embedded (source on a stand, 362-point P1 sphere)
  bool noise_study = true;

  /// Reads a YAML config (keys as in to_yaml()); unknown keys and bad values
  /// are InputErrors naming file, line and key.
  static RunConfig from_yaml(const std::string& path);
  std::string to_yaml() const;
  void validate() const;
};

/// Runs everything into `output` (created), returns the summary printed by the CLI.
nlohmann::json run_main(const RunConfig& config, const std::string& output);

}  // namespace metrobot::jobs
