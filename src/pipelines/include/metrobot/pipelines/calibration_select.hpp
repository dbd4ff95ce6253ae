#pragma once
// Selection of the most informative calibration configurations as a stage:
// a reachable candidate pool, the exchange selection on O1, and the figures
// that judge it (the pool's, a random subset's of the same size, the
// condition number `calibrate identify` will judge). The summary is what
// `calibrate select` writes beside its CSV (to_json()) and prints.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "metrobot/calibration/model.hpp"
#include "metrobot/calibration/sampling.hpp"
#include "metrobot/calibration/selection.hpp"
#include "metrobot/core/geometry.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::pipelines {

struct SelectSummary {
  // Set by the caller:
  std::string metrobot, comment;
  unsigned long seed = 1;
  std::vector<std::string> reliability_issues;
  // Set by select_calibration_configurations():
  int candidates = 0, selected = 0, n_parameters = 0, min_configurations = 0, swaps = 0;
  calib::SamplingOptions sampling_options;
  std::string sampling;  ///< the pool's summary line
  calib::Identifiability selected_index, random_subset_index, pool_index;
  /// Condition number with the columns scaled over the selected set itself
  /// (the one identify judges; the indices above scale over the pool).
  double condition_own_scaling = 0;
  std::vector<Eigen::VectorXd> configurations;  ///< the selected ones, rad

  bool reliable() const { return reliability_issues.empty(); }
  nlohmann::json to_json() const;
  /// The table `calibrate select` prints.
  std::string brief_report() const;
};

/// The identifiability indices of a random subset of `k` of the candidates
/// whose Jacobians are `jacobians` (columns scaled over all of them): one
/// shuffle of the candidate indices from `rng`, its first k.
calib::Identifiability random_subset_index(const std::vector<Eigen::MatrixXd>& jacobians, int k, Rng& rng);

/// `model`: of `chain` with `markers` (calib::MeasurementKind::Points).
/// Samples `candidates` reachable configurations, selects `select` of them
/// and draws the random reference subset, all from `rng` in that order.
SelectSummary select_calibration_configurations(const calib::CalibrationModel& model, const RobotModel& robot,
                                                const KinematicChain& chain, const std::vector<Vec3>& markers,
                                                int candidates, int select, const calib::SamplingOptions& sampling,
                                                const calib::SelectionOptions& selection, Rng& rng);

}  // namespace metrobot::pipelines
