#pragma once
// The main job's (`metrobot run`) configuration: the whole chain on the
// embedded simulated default (calibration, cell, scan, characterize; the
// acoustic stand campaign on request), each
// section one YAML mapping. The keys are serialize()'s, once, for reading,
// writing and docs/CONFIG.md (core/config_archive.hpp); the job reads the
// file (jobs/run_job.hpp).
#include <string>
#include <vector>

#include "metrobot/calibration/identification.hpp"
#include "metrobot/calibration/sampling.hpp"
#include "metrobot/calibration/simulation.hpp"

namespace metrobot::pipelines {

struct RunConfig {
  unsigned long seed = 42;
  // calibration:
  std::string robot = "panda";                      ///< shipped name or URDF path
  std::string tool_link;                            ///< default: the longest chain's leaf
  std::string markers;                              ///< default: shipped tools/markers7.yaml
  int candidates = 600;                             ///< reachable candidate pool
  int select = 98;                                  ///< configurations measured (seed: Panda 98)
  int validation = 60;                              ///< fresh validation configurations
  std::vector<int> budgets = {15, 25, 40, 60, 98};  ///< error-vs-budget curve
  int random_draws = 5;                             ///< random subsets per budget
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
  // characterize: the whole system on the shipped cabinet (issue 12), the calibrated arm
  bool characterize_enabled = true;
  std::string characterize_config;  ///< characterize YAML; default: embedded (the cabinet on the turntable)
  // acoustics: microphone campaign around a source on a stand with the calibrated robot (off by
  // default: characterize measures a real structure instead)
  bool acoustics_enabled = false;
  std::string acoustics_campaign;  ///< campaign YAML; default: embedded (source on a stand, 362-point P1 sphere)
  bool noise_study = true;

  /// The keys of the YAML file, once, for reading, writing and docs/CONFIG.md
  /// (core/config_archive.hpp).
  template <class A>
  void serialize(A& a) {
    a("seed", seed, "seed of every random draw");
    a.section("calibration", [&] {
      a("robot", robot, "shipped robot name (panda, ur10e) or URDF path");
      a("tool_link", tool_link, "link carrying the markers (default: the leaf of the longest chain)");
      a("markers", markers, "markers YAML (default: shipped tools/markers7.yaml)");
      a("candidates", candidates, "reachable candidate configurations sampled");
      a("select", select, "configurations measured (the most informative, O1)");
      a("validation", validation, "fresh validation configurations");
      a("budgets", budgets, "budgets of the error-vs-budget curve");
      a("random_draws", random_draws, "random subsets per budget");
      a("sampler", sampling.sampler, "random or scan");
      a("tracker_noise_m", simulation.tracker_noise_m, "tracker noise per coordinate, m");
      a("occlusion_probability", simulation.occlusion_probability, "probability a marker is occluded");
      a("outlier_probability", simulation.outlier_probability, "probability of a gross tracker outlier");
      a("origin_translation_sigma_m", simulation.origin_translation_sigma_m, "true robot: joint origin error, m");
      a("origin_rotation_sigma_rad", simulation.origin_rotation_sigma_rad, "true robot: joint origin error, rad");
      a("joint_offset_sigma_rad", simulation.joint_offset_sigma_rad, "true robot: encoder offsets, rad");
      a("robust_loss", identify.robust_loss, "none, huber or cauchy");
      a("robust_scale_m", identify.robust_scale_m, "robust loss scale, m");
    });
    a.section("cell", [&] {
      a("enabled", cell_enabled, "reachability of a campaign in the cell");
      a("cell", cell, "cell YAML (default: shipped cells/table-wall.yaml)");
      a("trajectory", trajectory, "trajectory YAML (default: shipped trajectories/sphere.yaml)");
    });
    a.section("scan", [&] {
      a("enabled", scan_enabled, "scan the object");
      a("config", scan_config, "scan run YAML (default: embedded)");
    });
    a.section("characterize", [&] {
      a("enabled", characterize_enabled, "scan, measure and reconstruct the shipped cabinet (metrobot characterize)");
      a("config", characterize_config, "characterize YAML (default: embedded)");
    });
    a.section("acoustics", [&] {
      a("enabled", acoustics_enabled, "acoustic campaign and reconstruction");
      a("campaign", acoustics_campaign, "acoustic campaign YAML (default: embedded)");
      a("noise_study", noise_study, "error vs noise study");
    });
  }
  void validate() const;  ///< InputError naming `section.key`
};

}  // namespace metrobot::pipelines
