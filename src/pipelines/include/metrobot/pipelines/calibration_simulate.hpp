#pragma once
// Simulated tracker measurements as a stage: a true robot drawn about the
// nominal one and its markers measured at given configurations (what
// `calibrate simulate` writes).
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "metrobot/calibration/simulation.hpp"

namespace metrobot::pipelines {

struct SimulateSummary {
  unsigned long seed = 1;  ///< set by the caller
  std::string output;      ///< set by the caller
  calib::TrueRobot truth;
  std::vector<calib::Observation> calibration, validation;              ///< measured
  std::vector<calib::Observation> calibration_truth, validation_truth;  ///< noise-free
  nlohmann::json to_json() const;
  std::string brief_report() const;
};

/// Draws the true robot, gives it `compliance` (off by default: a rigid
/// arm), then measures `qcal` and `qval` (in that order, from `rng`; the
/// compliance draws nothing, so the noise is the rigid run's).
SimulateSummary simulate_tracker(const KinematicChain& chain, const std::vector<Vec3>& markers,
                                 const std::vector<Eigen::VectorXd>& qcal, const std::vector<Eigen::VectorXd>& qval,
                                 const calib::SimulationOptions& options, Rng& rng,
                                 const calib::JointCompliance& compliance = {});

}  // namespace metrobot::pipelines
