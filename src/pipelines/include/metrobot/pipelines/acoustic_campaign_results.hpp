#pragma once
// The acoustic campaign's summary from its stages' results
// (acoustic_campaign.hpp): the set-up, the fit and score per frequency, what
// the fits say is wrong, and the predictions as measurement rows.
// Units m, Hz, Pa; p(t) = Re{P e^{+i w t}}.
#include <string>
#include <vector>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/pipelines/acoustic_campaign.hpp"
#include "metrobot/pipelines/acoustic_summaries.hpp"

namespace metrobot::pipelines {

/// What the fits say is wrong, one line per issue (also logged as warnings):
/// targets inside the region where the method is not valid (the field there
/// is not the radiated field) and each fit's own reliability issues.
/// `method` is the method as the user named it; `circle_radius_name` the
/// setting that moves the targets out (e.g. a flag), both for the message.
std::vector<std::string> fit_reliability_issues(const std::vector<FrequencyFit>& fits, size_t targets,
                                                const std::string& method, const std::string& circle_radius_name);

/// Sets `finished`, the points, method, regularisation, source radius and
/// centre of `setup`, one `frequencies` entry per fit (with its score) and
/// the fits' reliability issues (fit_reliability_issues). The campaign's
/// counts, circle radius and device are the caller's.
void add_fit_results(AcousticCampaignSummary& summary, const AcousticSetup& setup,
                     const std::vector<FrequencyFit>& fits, const std::vector<FrequencyScore>& scores,
                     const std::string& method, const std::string& circle_radius_name);

/// The predictions on the circle as rows (frequency-major: every target at
/// the first frequency, then the next).
std::vector<acoustics::PressureSample> prediction_rows(const AcousticSetup& setup,
                                                       const std::vector<FrequencyFit>& fits);

}  // namespace metrobot::pipelines
