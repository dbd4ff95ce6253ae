#pragma once
// report.html of `metrobot characterize`: the scanned mesh against the truth
// (simulation), the coverage per set-up with its picture, the errors over
// frequency of every reconstruction against the simulated truth beside the
// uncertainty band the software states, the angle-0-only reconstruction side
// by side with the turntable's, and what each stage cost.
#include <string>

#include "metrobot/pipelines/characterize.hpp"

namespace metrobot::pipelines {

std::string characterize_report_html(const CharacterizeSummary& summary, const std::string& coverage_svg);

}  // namespace metrobot::pipelines
