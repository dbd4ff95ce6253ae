#pragma once
// The noise study of the main job: an off-centre monopole + point dipole
// measured on P1 geodesic spheres of growing point count, with 5 % noise,
// unbiased (complex circular) and the seed's biased model P (1 + e_a) e^{i e_phi}
// (phase sigma 2 pi sigma, as its script draws it), reconstructed by the
// spherical-wave expansion in plain least squares and scored on a circle.
// With unbiased noise the error falls as the number of points grows; the
// biased model shrinks amplitudes by exp(-sigma_phi^2 / 2) whatever the number
// of points. Units m, Hz, Pa; p(t) = Re{P e^{+i w t}}.
#include <string>
#include <vector>

namespace metrobot::pipelines {

struct NoiseStudyOptions {
  double diameter_m = 0.5;
  std::vector<double> edges_m = {0.1, 0.07, 0.05, 0.035};  ///< mesh resolutions (number of points grows)
  double sigma = 0.05;                                     ///< relative noise
  int trials = 10;                                         ///< noise draws per mesh
  double frequency_hz = 1000;
  unsigned long seed = 7;
};
struct NoiseStudyResult {
  std::vector<int> points;
  std::vector<double> error_unbiased, error_biased;  ///< mean relative L2 error on the r = 0.5 m circle
  std::vector<double> gain_unbiased,
      gain_biased;                  ///< mean Re(sum p conj(q)) / sum |q|^2: amplitude scale of the prediction
  double expected_biased_gain = 1;  ///< exp(-sigma_phi^2 / 2)
  std::string html;                 ///< noise_study_section()
};
/// The figures, then `html` = noise_study_section(result, options).
NoiseStudyResult run_noise_study(const NoiseStudyOptions& options);
/// The report section (headings level 3 and below): error and gain against the number of points.
std::string noise_study_section(const NoiseStudyResult& result, const NoiseStudyOptions& options);

}  // namespace metrobot::pipelines
