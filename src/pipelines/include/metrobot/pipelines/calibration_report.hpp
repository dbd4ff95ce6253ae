#pragma once
// The kinematic calibration's report sections, from the identification
// stage's summary: report.md and the HTML fragment that `calibrate identify`
// and the main job show, and the accuracy-versus-budget figure.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/pipelines/calibration_identify.hpp"

namespace metrobot::pipelines {

std::string calibration_markdown(const IdentifySummary& s);
/// HTML fragment (headings, tables, SVG figures) for a report body.
std::string calibration_html_section(const IdentifySummary& s);

/// Error versus number of configurations, random vs selected (mean and std over draws).
struct BudgetCurve {
  std::vector<double> budgets, selected_mm, random_mm, random_std_mm;
  std::string metric = "validation RMS error (mm)";
  /// Per budget: configurations, selected_rms_mm, random_rms_mm, random_std_mm.
  nlohmann::json to_json() const;
};
std::string budget_curve_svg(const BudgetCurve& c);

}  // namespace metrobot::pipelines
