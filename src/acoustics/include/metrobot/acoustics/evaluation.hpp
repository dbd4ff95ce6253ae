#pragma once
// Simulated measurements at given points and the error of a prediction
// against reference pressures. Units m, Hz, Pa; p(t) = Re{P e^{+i w t}}
// (sources.hpp).
#include <vector>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/microphone.hpp"
#include "metrobot/acoustics/sources.hpp"

namespace metrobot::acoustics {

/// The simulated microphone at every point and frequency: rows point-major
/// (every frequency of a point, then the next), positions as commanded,
/// pressure at the position perturbed by options.sigma_position_m with the
/// measurement noise of `options` (one Rng seeded `seed`, positions drawn first).
struct SimulatedMeasurements {
  std::vector<PressureSample> samples;
  /// A perturbed point on or inside a source (within 1e-9 m): the first
  /// such point and source (no samples then); -1 when none.
  long point_inside = -1, source_inside = -1;
  Vec3 position_inside_m = Vec3::Zero();
};
SimulatedMeasurements simulate_measurements(const std::vector<Vec3>& commanded_m, const std::vector<Source>& sources,
                                            const std::vector<double>& frequencies_hz, const MicrophoneOptions& options,
                                            const Medium& medium, unsigned long seed);

/// Error of predicted rows against reference rows. Every reference row is
/// matched to a predicted row at the same frequency (relative 1e-9) and
/// position (within tolerance_m). Per frequency (ascending): relative L2
/// error sqrt(sum |p - q|^2 / sum |q|^2), max |p - q| (Pa) and
/// max |p - q| / max |q|; overall relative L2 over every row.
struct FrequencyError {
  double frequency_hz = 0;
  size_t points = 0;
  double relative_l2_error = 0, max_error_pa = 0, max_error_relative = 0;
};
struct PredictionError {
  std::vector<FrequencyError> frequencies;
  double relative_l2_error = 0;
  long unmatched_reference = -1;  ///< index of the first reference row without a match (nothing else filled)
};
PredictionError evaluate_prediction(const std::vector<PressureSample>& predicted,
                                    const std::vector<PressureSample>& reference, double tolerance_m);

}  // namespace metrobot::acoustics
