#pragma once
// Hand-eye calibration's typed results: a solve (what `handeye solve` writes
// and prints) and simulated trials, optionally solved with every method and
// scored against the truth (what `handeye simulate` writes and prints).
#include <array>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/handeye/handeye.hpp"
#include "metrobot/handeye/simulation.hpp"

namespace metrobot::pipelines {

struct HandeyeSolveSummary {
  std::string metrobot;                   ///< version (set by the caller)
  std::string robot_poses, camera_poses;  ///< absolute paths (set by the caller)
  handeye::HandEyeResult result;
  handeye::SolveOptions options;
  /// X and Z under their frame names, stds and covariance (refined only),
  /// residuals, motion consistency, conditioning, options, brief_report.
  nlohmann::json to_json() const;
  std::string brief_report() const { return result.brief_report(); }
};

/// One simulated trial (trial k has seed base + k) and, when evaluated,
/// every method's solve of it.
struct HandeyeTrial {
  int index = 0;
  unsigned long seed = 0;
  handeye::SimulatedData data;
  struct Solve {
    handeye::Method method = handeye::Method::Refined;
    handeye::HandEyeResult result;
    handeye::PoseError X, Z;  ///< true errors
    double time_s = 0;
  };
  std::vector<Solve> solves;  ///< empty when not evaluated
  nlohmann::json evaluation_json() const;
};

/// Median, 95th percentile (linear interpolation) and maximum of a sample.
struct Distribution {
  double median = 0, p95 = 0, max = 0;
  bool empty = true;
};
Distribution distribution_of(std::vector<double> v);

struct HandeyeSimulateSummary {
  // Set by the caller:
  std::string metrobot, output, evaluation_path;  ///< evaluation_path: "" unless evaluated
  // Set by simulate_handeye_trials():
  handeye::SimulationOptions simulation;
  unsigned long seed = 1;
  int trials = 0;
  int poses = 0;  ///< per trial
  bool evaluated = false;
  std::vector<HandeyeTrial> results;
  /// Per method: distributions of the true errors, X translation (m),
  /// X rotation (rad), Z translation, Z rotation.
  std::map<handeye::Method, std::array<Distribution, 4>> errors;

  /// truth.json of trial k.
  nlohmann::json truth_json(int k) const;
  /// evaluation.json (with evaluated).
  nlohmann::json evaluation_json() const;
  nlohmann::json to_json() const;
  /// What `handeye simulate` prints.
  std::string brief_report() const;
};

/// Draws `trials` half-sphere data sets (trial k from Rng(seed + k)); with
/// `evaluate`, solves each with every method (options `solve`, mode and noise
/// model the simulation's) and scores them against the truth.
HandeyeSimulateSummary simulate_handeye_trials(const handeye::SimulationOptions& simulation, int trials,
                                               unsigned long seed, bool evaluate, const handeye::SolveOptions& solve);

}  // namespace metrobot::pipelines
