#pragma once
// `metrobot handeye ...` commands as library functions.
#include <string>

#include <nlohmann/json.hpp>

#include "metrobot/handeye/handeye.hpp"
#include "metrobot/handeye/simulation.hpp"

namespace metrobot::jobs {

struct HandeyeSolveJob {
  std::string robot_poses;   ///< CSV x,y,z,qx,qy,qz,qw of T_base_flange
  std::string camera_poses;  ///< CSV x,y,z,qx,qy,qz,qw of T_camera_target
  std::string output;        ///< JSON file
  handeye::SolveOptions solve;
};
/// Reads and checks both files (InputError with file, line and field for bad
/// or degenerate input; nothing is written then), solves, writes the JSON
/// atomically and returns it. JSON keys: X and Z under their frame names
/// (T_flange_camera / T_base_target, or T_base_camera / T_flange_target for
/// eye-to-hand) as 4x4 row-major lists, "<name>_std" {rotation_rad [3],
/// translation_m [3]} and the 12x12 covariance (refined only), method,
/// residuals, motion_consistency (labelled), conditioning, options.
nlohmann::json run_handeye_solve(const HandeyeSolveJob& job);

struct HandeyeSimulateJob {
  handeye::SimulationOptions simulation;
  unsigned long seed = 1;
  int trials = 1;           ///< > 1: trial_000/, trial_001/, ... (trial k uses seed + k)
  bool evaluate = false;    ///< also solve every trial with every method: evaluation.json
  handeye::SolveOptions solve;  ///< options of the evaluation solves (noise model: the simulation's)
  std::string output;       ///< directory
};
/// Writes robot_poses.csv, camera_poses.csv and truth.json (per trial), and
/// with `evaluate` evaluation.json: per trial and method the true rotation
/// (rad) and translation (m) errors of X and Z, the refined standard
/// deviations and the time per solve.
nlohmann::json run_handeye_simulate(const HandeyeSimulateJob& job);

}  // namespace metrobot::jobs
