#pragma once
#include <string>
#include <vector>

#include "metrobot/calibration/identification.hpp"
#include "metrobot/calibration/selection.hpp"

namespace metrobot::jobs {

/// Everything a calibration report shows.
struct CalibrationSummary {
  std::string robot_name, tool_link;
  const calib::CalibrationModel* model = nullptr;
  const calib::IdentificationResult* result = nullptr;
  int n_configurations = 0;
  bool has_validation = false;
  calib::Verification before, after;       ///< validation vs measurements
  bool has_truth = false;
  calib::Verification truth_before, truth_after;  ///< validation vs noise-free truth (simulation)
  double predicted_rms_mm = 0;
  double noise_sigma_mm = 0;     ///< tracker noise per axis behind the noise floor
  std::string noise_source;      ///< "--noise-mm" or "fitted residual sigma"
  bool reliable = true;
  std::vector<std::string> reliability_issues;
  unsigned long seed = 0;
};

std::string calibration_markdown(const CalibrationSummary& s);
/// HTML fragment (headings, tables, SVG figures) for a report body.
std::string calibration_html_section(const CalibrationSummary& s);

/// Error versus number of configurations, random vs selected (mean and std over draws).
struct BudgetCurve {
  std::vector<double> budgets, selected_mm, random_mm, random_std_mm;
  std::string metric = "validation RMS error (mm)";
};
std::string budget_curve_svg(const BudgetCurve& c);

}  // namespace metrobot::jobs
