#pragma once
// The acoustic campaign's report section, built from the stages' results
// (acoustic_campaign.hpp): the pictures acousticians look at (amplitude and
// phase on the measurement mesh, predicted vs reference over the circle, the
// error over frequency, a far-field directivity balloon) and a table per
// frequency. Headings level 3 and below, so that it embeds in the main report.
#include <string>
#include <vector>

#include "metrobot/acoustics/microphone.hpp"
#include "metrobot/pipelines/acoustic_campaign.hpp"

namespace metrobot::pipelines {

/// What the text says about the campaign that measured.
struct AcousticCampaignFacts {
  size_t measured = 0, skipped = 0, failed = 0;
  double campaign_time_s = 0;
  bool geodesic_sphere = true;  ///< the mesh is the trajectory's sphere (else a mesh file)
  std::string source;           ///< the device's source spec
  acoustics::MicrophoneOptions microphone;
  double circle_radius_m = 0.5;
};

/// The section body (HTML, no page around it). `samples` are the measured
/// rows; `fits` and `scores` one per frequency, ascending; the pictures are
/// at the middle frequency.
std::string acoustic_campaign_section(const acoustics::TriMesh& mesh, acoustics::ElementKind elements,
                                      const AcousticSetup& setup, const std::vector<acoustics::PressureSample>& samples,
                                      const std::vector<FrequencyFit>& fits, const std::vector<FrequencyScore>& scores,
                                      const AcousticCampaignFacts& facts);

/// The stand-alone page: a warning naming every reliability issue, then the section.
std::string acoustic_campaign_page(const std::string& section, const std::vector<std::string>& reliability_issues);

}  // namespace metrobot::pipelines
