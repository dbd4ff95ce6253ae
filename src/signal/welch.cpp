#include "metrobot/signal/welch.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"

namespace metrobot::signal {

void WelchOptions::validate(const std::string& file, const std::string& prefix) const {
  if (segment_length < 16 || segment_length % 2 != 0 || segment_length > (1 << 24))
    throw InputError(file, 0, prefix + "segment", "must be an even number of samples in [16, 2^24]",
                     fmt::format("{}", segment_length));
  if (!(overlap >= 0 && overlap < 1))
    throw InputError(file, 0, prefix + "overlap", "must be in [0, 1)", fmt::format("{}", overlap));
  if (!(max_delay_s >= 0) || !std::isfinite(max_delay_s))
    throw InputError(file, 0, prefix + "max_delay", "must be >= 0 s", fmt::format("{}", max_delay_s));
}

cd WelchResult::response(double f_hz) const {
  if (h1.empty()) return cd(NAN, NAN);
  // 4-point Lagrange interpolation of the aligned H1 between bins (its phase
  // varies slowly once the bulk delay is out), then the delay restored.
  const double pos = f_hz * segment_length / sample_rate_hz;
  const long kmax = static_cast<long>(h1.size()) - 1;
  const long k1 = std::clamp(static_cast<long>(std::floor(pos)), 1L, std::max(1L, kmax - 2));
  cd h = 0.0;
  if (kmax < 3) {
    h = h1[static_cast<size_t>(std::clamp(std::lround(pos), 0L, kmax))];
  } else {
    const double t = pos - static_cast<double>(k1);  // in [0, 1) inside the grid
    const double w[4] = {-t * (t - 1) * (t - 2) / 6, (t + 1) * (t - 1) * (t - 2) / 2, -(t + 1) * t * (t - 2) / 2,
                         (t + 1) * t * (t - 1) / 6};
    for (int j = 0; j < 4; ++j) h += w[j] * h1[static_cast<size_t>(k1 - 1 + j)];
  }
  return h * std::polar(1.0, -2.0 * M_PI * f_hz * delay_samples / sample_rate_hz);
}

double WelchResult::coherence(double f_hz) const {
  if (coherence_bins.empty()) return std::nan("");
  const double pos = f_hz * segment_length / sample_rate_hz;
  const long kmax = static_cast<long>(coherence_bins.size()) - 1;
  const long k0 = std::clamp(static_cast<long>(std::floor(pos)), 0L, kmax);
  const long k1 = std::min(k0 + 1, kmax);
  const double a = std::clamp(pos - static_cast<double>(k0), 0.0, 1.0);
  return (1 - a) * coherence_bins[static_cast<size_t>(k0)] + a * coherence_bins[static_cast<size_t>(k1)];
}

WelchResult welch_h1(const std::vector<double>& x, const std::vector<double>& y, double fs, const WelchOptions& opt) {
  WelchResult res;
  res.sample_rate_hz = fs;
  try {
    opt.validate();
  } catch (const InputError&) {
    res.status = SignalStatus::InvalidParameter;
    return res;
  }
  if (!(fs > 0)) {
    res.status = SignalStatus::InvalidParameter;
    return res;
  }
  if (x.empty() || y.empty()) {
    res.status = SignalStatus::EmptyInput;
    return res;
  }
  for (const auto* s : {&x, &y})
    for (double v : *s)
      if (!std::isfinite(v)) {
        res.status = SignalStatus::NonFinite;
        return res;
      }
  const size_t len = std::min(x.size(), y.size());
  const int seg = opt.segment_length;
  int d = 0;
  if (opt.align_delay) {
    const int nc = next_fft_size(static_cast<int>(2 * len));
    std::vector<double> xs(x.begin(), x.begin() + static_cast<long>(len)),
        ys(y.begin(), y.begin() + static_cast<long>(len));
    const std::vector<cd> Xc = rfft(xs, nc), Yc = rfft(ys, nc);
    std::vector<cd> C(Xc.size());
    for (size_t k = 0; k < C.size(); ++k) C[k] = std::conj(Xc[k]) * Yc[k];
    const std::vector<double> r = irfft(C, nc);  // r[l] = sum x[n] y[n + l]
    const long maxlag =
        std::min<long>(static_cast<long>(std::floor(opt.max_delay_s * fs)), static_cast<long>(len) - seg);
    double best = -1;
    for (long l = 0; l <= std::max(0L, maxlag); ++l)
      if (std::abs(r[static_cast<size_t>(l)]) > best) {
        best = std::abs(r[static_cast<size_t>(l)]);
        d = static_cast<int>(l);
      }
  }
  res.delay_samples = d;
  const size_t la = len - static_cast<size_t>(d);
  if (la < static_cast<size_t>(seg)) {
    res.status = SignalStatus::TooShort;
    return res;
  }
  const size_t hop = std::max<size_t>(1, static_cast<size_t>(std::lround(seg * (1.0 - opt.overlap))));
  const size_t count = 1 + (la - static_cast<size_t>(seg)) / hop;
  const RealFft& fft = real_fft(seg);
  const size_t nb = static_cast<size_t>(fft.bins());
  std::vector<double> w(static_cast<size_t>(seg));
  for (int i = 0; i < seg; ++i)
    w[static_cast<size_t>(i)] = 0.5 * (1.0 - std::cos(2.0 * M_PI * i / seg));  // periodic Hann
  std::vector<double> sxx(nb, 0.0), syy(nb, 0.0), bx(static_cast<size_t>(seg)), by(static_cast<size_t>(seg));
  std::vector<cd> sxy(nb, 0.0), X(nb), Y(nb);
  for (size_t m = 0; m < count; ++m) {
    const size_t o = m * hop;
    for (size_t i = 0; i < static_cast<size_t>(seg); ++i) {
      bx[i] = w[i] * x[o + i];
      by[i] = w[i] * y[o + i + static_cast<size_t>(d)];
    }
    fft.forward(bx.data(), X.data());
    fft.forward(by.data(), Y.data());
    for (size_t k = 0; k < nb; ++k) {
      sxx[k] += std::norm(X[k]);
      syy[k] += std::norm(Y[k]);
      sxy[k] += std::conj(X[k]) * Y[k];
    }
  }
  res.segment_length = seg;
  res.segments = static_cast<int>(count);
  res.h1.resize(nb);
  res.coherence_bins.resize(nb);
  for (size_t k = 0; k < nb; ++k) {
    res.h1[k] = sxx[k] > 0 ? sxy[k] / sxx[k] : cd(0.0);
    res.coherence_bins[k] = sxx[k] > 0 && syy[k] > 0 ? std::norm(sxy[k]) / (sxx[k] * syy[k]) : 0.0;
  }
  res.impulse = irfft(res.h1, seg);
  return res;
}

}  // namespace metrobot::signal
