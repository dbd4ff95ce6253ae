#include "metrobot/signal/deconvolution.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"

namespace metrobot::signal {

void DeconvolutionOptions::validate(const SweepParams& sweep, const std::string& file,
                                    const std::string& prefix) const {
  auto bad = [&](const char* field, const std::string& msg, double v) {
    throw InputError(file, 0, prefix + field, msg, fmt::format("{}", v));
  };
  if (!(regularisation > 0 && regularisation < 1)) bad("regularisation", "must be in (0, 1)", regularisation);
  if (!(out_of_band >= regularisation && std::isfinite(out_of_band)))
    bad("out_of_band", "must be >= regularisation", out_of_band);
  if (!(band_margin_oct > 0 && band_margin_oct <= 4))
    bad("band_margin_oct", "must be in (0, 4] octaves", band_margin_oct);
  if (!(ir_pre_s >= 0) || !std::isfinite(ir_pre_s)) bad("ir_pre", "must be >= 0 s", ir_pre_s);
  if (!(ir_length_s > 0) || !std::isfinite(ir_length_s)) bad("ir_length", "must be positive, s", ir_length_s);
  if (!(ir_fade_out_s >= 0 && ir_fade_out_s <= ir_length_s))
    bad("ir_fade_out", "must be in [0, ir_length] s", ir_fade_out_s);
  if (harmonics < 1 || harmonics > 20) bad("harmonics", "must be in [1, 20]", harmonics);
  const double gap2 = sweep.harmonic_advance_s(2);
  if (ir_pre_s > 0.35 * gap2)
    bad("ir_pre",
        fmt::format("the window before t = 0 reaches the 2nd harmonic response, L ln 2 = {:.4g} s earlier; at most "
                    "{:.4g} s (or use a longer sweep)",
                    gap2, 0.35 * gap2),
        ir_pre_s);
  if (ir_length_s > sweep.actual_duration_s())
    bad("ir_length", fmt::format("must not exceed the sweep duration {:.4g} s", sweep.actual_duration_s()),
        ir_length_s);
}

namespace {

double half_hann(double t, double len) {  // 0 -> 1 over [0, len]
  if (len <= 0 || t >= len) return 1.0;
  if (t <= 0) return 0.0;
  return 0.5 * (1.0 - std::cos(M_PI * t / len));
}

// Window value at time tau (s) relative to the response origin.
double window_value(double tau, double pre, double len, double fade_out) {
  if (tau < -pre || tau >= len) return 0.0;
  if (tau < 0) return half_hann(tau + pre, pre);
  return half_hann(len - tau, fade_out);
}

ImpulseResponse cut(const std::vector<double>& full, int order, double origin_s, double pre, double len, double fo,
                    double fs) {
  const long n = static_cast<long>(full.size());
  const double o = origin_s * fs;
  const long i0 = static_cast<long>(std::floor(o - pre * fs));
  const long i1 = static_cast<long>(std::ceil(o + len * fs));
  ImpulseResponse r;
  r.order = order;
  r.origin_s = origin_s;
  r.sample_rate_hz = fs;
  r.start_s = (static_cast<double>(i0) - o) / fs;
  r.h.reserve(static_cast<size_t>(i1 - i0 + 1));
  for (long i = i0; i <= i1; ++i) {
    const double tau = (static_cast<double>(i) - o) / fs;
    const long j = ((i % n) + n) % n;
    r.h.push_back(full[static_cast<size_t>(j)] * window_value(tau, pre, len, fo));
  }
  return r;
}

}  // namespace

cd ImpulseResponse::response(double f_hz) const { return dtft(h.data(), h.size(), f_hz, sample_rate_hz, start_s); }

double ImpulseResponse::peak_time_s() const {
  size_t best = 0;
  for (size_t i = 1; i < h.size(); ++i)
    if (std::abs(h[i]) > std::abs(h[best])) best = i;
  return start_s + static_cast<double>(best) / sample_rate_hz;
}

double DeconvolutionResult::coherence(double f_hz) const {
  if (noise.h.empty() || noise_psd.empty()) return std::nan("");
  const double fs = linear.sample_rate_hz;
  const double df = fs / noise_fft_size;
  const double lo = f_hz * std::pow(2.0, -1.0 / 6.0), hi = f_hz * std::pow(2.0, 1.0 / 6.0);
  long k0 = static_cast<long>(std::ceil(lo / df)), k1 = static_cast<long>(std::floor(hi / df));
  const long kmax = static_cast<long>(noise_psd.size()) - 1;
  k0 = std::clamp(k0, 0L, kmax);
  k1 = std::clamp(k1, k0, kmax);
  double s = 0;
  for (long k = k0; k <= k1; ++k) s += noise_psd[static_cast<size_t>(k)];
  const double nn = s / static_cast<double>(k1 - k0 + 1);
  const double hh = std::norm(linear.response(f_hz));
  return hh + nn > 0 ? hh / (hh + nn) : 0.0;
}

cd DeconvolutionResult::unwindowed_response(double f_hz) const {
  const size_t n = full.size(), half = n / 2;
  const double fs = linear.sample_rate_hz;
  return dtft(full.data(), half, f_hz, fs, 0.0) +
         dtft(full.data() + half, n - half, f_hz, fs, -static_cast<double>(n - half) / fs);
}

SweepDeconvolver::SweepDeconvolver(const SweepParams& sweep, const DeconvolutionOptions& opt, size_t recording_length)
    : sweep_(sweep), opt_(opt), nr_(recording_length) {
  try {
    sweep.validate();
    opt.validate(sweep);
  } catch (const InputError&) {
    status_ = SignalStatus::InvalidParameter;
    return;
  }
  ns_ = static_cast<size_t>(sweep.samples());
  if (nr_ == 0) {
    status_ = SignalStatus::EmptyInput;
    return;
  }
  if (nr_ < ns_) {
    status_ = SignalStatus::TooShort;
    return;
  }
  const double fs = sweep.sample_rate_hz;
  n_ = next_fft_size(static_cast<int>(nr_ + ns_));
  const std::vector<cd> X = rfft(generate_sweep(sweep), n_);
  double xmax = 0;
  for (const cd& v : X) xmax = std::max(xmax, std::norm(v));
  inverse_.resize(X.size());
  const double f1 = sweep.f1_hz, f2 = sweep.f2_hz, m = opt.band_margin_oct;
  for (size_t k = 0; k < X.size(); ++k) {
    const double f = static_cast<double>(k) * fs / n_;
    double s = 0.0;
    if (f <= 0) {
      s = 1.0;
    } else if (f < f1 || f > f2) {
      const double u = (f < f1 ? std::log2(f1 / f) : std::log2(f / f2)) / m;
      s = u >= 1 ? 1.0 : 0.5 * (1.0 - std::cos(M_PI * u));
    }
    const double eps = xmax * (opt.regularisation + (opt.out_of_band - opt.regularisation) * s);
    inverse_[k] = std::conj(X[k]) / (std::norm(X[k]) + eps);
  }
}

DeconvolutionResult SweepDeconvolver::deconvolve(const std::vector<double>& recording) const {
  DeconvolutionResult res;
  if (status_ != SignalStatus::Ok) {
    res.status = status_;
    return res;
  }
  if (recording.empty()) {
    res.status = SignalStatus::EmptyInput;
    return res;
  }
  if (recording.size() != nr_) {
    res.status = recording.size() < ns_ ? SignalStatus::TooShort : SignalStatus::InvalidParameter;
    return res;
  }
  for (double v : recording)
    if (!std::isfinite(v)) {
      res.status = SignalStatus::NonFinite;
      return res;
    }
  const SweepParams& sweep = sweep_;
  const DeconvolutionOptions& opt = opt_;
  const double fs = sweep.sample_rate_hz;
  const size_t ns = ns_, nr = nr_;
  const int n = n_;
  res.fft_size = n;
  std::vector<cd> H = rfft(recording, n);
  for (size_t k = 0; k < H.size(); ++k) H[k] *= inverse_[k];
  res.full = irfft(H, n);

  res.linear = cut(res.full, 1, 0.0, opt.ir_pre_s, opt.ir_length_s, opt.ir_fade_out_s, fs);
  for (int k = 2; k <= opt.harmonics; ++k) {
    if (k * sweep.f1_hz >= sweep.f2_hz) break;  // no band left for this order
    const double adv = sweep.harmonic_advance_s(k);
    const double gap_after = adv - sweep.harmonic_advance_s(k - 1);   // to the (k-1)-th response
    const double gap_before = sweep.harmonic_advance_s(k + 1) - adv;  // from the (k+1)-th response
    const double len = std::min(opt.ir_length_s, 0.6 * gap_after);
    const double pre = std::min(opt.ir_pre_s, 0.3 * gap_before);
    res.harmonics.push_back(cut(res.full, k, -adv, pre, len, std::min(opt.ir_fade_out_s, 0.5 * len), fs));
  }
  // Noise window: after the linear window, where the deconvolved noise is
  // still stationary (t + len(x) < len(r)).
  const double t_noise = opt.ir_length_s + 2.0 * opt.ir_pre_s + 0.01;
  const double avail = static_cast<double>(nr - ns) / fs;
  if (t_noise + opt.ir_length_s <= avail) {
    res.noise = cut(res.full, 0, t_noise, opt.ir_pre_s, opt.ir_length_s, opt.ir_fade_out_s, fs);
    res.noise_fft_size = next_fft_size(static_cast<int>(res.noise.h.size()));
    const std::vector<cd> N = rfft(res.noise.h, res.noise_fft_size);
    res.noise_psd.resize(N.size());
    for (size_t k = 0; k < N.size(); ++k) res.noise_psd[k] = std::norm(N[k]);
  }
  return res;
}

DeconvolutionResult deconvolve_sweep(const std::vector<double>& recording, const SweepParams& sweep,
                                     const DeconvolutionOptions& options) {
  return SweepDeconvolver(sweep, options, recording.size()).deconvolve(recording);
}

}  // namespace metrobot::signal
