#pragma once
// Accuracy versus the number of measured configurations (the main job's
// curve): what choosing the configurations by the identifiability index O1
// buys over drawing them at random from the same reachable pool.
#include <vector>

#include <Eigen/Core>

#include "metrobot/calibration/identification.hpp"
#include "metrobot/calibration/model.hpp"
#include "metrobot/calibration/simulation.hpp"
#include "metrobot/pipelines/calibration_report.hpp"

namespace metrobot::pipelines {

struct BudgetCurveOptions {
  std::vector<int> budgets = {15, 25, 40, 60, 98};  ///< configurations per point of the curve, each in [1, pool size]
  int random_draws = 5;                             ///< random subsets per budget (>= 1)
  calib::SimulationOptions simulation;              ///< the tracker that measures every subset
  calib::IdentifyOptions identify;
  void validate(int pool_size) const;  ///< InputError naming the field
};

/// For each budget K: the K configurations of `pool` with the largest O1
/// (calib::select_configurations, one exchange pass) and `random_draws`
/// random K-subsets of it, each measured on `truth` with fresh tracker noise,
/// identified (`model`) and verified against `validation_truth` (noise-free
/// marker positions of the true robot): the validation RMS error in mm. The
/// selected set is measured `random_draws` times too, so that the comparison
/// is the same number of noise realisations on both sides (mean; the random
/// side also its standard deviation over the subsets). Draws from `rng`, per
/// budget in order: the selected set's measurements (random_draws times),
/// then per random subset a shuffle of the pool and its measurements.
BudgetCurve budget_curve(const calib::CalibrationModel& model, const std::vector<Eigen::VectorXd>& pool,
                         const calib::TrueRobot& truth, const std::vector<calib::Observation>& validation_truth,
                         const BudgetCurveOptions& options, Rng& rng);

}  // namespace metrobot::pipelines
