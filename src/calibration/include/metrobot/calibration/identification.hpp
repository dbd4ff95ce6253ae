#pragma once
// Levenberg-Marquardt identification of the minimal parameter set (Ceres),
// its covariance, and verification statistics.
#include <string>
#include <vector>

#include "metrobot/calibration/measurements.hpp"
#include "metrobot/calibration/model.hpp"

namespace metrobot::calib {

struct IdentifyOptions {
  /// "none", "huber" or "cauchy" (per marker observation).
  std::string robust_loss = "none";
  /// Scale of the robust loss, m (residuals well below it count as inliers).
  double robust_scale_m = 1e-3;
  int max_iterations = 200;
  double function_tolerance = 1e-16;
  double gradient_tolerance = 1e-16;
  double parameter_tolerance = 1e-14;
  /// Relative threshold (on the column-scaled identification Jacobian) below
  /// which a parameter counts as not identifiable by the data.
  double rank_tolerance = 1e-7;
  int threads = 1;
  void validate() const;  ///< InputError naming the bad field
};

struct HeldParameter {
  int index = -1;      ///< into CalibrationModel::parameters()
  std::string reason;  ///< why the data cannot identify it
};

struct IdentificationResult {
  Iso3 T_tracker_base_fit = Iso3::Identity();  ///< rigid point-set fit of the nominal model (start)
  Eigen::VectorXd values;                      ///< all candidate parameters (model order)
  std::vector<int> estimated;                  ///< indices estimated from the data
  std::vector<HeldParameter> unidentifiable;   ///< minimal-set members held at nominal
  Eigen::MatrixXd covariance;                  ///< over `estimated`, SI units
  Eigen::VectorXd stddev;                      ///< per candidate (0 when not estimated)
  double sigma_m = 0;                          ///< residual std per coordinate, m
  int n_observations = 0;                      ///< marker (or pose) observations used
  int n_residuals = 0;
  int iterations = 0;
  bool converged = false;
  std::string termination;
  double time_s = 0;
  double initial_rms_mm = 0, final_rms_mm = 0;  ///< calibration-set RMS marker residual
  /// Calibrated T_tracker_base (fit times the first-joint correction).
  Iso3 T_tracker_base(const CalibrationModel& model) const;
  std::string brief_report(const CalibrationModel& model) const;
};

/// Identifies the parameters. Unobserved markers (NaN) are skipped. Throws
/// InputError when the data cannot define the base (fewer than 3 usable
/// marker observations, all colinear) or options are invalid.
IdentificationResult identify(const CalibrationModel& model, const std::vector<Observation>& data,
                              const IdentifyOptions& options = {});

/// Rigid fit of the model (with `values`) to the observed markers.
bool fit_base(const CalibrationModel& model, const Eigen::VectorXd& values, const std::vector<Observation>& data,
              Iso3& T_tracker_base);

struct ErrorStats {
  int count = 0;
  double mean_mm = 0, rms_mm = 0, max_mm = 0;
};
struct Verification {
  ErrorStats overall;
  std::vector<ErrorStats> per_marker;
  std::vector<double> errors_mm;  ///< every observed marker's error, in data order
};
/// Distances between predicted and observed markers.
Verification verify(const CalibrationModel& model, const Iso3& T_tracker_base, const Eigen::VectorXd& values,
                    const std::vector<Observation>& data);

/// RMS marker-position error (m) predicted from the parameter covariance at
/// configurations `qs` (uncertainty of the calibrated model, noise excluded).
double predicted_rms_error(const CalibrationModel& model, const IdentificationResult& result,
                           const std::vector<Eigen::VectorXd>& qs);

}  // namespace metrobot::calib
