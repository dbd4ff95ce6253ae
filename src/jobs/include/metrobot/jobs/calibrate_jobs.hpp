#pragma once
// `metrobot calibrate ...` commands as library functions.
#include <string>

#include <nlohmann/json.hpp>

#include "metrobot/calibration/identification.hpp"
#include "metrobot/calibration/sampling.hpp"
#include "metrobot/calibration/selection.hpp"
#include "metrobot/calibration/simulation.hpp"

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
nlohmann::json run_select(const SelectJob& job);

struct SimulateJob {
  std::string robot, tool_link, markers, output;  ///< output: directory
  int configs = 0;                                 ///< random reachable configurations, or
  std::string configs_file;                        ///< configurations to measure (CSV q1..qN)
  int validation_configs = 50;
  unsigned long seed = 1;
  calib::SimulationOptions simulation;
  calib::SamplingOptions sampling;
};
/// Writes calibration.csv, validation.csv, their noise-free *_truth.csv and truth.json.
nlohmann::json run_simulate(const SimulateJob& job);

struct IdentifyJob {
  std::string robot, tool_link, markers, measurements, validation, validation_truth, output;
  unsigned long seed = 1;
  calib::IdentifyOptions identify;
  calib::ModelOptions model;
};
/// Identifies and writes calibrated.urdf, calibration.json, report.md, report.html.
/// `html_section`, if given, receives the report body (for larger reports).
nlohmann::json run_identify(const IdentifyJob& job, std::string* html_section = nullptr);

struct CompensateJob {
  std::string calibration_dir, targets, output;
  unsigned long seed = 1;
};
/// Joint commands for target poses (x,y,z,qx,qy,qz,qw in the calibrated base
/// frame, optionally with q1..qN seeds) or for nominal commands (q1..qN: the
/// pose the nominal model gives them is the target).
nlohmann::json run_compensate(const CompensateJob& job);

}  // namespace metrobot::jobs
