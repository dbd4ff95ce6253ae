#include "metrobot/signal/fft.hpp"

#include <cmath>
#include <cstring>
#include <map>
#include <mutex>

#include <fftw3.h>

#include "metrobot/core/error.hpp"

namespace metrobot::signal {

const char* to_string(SignalStatus s) {
  switch (s) {
    case SignalStatus::Ok:
      return "ok";
    case SignalStatus::EmptyInput:
      return "empty input";
    case SignalStatus::NonFinite:
      return "non-finite sample";
    case SignalStatus::TooShort:
      return "too short";
    case SignalStatus::InvalidParameter:
      return "invalid parameter";
  }
  return "?";
}

namespace {
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}
}  // namespace

struct RealFft::Plans {
  fftw_plan r2c = nullptr, c2r = nullptr;
};

RealFft::RealFft(int n) : n_(n), p_(std::make_unique<Plans>()) {
  MB_DEMAND(n >= 2, "FFT size must be at least 2");
  std::lock_guard<std::mutex> lock(planner_mutex());  // the FFTW planner is not thread-safe
  double* in = fftw_alloc_real(static_cast<size_t>(n));
  fftw_complex* out = fftw_alloc_complex(static_cast<size_t>(n / 2 + 1));
  p_->r2c = fftw_plan_dft_r2c_1d(n, in, out, FFTW_ESTIMATE);
  p_->c2r = fftw_plan_dft_c2r_1d(n, out, in, FFTW_ESTIMATE);
  fftw_free(in);
  fftw_free(out);
  MB_DEMAND(p_->r2c && p_->c2r, "FFTW could not create a plan");
}

RealFft::~RealFft() {
  std::lock_guard<std::mutex> lock(planner_mutex());
  fftw_destroy_plan(p_->r2c);
  fftw_destroy_plan(p_->c2r);
}

void RealFft::forward(const double* x, cd* X) const {
  const size_t nb = static_cast<size_t>(bins());
  double* in = fftw_alloc_real(static_cast<size_t>(n_));
  fftw_complex* out = fftw_alloc_complex(nb);
  std::memcpy(in, x, sizeof(double) * static_cast<size_t>(n_));
  fftw_execute_dft_r2c(p_->r2c, in, out);
  for (size_t k = 0; k < nb; ++k) X[k] = cd(out[k][0], out[k][1]);
  fftw_free(in);
  fftw_free(out);
}

void RealFft::inverse(const cd* X, double* x) const {
  const size_t nb = static_cast<size_t>(bins());
  double* outr = fftw_alloc_real(static_cast<size_t>(n_));
  fftw_complex* in = fftw_alloc_complex(nb);
  for (size_t k = 0; k < nb; ++k) {
    in[k][0] = X[k].real();
    in[k][1] = X[k].imag();
  }
  in[0][1] = 0.0;
  if (n_ % 2 == 0) in[nb - 1][1] = 0.0;
  fftw_execute_dft_c2r(p_->c2r, in, outr);  // c2r destroys its input: it is our copy
  const double s = 1.0 / n_;
  for (int i = 0; i < n_; ++i) x[i] = outr[i] * s;
  fftw_free(outr);
  fftw_free(in);
}

const RealFft& real_fft(int n) {
  static std::mutex m;
  static std::map<int, std::unique_ptr<RealFft>> cache;
  std::lock_guard<std::mutex> lock(m);
  auto& slot = cache[n];
  if (!slot) slot = std::make_unique<RealFft>(n);
  return *slot;
}

int next_fft_size(int n) {
  if (n <= 2) return 2;
  for (int m = n + (n % 2);; m += 2) {
    int r = m;
    for (int p : {2, 3, 5})
      while (r % p == 0) r /= p;
    if (r == 1) return m;
  }
}

std::vector<cd> rfft(const std::vector<double>& x, int n) {
  std::vector<double> buf(static_cast<size_t>(n), 0.0);
  std::copy(x.begin(), x.begin() + std::min<ptrdiff_t>(static_cast<ptrdiff_t>(x.size()), n), buf.begin());
  const RealFft& f = real_fft(n);
  std::vector<cd> X(static_cast<size_t>(f.bins()));
  f.forward(buf.data(), X.data());
  return X;
}

std::vector<double> irfft(const std::vector<cd>& X, int n) {
  const RealFft& f = real_fft(n);
  MB_DEMAND(static_cast<int>(X.size()) == f.bins(), "irfft: wrong number of bins");
  std::vector<double> x(static_cast<size_t>(n));
  f.inverse(X.data(), x.data());
  return x;
}

cd dtft(const double* h, size_t n, double f_hz, double fs_hz, double t0_s) {
  const double w = -2.0 * M_PI * f_hz / fs_hz;
  const double phase0 = -2.0 * M_PI * f_hz * t0_s;
  const cd step = std::polar(1.0, w);
  cd acc = 0.0;
  for (size_t start = 0; start < n; start += 256) {
    cd z = std::polar(1.0, phase0 + w * static_cast<double>(start));
    const size_t end = std::min(n, start + 256);
    for (size_t i = start; i < end; ++i) {
      acc += h[i] * z;
      z *= step;
    }
  }
  return acc;
}

}  // namespace metrobot::signal
