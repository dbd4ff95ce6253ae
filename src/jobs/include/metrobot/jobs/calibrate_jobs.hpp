#pragma once
// `metrobot calibrate ...` commands as library functions.
#include <string>
#include <vector>

#include "metrobot/calibration/sampling.hpp"
#include "metrobot/pipelines/calibration_compensate.hpp"
#include "metrobot/pipelines/calibration_identify.hpp"
#include "metrobot/pipelines/calibration_select.hpp"
#include "metrobot/pipelines/calibration_simulate.hpp"

namespace metrobot::jobs {

struct SelectJob {
  std::string robot, tool_link, markers, output;  ///< output: CSV q1..qN
  int candidates = 500;
  int select = 98;
  unsigned long seed = 1;
  calib::SamplingOptions sampling;
  calib::SelectionOptions selection;
};
/// Samples the pool, selects, writes the CSV; returns a summary (indices of
/// the selected set, the pool and a random subset of the same size).
/// Refuses (InputError "--select", nothing written) fewer configurations than
/// the parameters need (calib::min_configurations) or a selection that leaves
/// a parameter unidentified (infinite condition). A selection whose condition
/// exceeds calib::ReliabilityOptions::max_condition is written with
/// "reliable": false and its reasons in "reliability_issues".
pipelines::SelectSummary run_select(const SelectJob& job);

struct SimulateJob {
  std::string robot, tool_link, markers, output;  ///< output: directory
  int configs = 0;                                ///< random reachable configurations, or
  std::string configs_file;                       ///< configurations to measure (CSV q1..qN)
  int validation_configs = 50;
  unsigned long seed = 1;
  calib::SimulationOptions simulation;
  calib::SamplingOptions sampling;
  /// A compliant true arm (--compliance; implied by --joint-stiffness): the
  /// joints deflect under the links' weight (URDF <inertial>) and the tool
  /// load of the markers YAML (`mass_kg`, `com`). Off: a rigid arm.
  bool compliance = false;
  std::vector<double> joint_stiffness_Nm_per_rad;  ///< empty: calib::default_joint_stiffness
};
/// Writes calibration.csv, validation.csv, their noise-free *_truth.csv and
/// truth.json (with the compliance when on). InputError (nothing written) on
/// a wrong-length, negative or NaN stiffness list, a link without <inertial>
/// or a bad tool load.
pipelines::SimulateSummary run_simulate(const SimulateJob& job);

struct IdentifyJob {
  std::string robot, tool_link, markers, measurements, validation, validation_truth, output;
  unsigned long seed = 1;
  /// Stated tracker noise per axis, m (--tracker-noise, or --noise-mm in mm);
  /// 0 = unknown. Enables the model adequacy test (chi-square of the
  /// residual against it) and sets the validation noise floor (otherwise
  /// taken from the fitted residual).
  double noise_m = 0.2e-3;
  calib::IdentifyOptions identify;
  calib::ModelOptions model;
};
/// Identifies and writes calibrated.urdf, calibration.json, report.md, report.html.
/// Data with fewer independent equations than parameters are refused
/// (InputError, nothing written). calibration.json carries "reliable" and
/// "reliability_issues" (calib::assess_reliability); the caller decides the
/// exit status (exit_code::kUnreliable when not reliable).
/// `html_section`, if given, receives the report body (for larger reports).
pipelines::IdentifySummary run_identify(const IdentifyJob& job, std::string* html_section = nullptr);

struct CompensateJob {
  std::string calibration_dir, targets, output;
  unsigned long seed = 1;
  double max_joint_change_rad = 0.1;  ///< --max-joint-change (see calib::CompensationOptions)
};
/// Joint commands for target poses (x,y,z,qx,qy,qz,qw in the calibrated base
/// frame, optionally with q1..qN seeds) or for nominal commands (q1..qN: the
/// pose the nominal model gives them is the target). Commands stay on the
/// seed's IK branch; refused targets get ok = 0, NaN joints and a reason in
/// the JSON beside the output ("failed").
pipelines::CompensateSummary run_compensate(const CompensateJob& job);

}  // namespace metrobot::jobs
