#pragma once
// Identifiability indices and selection of the most informative
// configurations (seed, section 2, after Sun & Hollerbach, "Observability
// index selection for robot calibration", ICRA 2008).
//
// With J the column-scaled identification Jacobian over L configurations
// (P columns, singular values s_1 >= ... >= s_P):
//   O1 = (s_1 ... s_P)^(1/P) / sqrt(L)   (Borm & Menq; D-optimality)
//   O2 = s_P / s_1                        (inverse condition number)
//   O3 = s_P                              (minimum singular value)
//   O4 = s_P^2 / s_1                      (noise amplification index)
//   O5 = 1 / sum(1 / s_i)
// Columns are scaled by their norms over the whole candidate pool, so indices
// of different subsets of one pool are comparable.
#include <vector>

#include "metrobot/calibration/model.hpp"

namespace metrobot::calib {

struct Identifiability {
  double O1 = 0, O2 = 0, O3 = 0, O4 = 0, O5 = 0;
  double condition = 0;
  int configurations = 0;
};

/// Stacked nominal identification Jacobians of the model's free parameters.
std::vector<Eigen::MatrixXd> candidate_jacobians(const CalibrationModel& model, const std::vector<Eigen::VectorXd>& qs);
/// Column norms of the stacked Jacobians (the scaling used by the indices).
Eigen::VectorXd column_scale(const std::vector<Eigen::MatrixXd>& jacobians);

Identifiability identifiability(const std::vector<Eigen::MatrixXd>& jacobians, const std::vector<int>& subset,
                                const Eigen::VectorXd& scale);

struct SelectionOptions {
  int exchange_passes = 2;  ///< Fedorov exchange passes after the greedy build
  void validate() const;
};

struct SelectionResult {
  std::vector<int> selected;   ///< indices into the candidate list, in selection order
  Identifiability index;       ///< of the selected set
  Identifiability pool_index;  ///< of the whole pool (reference)
  int swaps = 0;
};

/// Picks K of the candidates maximising O1 (log-determinant of the scaled
/// information matrix): greedy construction, then exchange passes. InputError
/// (field "K") unless 1 <= K <= the number of candidates.
SelectionResult select_configurations(const CalibrationModel& model, const std::vector<Eigen::VectorXd>& candidates,
                                      int K, const SelectionOptions& options = {});

}  // namespace metrobot::calib
