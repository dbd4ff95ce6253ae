#pragma once
// Kinematic identification as a stage: measurements in, a typed summary out
// (the estimated parameters, the validation figures against measurements and,
// in simulation, against the noise-free truth, and the reliability verdict).
// The summary is what `calibrate identify` writes as calibration.json
// (to_json()), prints (brief_report()) and reports (calibration_report.hpp).
// Reading the files and writing the outputs stays with the caller.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/calibration/compliance_check.hpp"
#include "metrobot/calibration/identification.hpp"
#include "metrobot/calibration/model.hpp"
#include "metrobot/calibration/selection.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace metrobot::pipelines {

/// What the identification stage takes besides the robot.
struct IdentifyInputs {
  std::vector<calib::Observation> data;              ///< calibration measurements
  std::vector<calib::Observation> validation;        ///< fresh configurations (may be empty)
  std::vector<calib::Observation> validation_truth;  ///< empty, or noise-free `validation` (simulation only)
  calib::IdentifyOptions identify;
  calib::ModelOptions model;
  /// Stated tracker noise per axis, m (0 = unknown: the noise floor then
  /// comes from the fitted residual) and how the caller names it.
  double noise_m = 0;
  std::string noise_source = "stated tracker noise";
  calib::AdequacyOptions adequacy;
  /// The chain's masses as the user's URDF and markers YAML state them
  /// (calib::chain_masses); empty: the compliance check is skipped, for
  /// `masses_note`'s reason.
  std::vector<ChainMass> masses;
  std::string masses_note;
};

/// The input files as calibration.json's "options" echo them.
struct IdentifyFiles {
  std::string robot, markers, measurements, validation, validation_truth;
};

struct IdentifySummary {
  // Set by the caller (who read the files):
  std::string metrobot;    ///< version
  std::string robot_path;  ///< absolute URDF path
  std::string robot_name, tool_link;
  IdentifyFiles files;
  unsigned long seed = 1;
  // Set by identify_calibration():
  std::vector<std::string> joints;
  calib::CalibrationModel model;
  calib::IdentificationResult result;
  calib::IdentifyOptions identify;
  double parallel_tolerance = 0;
  int n_configurations = 0;
  int n_validation = 0;
  int max_independent_equations = 0;
  bool has_validation = false;
  calib::Verification before, after;  ///< validation vs measurements
  bool has_truth = false;
  calib::Verification truth_before, truth_after;  ///< validation vs noise-free truth (simulation)
  /// The calibrated model's own error at the validation configurations,
  /// RMS mm, as the identification predicts it (noise excluded). Adequate
  /// model: from the covariance of the stated noise (`predicted_rms_unscaled_mm`).
  /// Inadequate: the covariance scaled by ratio^2 plus the residual's excess
  /// over the noise, sqrt(ratio^2 u^2 + (ratio^2 - 1) f^2) with u the unscaled
  /// figure and f the noise floor (sqrt(3) sigma): the validation error vs
  /// measurements, hypot(f, u), scaled by the ratio, less the noise floor.
  double predicted_rms_mm = 0;
  double predicted_rms_unscaled_mm = 0;
  /// The chi-square test of the residual against the stated noise; when it
  /// fails, result.covariance / stddev are scaled by ratio^2 / ratio (with a
  /// stated noise they are otherwise those of the stated noise, not of the
  /// fitted residual).
  calib::Adequacy adequacy;
  /// Whether joint compliance explains what the rigid fit leaves
  /// (calib::check_compliance; with a stated noise and the masses).
  calib::ComplianceCheck compliance_check;
  std::string compliance_note;  ///< why it was not tested, when it was not
  double noise_m = 0;           ///< as stated (0: unknown)
  double noise_sigma_mm = 0;    ///< tracker noise per axis behind the noise floor
  std::string noise_source;     ///< IdentifyInputs::noise_source or "fitted residual sigma"
  double max_condition = 0;     ///< calib::ReliabilityOptions used
  calib::Reliability reliability;

  bool reliable() const { return reliability.reliable; }
  /// The noise floor of errors against tracker data (calib::noise_floor).
  calib::ErrorStats noise_floor() const;
  /// The calibrated model's own error, RMS mm: sqrt(after^2 - floor^2).
  double model_error_rms_mm() const;
  /// calibration.json.
  nlohmann::json to_json() const;
  /// What `calibrate identify` prints (without the "wrote" line).
  std::string brief_report() const;
};

/// Builds the minimal model of `chain` with `markers`, identifies, verifies
/// on the validation data and assesses the reliability. InputError (from
/// calib::identify) when the data cannot identify the parameters.
IdentifySummary identify_calibration(const KinematicChain& chain, const std::vector<Vec3>& markers,
                                     const IdentifyInputs& in);

/// {O1..O5, condition, configurations}.
nlohmann::json identifiability_json(const calib::Identifiability& i);
/// calibration.json's `adequacy` block ({adequate: null, note} when untested).
nlohmann::json adequacy_json(const calib::Adequacy& a);
/// The terminal's adequacy line(s).
std::string adequacy_line(const calib::Adequacy& a);
/// calibration.json's `compliance_check` block.
nlohmann::json compliance_check_json(const calib::ComplianceCheck& c, const std::string& note);
/// One sentence on what the compliance check found ("" when untested and no note).
std::string compliance_sentence(const calib::ComplianceCheck& c, const std::string& note);
/// {mean_mm, rms_mm, max_mm, count, per_marker: [...]}.
nlohmann::json verification_json(const calib::Verification& v);

}  // namespace metrobot::pipelines
