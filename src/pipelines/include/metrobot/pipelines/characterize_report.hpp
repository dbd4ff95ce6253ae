#pragma once
// report.html of `metrobot characterize`: the scanned mesh against the truth
// (simulation), the coverage per set-up with its picture, the errors over
// frequency of every reconstruction against the simulated truth beside the
// uncertainty band the software states (a chart), the surface velocity on
// the scanned mesh and the far field's directivity per frequency, the
// angle-0-only reconstruction side by side with the turntable's, and what
// each stage cost.
#include <string>
#include <vector>

#include "metrobot/pipelines/characterize.hpp"
#include "metrobot/pipelines/characterize_acoustics.hpp"

namespace metrobot::pipelines {

/// The pictures of the acoustic result (SVG, with captions): per frequency
/// the outward normal velocity's magnitude on the reconstructed surface (two
/// opposite views) and the far field's directivity balloon (|p| on the
/// far-field sphere), and the errors and bands over frequency.
std::vector<CharacterizeFigure> characterize_acoustic_figures(const CharacterizeAcousticsResult& result,
                                                              const CharacterizeSummary& summary);

/// The page; `summary.figures` are shown in their sections.
std::string characterize_report_html(const CharacterizeSummary& summary);

/// The figures' table and pictures as a section body for another report
/// (the main job's), with a link to the full report.
std::string characterize_section_html(const CharacterizeSummary& summary, const std::string& report_link);

}  // namespace metrobot::pipelines
