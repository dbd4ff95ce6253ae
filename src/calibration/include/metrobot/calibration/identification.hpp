#pragma once
// Levenberg-Marquardt identification of the minimal parameter set (Ceres),
// its covariance, and verification statistics.
#include <string>
#include <vector>

#include "metrobot/calibration/measurements.hpp"
#include "metrobot/calibration/model.hpp"
#include "metrobot/core/robust_loss.hpp"

namespace metrobot::calib {

struct IdentifyOptions {
  /// Per marker observation (core/robust_loss.hpp).
  RobustLoss robust_loss = RobustLoss::None;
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
  /// Condition number of the column-scaled identification Jacobian of the
  /// estimated parameters at the solution (infinite when rank-deficient).
  double condition = 0;
  /// Calibrated T_tracker_base (fit times the first-joint correction).
  Iso3 T_tracker_base(const CalibrationModel& model) const;
  std::string brief_report(const CalibrationModel& model) const;
};

/// Upper bound on the independent equations that marker measurements give
/// about the model's parameters. The data depend on the parameters only
/// through the pose of the rigid marker body in each configuration (6 dof)
/// and its shape (3M - 6 dof, shared by all configurations), so a
/// configuration with k seen markers adds at most min(3k, 6) equations and
/// the shape adds max(0, 3M - 6) once.
int max_independent_equations(const CalibrationModel& model, const std::vector<Observation>& data);

/// Fewest configurations (every marker seen) whose equations can reach the
/// model's minimal parameter count (the bound above): Panda + 7 markers 6,
/// UR10e + 7 markers 5. Necessary, not sufficient: useful calibrations take
/// several times more.
int min_configurations(const CalibrationModel& model);

/// Identifies the parameters. Unobserved markers (NaN) are skipped. Throws
/// InputError when the data cannot define the base (fewer than 3 usable
/// marker observations, all colinear), when they hold fewer independent
/// equations than the model has parameters (field "measurements": the data, the
/// message says how many configurations are needed at least), or options
/// are invalid.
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

/// Marker-distance error that isotropic Gaussian tracker noise alone gives,
/// sigma per axis (chi distribution with 3 degrees of freedom): mean
/// 2 sqrt(2/pi) sigma, RMS sqrt(3) sigma. The floor below which a validation
/// error measured against tracker data cannot go.
ErrorStats noise_floor(double sigma_m);

/// Model adequacy: does the fitted model explain the data down to the stated
/// tracker noise? With sigma the noise per coordinate, the weighted residual
/// sum chi2 = sum r^2 / sigma^2 over the n observed coordinates (raw
/// residuals, robust loss or not) follows a chi-square law with
/// dof = n - p (p estimated parameters) when the model describes the arm and
/// the noise statement is right. ratio = residual RMS / expected RMS, with
/// expected RMS = sigma sqrt(dof / n), so ratio^2 = chi2 / dof (the reduced
/// chi-square). The model is inadequate when the test rejects at `alpha`
/// (upper tail p-value below it) AND the ratio exceeds `min_ratio`: with
/// thousands of degrees of freedom the test alone would reject a noise
/// statement 5 % off, which changes no figure that matters. Then the
/// first-order covariance (which assumes the model right) understates the
/// error; see pipelines/calibration_identify.hpp for how it is scaled.
struct AdequacyOptions {
  double alpha = 1e-3;     ///< significance of the chi-square test
  double min_ratio = 1.1;  ///< smallest residual / expected RMS ratio called inadequate
};
struct Adequacy {
  bool tested = false;         ///< false without a stated noise (nothing to test against)
  double sigma_mm = 0;         ///< stated noise per coordinate
  double residual_rms_mm = 0;  ///< calibration residual RMS per coordinate
  double expected_rms_mm = 0;  ///< sigma sqrt(dof / n)
  double ratio = 1;            ///< residual_rms / expected_rms
  double chi2 = 0;             ///< sum r^2 / sigma^2
  int dof = 0;                 ///< n - p
  double p_value = 1;          ///< P(chi2_dof >= chi2)
  bool adequate = true;
  /// The other tail: the residual far below the stated noise (P(chi2_dof <=
  /// chi2) < alpha and ratio < 1 / min_ratio). The stated noise is then too
  /// large, and so is every uncertainty drawn from it.
  bool noise_overstated = false;
  AdequacyOptions options;
};
/// The test above for `result` and the stated noise `noise_m` per axis (0:
/// unknown, not tested).
Adequacy assess_adequacy(const IdentificationResult& result, double noise_m, const AdequacyOptions& options = {});

/// "= 0.58", "= 3.1e-07" or "< 1e-300" (a p-value that underflows).
std::string format_p_value(double p);

/// Multiplies the covariance by `variance_factor` (and the standard
/// deviations by its square root).
void scale_uncertainty(IdentificationResult& result, double variance_factor);

/// When a calibration must not be trusted (documented in README.md, "Exit
/// statuses"; each issue becomes one plain sentence in calibration.json's
/// `reliability_issues`):
///  - the data cannot identify every parameter (some held at nominal);
///  - the condition number of the column-scaled identification Jacobian
///    exceeds `max_condition`: noise is then amplified so much along the
///    weakest parameter combination that the first-order covariance (and
///    the predicted error drawn from it) no longer describes the result;
///  - with an adequacy test (`adequacy.tested`): the model is inadequate
///    (assess_adequacy); without one, with a stated tracker noise: the fitted
///    residual sigma exceeds `max_sigma_ratio` times it (the model does not
///    fit the data);
///  - with validation data: the calibrated model is worse than the nominal
///    one; its RMS error exceeds `max_validation_ratio` times what the noise
///    floor and the covariance together predict (hypot of the two); or the
///    error predicted from the covariance alone is at least the nominal
///    model's error (the calibration cannot be told from no calibration).
/// Well-spread configurations give conditions of 7-30 (Panda, UR10e, 10-100
/// configurations); configurations that cannot see some parameter give 1e7
/// and more (a scan sampler's half-sphere: 1.9e7). 1e4 sits between.
struct ReliabilityOptions {
  double max_condition = 1e4;
  double max_sigma_ratio = 3.0;
  double max_validation_ratio = 2.0;
  double noise_m = 0;  ///< stated tracker noise per axis, m (0: unknown)
  Adequacy adequacy;   ///< assess_adequacy() of the result (untested: the max_sigma_ratio check instead)
};
struct Reliability {
  bool reliable = true;
  std::vector<std::string> issues;
};
/// `before`/`after`: validation errors vs measurements of the nominal and the
/// calibrated model (null without validation data); `predicted_rms_m`: from
/// predicted_rms_error() at the validation configurations.
Reliability assess_reliability(const CalibrationModel& model, const IdentificationResult& result,
                               const Verification* before, const Verification* after, double predicted_rms_m,
                               const ReliabilityOptions& options = {});

/// RMS marker-position error (m) predicted from the parameter covariance at
/// configurations `qs` (uncertainty of the calibrated model, noise excluded).
double predicted_rms_error(const CalibrationModel& model, const IdentificationResult& result,
                           const std::vector<Eigen::VectorXd>& qs);

}  // namespace metrobot::calib
