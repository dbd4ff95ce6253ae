#pragma once
// Exponential (logarithmic) sine sweep and its inverse filter.
//
//   x(t) = A w(t) sin(2 pi f1 L (exp(t / L) - 1)),  0 <= t < T,  L = T / ln(f2 / f1)
//
// (A. Farina, "Simultaneous measurement of impulse response and distortion
// with a swept-sine technique", 108th AES Convention, 2000). The instantaneous
// frequency is f1 exp(t / L). The k-th harmonic of the sweep is the sweep
// itself advanced by L ln k, so after deconvolution the k-th harmonic impulse
// response appears L ln k before the linear one.
//
// With `synchronized` (default) L is rounded so that f1 L is an integer
// (A. Novak, L. Simon, F. Kadlec, P. Lotton, "Nonlinear system identification
// using exponential swept-sine signal", IEEE Trans. Instrum. Meas. 59(8), 2010):
// then sin(k phi(t)) = sin(phi(t + L ln k)) exactly and the separated
// harmonic responses keep their phase. T becomes L ln(f2 / f1).
// w(t) is a half-Hann fade-in and fade-out; A is in full scale (FS).
#include <string>
#include <vector>

namespace metrobot::signal {

struct SweepParams {
  double f1_hz = 20.0;              ///< start frequency, Hz (> 0)
  double f2_hz = 20000.0;           ///< end frequency, Hz (f1 < f2 < fs / 2)
  double duration_s = 3.0;          ///< requested duration T, s (see synchronized)
  double sample_rate_hz = 48000.0;  ///< fs, Hz
  double fade_in_s = 0.05;          ///< half-Hann fade-in, s
  double fade_out_s = 0.01;         ///< half-Hann fade-out, s
  double amplitude = 0.5;           ///< peak amplitude A, full scale (0 < A <= 1)
  bool synchronized = true;         ///< round L so that f1 L is an integer (Novak 2010)

  /// InputError(file, 0, prefix + field, ...) naming the first bad field.
  void validate(const std::string& file = {}, const std::string& prefix = "sweep.") const;
  /// Sweep rate L, s.
  double rate_s() const;
  /// Actual duration L ln(f2 / f1), s.
  double actual_duration_s() const;
  /// Number of samples, round(actual_duration * fs).
  int samples() const;
  /// Advance of the k-th harmonic response, L ln k, s.
  double harmonic_advance_s(int k) const;
};

/// The sweep's keys in a config archive (core/config_archive.hpp), inside
/// the caller's section: f1, f2, duration, fade_in, fade_out, amplitude,
/// synchronized (the sample rate is the caller's).
template <class A>
void sweep_keys(A& a, SweepParams& s) {
  a("f1", s.f1_hz, "start frequency, Hz");
  a("f2", s.f2_hz, "end frequency, Hz");
  a("duration", s.duration_s, "requested duration, s");
  a("fade_in", s.fade_in_s, "half-Hann fade-in, s");
  a("fade_out", s.fade_out_s, "half-Hann fade-out, s");
  a("amplitude", s.amplitude, "peak, full scale of the drive signal");
  a("synchronized", s.synchronized, "f1 L integer (Novak 2010)");
}

/// The sweep samples x[n] = x(n / fs), n = 0..samples()-1. Assumes validated params.
std::vector<double> generate_sweep(const SweepParams& p);

/// Farina's inverse filter: the time-reversed sweep with an envelope falling
/// 6 dB/octave in time (exp(-t / L)), scaled so that sweep * inverse has unit
/// gain at sqrt(f1 f2). The convolution peaks at sample samples() - 1.
/// (The deconvolution in deconvolution.hpp uses regularised spectral division
/// instead, which is flat over the whole band.)
std::vector<double> farina_inverse_filter(const SweepParams& p);

}  // namespace metrobot::signal
