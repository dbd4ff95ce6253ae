#pragma once
// Deconvolution of a recorded sweep response (Farina 2000, see sweep.hpp):
// linear impulse response, harmonic distortion responses, transfer function.
//
// The recording r[n] must start when the sweep starts playing (sample 0 of
// the recording = sample 0 of the sweep; remove any known latency first).
// The full response is obtained by regularised spectral division
// (O. Kirkeby, P. A. Nelson, "Digital filter design for inversion problems in
// sound reproduction", J. Audio Eng. Soc. 47(7/8), 1999):
//
//   H[k] = R[k] conj(X[k]) / (|X[k]|^2 + eps(f_k)),
//   eps(f) = max|X|^2 (regularisation + (out_of_band - regularisation) s(f)),
//
// with s(f) = 0 in [f1, f2] rising as a raised cosine in log frequency to 1 at
// f1 / 2^band_margin_oct and f2 2^band_margin_oct, on an FFT of length
// N >= len(r) + len(x) (no circular wrap of the linear response). The
// result h[n] is circular: negative times (the harmonic responses, at
// -L ln k) sit at the end of the buffer.
//
// The linear response is h on [-ir_pre_s, ir_length_s): a half-Hann rise
// over the whole pre-window, flat, then a half-Hann fall over the last
// ir_fade_out_s. Long smooth edges matter: the band edges of the
// regularisation make h ring at frequencies below f1 for ~1/f1 on both sides
// of t = 0, and a short window would leak that ringing into the band.
// The k-th harmonic response (k = 2..harmonics) is h around -L ln k with the
// same shape, shortened so that it stays clear of its neighbours.
//
// Transfer function: H(f) = sum_n h_w[n] exp(-i 2 pi f (t_start + n / fs)),
// the DTFT of the windowed response evaluated exactly at f (no grid
// interpolation), with the time origin at the start of the sweep; so
// p(t) = Re{H e^{+i omega t}} per unit sweep amplitude and a propagation
// delay tau appears as exp(-i omega tau).
#include <string>
#include <vector>

#include "metrobot/signal/fft.hpp"
#include "metrobot/signal/sweep.hpp"

namespace metrobot::signal {

struct DeconvolutionOptions {
  double regularisation = 1e-8;  ///< in-band eps relative to max |X|^2
  double out_of_band = 1.0;      ///< eps relative to max |X|^2 far outside [f1, f2]
  double band_margin_oct = 1.0;  ///< width of the eps transition outside the band, octaves
  double ir_pre_s = 0.05;        ///< window before t = 0 (half-Hann rise over all of it), s
  double ir_length_s = 0.15;     ///< window after t = 0, s (at most the sweep duration)
  double ir_fade_out_s = 0.05;   ///< half-Hann fall at the end of the window, s
  int harmonics = 5;             ///< highest harmonic order separated (1..20; orders with k f1 >= f2 are skipped)

  /// InputError(file, 0, prefix + field, ...) naming the first bad field,
  /// including windows that do not fit between the harmonic responses of `sweep`.
  void validate(const SweepParams& sweep, const std::string& file = {}, const std::string& prefix = "") const;
};

/// A windowed impulse response. h[0] is at time start_s relative to the
/// response's own origin; that origin is at origin_s in the deconvolved
/// signal (0 for the linear response, -L ln k for the k-th harmonic).
struct ImpulseResponse {
  int order = 1;          ///< 1: linear, k: k-th harmonic
  std::vector<double> h;  ///< windowed samples
  double start_s = 0.0;
  double origin_s = 0.0;
  double sample_rate_hz = 0.0;
  /// DTFT at exactly f: sum h[n] exp(-i 2 pi f (start_s + n / fs)).
  cd response(double f_hz) const;
  /// Time of the largest |h| relative to the response's origin, s.
  double peak_time_s() const;
};

struct DeconvolutionResult {
  SignalStatus status = SignalStatus::Ok;
  int fft_size = 0;
  ImpulseResponse linear;
  std::vector<ImpulseResponse> harmonics;  ///< orders 2..harmonics
  std::vector<double> full;                ///< circular h, full[0] at t = 0
  /// Noise-only window of the deconvolution (same shape as the linear window,
  /// after it, where t + len(x) < len(r)); empty if the recording has no room
  /// for it. Used for a coherence-like quality figure.
  ImpulseResponse noise;
  /// gamma^2 = |H|^2 / (|H|^2 + N^2(f)), N^2 the noise window's power
  /// spectrum averaged over a third of an octave around f; NaN if no noise window.
  double coherence(double f_hz) const;
  /// The un-windowed estimate: DTFT of the whole circular h with times in
  /// [-N/2, N/2) / fs, i.e. what one gets without separating the harmonics.
  cd unwindowed_response(double f_hz) const;

  std::vector<double> noise_psd;  ///< |DTFT(noise window)|^2 on an FFT grid
  int noise_fft_size = 0;
};

/// The regularised inverse spectrum of one sweep for recordings of one
/// length, computed once and reused (a campaign's recordings usually share
/// their length). Never throws; status() says why it cannot be used.
class SweepDeconvolver {
 public:
  SweepDeconvolver(const SweepParams& sweep, const DeconvolutionOptions& options, size_t recording_length);
  SignalStatus status() const { return status_; }
  size_t recording_length() const { return nr_; }
  /// As deconvolve_sweep; InvalidParameter if the length differs from the constructor's.
  DeconvolutionResult deconvolve(const std::vector<double>& recording) const;

 private:
  SweepParams sweep_;
  DeconvolutionOptions opt_;
  size_t nr_ = 0, ns_ = 0;
  int n_ = 0;
  SignalStatus status_ = SignalStatus::Ok;
  std::vector<cd> inverse_;  ///< conj(X) / (|X|^2 + eps)
};

/// Deconvolves `recording` by the sweep of `sweep`. Never throws: status
/// TooShort if the recording is shorter than the sweep, EmptyInput,
/// NonFinite, InvalidParameter (options not valid for the sweep).
DeconvolutionResult deconvolve_sweep(const std::vector<double>& recording, const SweepParams& sweep,
                                     const DeconvolutionOptions& options = {});

}  // namespace metrobot::signal
