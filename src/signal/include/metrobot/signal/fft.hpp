#pragma once
// Real discrete Fourier transforms (FFTW, double precision) and the DTFT at an
// arbitrary frequency.
//
// Sign convention (used by every transfer function of this module):
//   X[k] = sum_n x[n] exp(-i 2 pi k n / N),   X(f) = sum_n x[n] exp(-i 2 pi f n / fs),
// so a recorded p(t) = Re{P exp(+i omega t)} has spectrum proportional to P,
// and a delay tau multiplies a spectrum by exp(-i omega tau) (an outgoing
// monopole is exp(-i k r)/(4 pi r)).
#include <complex>
#include <memory>
#include <string>
#include <vector>

namespace metrobot::signal {

using cd = std::complex<double>;

/// Status of the numeric kernels (they never throw).
enum class SignalStatus {
  Ok,
  EmptyInput,        ///< a required signal has no samples
  NonFinite,         ///< NaN or infinity in an input signal
  TooShort,          ///< the recording is shorter than the excitation / a segment
  InvalidParameter,  ///< options out of range (see the options' validate())
};
const char* to_string(SignalStatus s);

/// Real-to-complex transform of one size. Plans are created once (FFTW_ESTIMATE,
/// so results do not depend on timing) and reused; execution is thread-safe.
class RealFft {
 public:
  explicit RealFft(int n);
  ~RealFft();
  RealFft(const RealFft&) = delete;
  RealFft& operator=(const RealFft&) = delete;
  int size() const { return n_; }
  int bins() const { return n_ / 2 + 1; }
  /// X[k], k = 0..n/2, of x[0..n-1] (unnormalised).
  void forward(const double* x, cd* X) const;
  /// x[n] = (1/n) sum_k X[k] e^{+i 2 pi k n / N} (Hermitian extension; the
  /// imaginary parts of X[0] and X[n/2] are ignored).
  void inverse(const cd* X, double* x) const;

 private:
  struct Plans;
  int n_;
  std::unique_ptr<Plans> p_;
};

/// Shared transform of size n: plans are created once per size (thread-safe).
const RealFft& real_fft(int n);

/// Smallest even n' >= n of the form 2^a 3^b 5^c (a >= 1; fast FFTW sizes).
int next_fft_size(int n);

/// Spectrum of x zero-padded (or truncated) to n samples: n/2+1 bins.
std::vector<cd> rfft(const std::vector<double>& x, int n);
/// Inverse of rfft for a length-n signal.
std::vector<double> irfft(const std::vector<cd>& X, int n);

/// DTFT at exactly f_hz: sum_n h[n] exp(-i 2 pi f (t0_s + n / fs)). t0_s is
/// the time of h[0]. Evaluated by a phasor recursion re-synchronised every
/// 256 samples (relative error ~1e-13).
cd dtft(const double* h, size_t n, double f_hz, double fs_hz, double t0_s = 0.0);

}  // namespace metrobot::signal
