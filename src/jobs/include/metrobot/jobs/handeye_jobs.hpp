#pragma once
// `metrobot handeye ...` commands as library functions.
#include <string>

#include "metrobot/pipelines/handeye_summary.hpp"

namespace metrobot::jobs {

struct HandeyeSolveJob {
  std::string robot_poses;   ///< CSV x,y,z,qx,qy,qz,qw of T_base_flange
  std::string camera_poses;  ///< CSV x,y,z,qx,qy,qz,qw of T_camera_target
  std::string output;        ///< JSON file
  handeye::SolveOptions solve;
};
/// Reads and checks both files (InputError with file, line and field for bad
/// or degenerate input; nothing is written then), solves, writes the summary's
/// JSON (HandeyeSolveSummary::to_json) atomically and returns the summary.
pipelines::HandeyeSolveSummary run_handeye_solve(const HandeyeSolveJob& job);

struct HandeyeSimulateJob {
  handeye::SimulationOptions simulation;
  unsigned long seed = 1;
  int trials = 1;               ///< > 1: trial_000/, trial_001/, ... (trial k uses seed + k)
  bool evaluate = false;        ///< also solve every trial with every method: evaluation.json
  handeye::SolveOptions solve;  ///< options of the evaluation solves (noise model: the simulation's)
  std::string output;           ///< directory
};
/// Writes robot_poses.csv, camera_poses.csv and truth.json (per trial), and
/// with `evaluate` evaluation.json (HandeyeSimulateSummary::evaluation_json).
pipelines::HandeyeSimulateSummary run_handeye_simulate(const HandeyeSimulateJob& job);

}  // namespace metrobot::jobs
