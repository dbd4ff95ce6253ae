#pragma once
// Simulated microphone carried by the robot.
//
// Positioning noise: the microphone stands at x + delta with delta ~ N(0,
// sigma_position^2 I3), one draw per measurement point (shared by all
// frequencies measured there); the file records the commanded x.
// Measurement noise, relative to |P|, one draw per point and frequency:
//  - unbiased (default): P + sigma |P| (n1 + i n2)/sqrt(2), n1, n2 ~ N(0,1):
//    complex circular Gaussian, E[noisy] = P, E|noisy - P|^2 = sigma^2 |P|^2;
//  - biased (the seed's model, for comparison): P (1 + e_a) e^{i e_phi},
//    e_a ~ N(0, sigma^2), e_phi ~ N(0, sigma_phi^2) with sigma_phi = sigma
//    unless set; E[noisy] = P e^{-sigma_phi^2 / 2}: amplitudes shrink on average.
#include <cmath>
#include <vector>

#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/geometry.hpp"

namespace metrobot::acoustics {

struct MicrophoneOptions {
  double sigma_position_m = 0.0;         ///< per-axis standard deviation of the microphone position, m
  double sigma_measure = 0.0;            ///< relative standard deviation of the pressure (0.05 = 5 %)
  bool biased = false;                   ///< use the seed's amplitude/phase model instead of the circular one
  double biased_phase_sigma_rad = -1.0;  ///< phase sigma of the biased model; < 0: equal to sigma_measure
  void validate() const;  ///< InputError naming sigma_position_m / sigma_measure / biased_phase_sigma_rad
  double phase_sigma() const { return biased_phase_sigma_rad >= 0 ? biased_phase_sigma_rad : sigma_measure; }
  /// E[noisy P] / P for the chosen model (1 for the unbiased one).
  double mean_factor() const { return biased ? std::exp(-0.5 * phase_sigma() * phase_sigma()) : 1.0; }
};

/// One measured pressure from the true one.
cd add_measurement_noise(cd p_true, const MicrophoneOptions& options, Rng& rng);
/// Actual microphone positions for commanded ones (one draw per point).
std::vector<Vec3> perturb_positions(const std::vector<Vec3>& commanded_m, double sigma_m, Rng& rng);

}  // namespace metrobot::acoustics
