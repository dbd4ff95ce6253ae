#include "metrobot/pipelines/acoustic_campaign_results.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

namespace metrobot::pipelines {

std::vector<std::string> fit_reliability_issues(const std::vector<FrequencyFit>& fits, size_t targets,
                                                const std::string& method, const std::string& circle_radius_name) {
  std::vector<std::string> out;
  for (const auto& ff : fits) {
    if (ff.invalid_targets > 0) {
      const std::string why = fmt::format(
          "{:g} Hz: {} of {} prediction points lie within {:.3f} m of the centre, inside the region where the {} is "
          "not valid (the field there is not the radiated field); use a larger {}",
          ff.frequency_hz, ff.invalid_targets, targets, ff.fit.validity_radius_m, method, circle_radius_name);
      spdlog::warn("acoustic campaign: {}", why);
      out.push_back(why);
    }
    for (const auto& why : ff.fit.reliability_issues) {
      spdlog::warn("acoustic campaign: {:g} Hz: {}", ff.frequency_hz, why);
      out.push_back(fmt::format("{:g} Hz: {}", ff.frequency_hz, why));
    }
  }
  return out;
}

void add_fit_results(AcousticCampaignSummary& s, const AcousticSetup& setup, const std::vector<FrequencyFit>& fits,
                     const std::vector<FrequencyScore>& scores, const std::string& method,
                     const std::string& circle_radius_name) {
  s.finished = true;
  s.points = setup.points.size();
  s.method = acoustics::to_string(setup.reconstruction.method);
  s.regularisation = acoustics::to_string(setup.reconstruction.regularisation);
  s.source_radius_m = setup.reconstruction.source_radius_m;
  s.center_m = setup.center_m;
  s.reliability_issues = fit_reliability_issues(fits, setup.circle_m.size(), method, circle_radius_name);
  for (size_t k = 0; k < fits.size(); ++k) {
    const acoustics::RegularisationReport& reg = fits[k].fit.regularisation;
    s.frequencies.push_back({fits[k].frequency_hz, fits[k].points, scores[k].relative_l2_error, reg.lambda,
                             reg.condition, reg.residual_rel, fits[k].fit.order});
  }
}

std::vector<acoustics::PressureSample> prediction_rows(const AcousticSetup& setup,
                                                       const std::vector<FrequencyFit>& fits) {
  std::vector<acoustics::PressureSample> rows;
  for (const auto& f : fits)
    for (size_t i = 0; i < setup.circle_m.size(); ++i)
      rows.push_back({setup.circle_m[i], f.frequency_hz, f.predicted[i]});
  return rows;
}

}  // namespace metrobot::pipelines
