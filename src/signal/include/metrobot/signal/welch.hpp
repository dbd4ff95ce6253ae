#pragma once
// Welch H1 transfer-function estimate against a reference channel
// (J. S. Bendat, A. G. Piersol, "Random Data", 4th ed., Wiley 2010, ch. 9;
// P. D. Welch, IEEE Trans. Audio Electroacoust. 15(2), 1967):
//
//   S_xy(f) = sum_m conj(X_m(f)) Y_m(f),  S_xx = sum_m |X_m|^2,  S_yy = sum_m |Y_m|^2,
//   H1 = S_xy / S_xx,   gamma^2 = |S_xy|^2 / (S_xx S_yy),
//
// X_m, Y_m the FFTs of Hann-windowed segments of the reference x (e.g. the
// loop-back of the signal sent to the loudspeaker) and the response y.
//
// A bulk delay between x and y biases H1 low (the segments see less of the
// correlated signal). With align_delay, the integer lag d of the largest
// |cross-correlation| (0 <= d <= max_delay_s fs) is removed before
// averaging and restored exactly afterwards: H(f) = H1_aligned(f) e^{-i 2 pi f d / fs}.
//
// H1 lives on the segment's FFT grid (spacing fs / N). H(f) at any f is the
// 4-point Lagrange interpolation of H1_aligned between bins (its phase
// varies slowly once the bulk delay is removed: with a residual group delay
// tau_g the relative error is ~0.02 (2 pi tau_g fs / N)^4), times the
// restored delay. A local rule, because bins where the excitation has no
// energy (outside a sweep's band) hold meaningless ratios that a global
// (band-limited) interpolation would spread over the whole band. The
// coherence is linearly interpolated between bins. Convention: X(f) = sum x[n] e^{-i 2 pi f n/fs},
// p(t) = Re{P e^{+i omega t}} (see fft.hpp).
#include <string>
#include <vector>

#include "metrobot/signal/fft.hpp"

namespace metrobot::signal {

struct WelchOptions {
  int segment_length = 16384;  ///< samples per segment (even, >= 16)
  /// fraction of a segment shared with the next (0 <= overlap < 1). 0.75
  /// makes the sum of squared Hann windows constant, which removes the
  /// first-order bias of H1 for a swept excitation (the response lags the
  /// reference by its group delay inside a segment).
  double overlap = 0.75;
  bool align_delay = true;   ///< remove the bulk delay before averaging (see above)
  double max_delay_s = 0.1;  ///< largest delay searched by align_delay, s

  /// InputError(file, 0, prefix + field, ...) naming the first bad field.
  void validate(const std::string& file = {}, const std::string& prefix = "") const;
};

struct WelchResult {
  SignalStatus status = SignalStatus::Ok;
  double sample_rate_hz = 0.0;
  int segment_length = 0;
  int segments = 0;
  int delay_samples = 0;  ///< removed bulk delay d
  std::vector<cd> h1;     ///< H1 of the aligned signals per bin k (f = k fs / N)
  std::vector<double> coherence_bins;
  std::vector<double> impulse;  ///< inverse FFT of h1 (circular, aligned): an impulse-response estimate
  /// H(f) with the delay restored (interpolated between bins, see above).
  cd response(double f_hz) const;
  /// gamma^2(f), linear interpolation between bins.
  double coherence(double f_hz) const;
};

/// Never throws: EmptyInput, NonFinite, TooShort (fewer samples than one
/// segment after alignment), InvalidParameter. x and y may differ in length
/// (the common part is used).
WelchResult welch_h1(const std::vector<double>& x, const std::vector<double>& y, double sample_rate_hz,
                     const WelchOptions& options = {});

}  // namespace metrobot::signal
