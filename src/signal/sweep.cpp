#include "metrobot/signal/sweep.hpp"

#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/signal/fft.hpp"

namespace metrobot::signal {

void SweepParams::validate(const std::string& file, const std::string& prefix) const {
  auto bad = [&](const char* field, const std::string& msg, double v) {
    throw InputError(file, 0, prefix + field, msg, fmt::format("{}", v));
  };
  if (!(sample_rate_hz > 0) || !std::isfinite(sample_rate_hz)) bad("sample_rate", "must be positive", sample_rate_hz);
  if (!(f1_hz > 0) || !std::isfinite(f1_hz)) bad("f1", "must be a positive frequency in Hz", f1_hz);
  if (!(f2_hz > f1_hz) || !std::isfinite(f2_hz)) bad("f2", "must be above f1", f2_hz);
  if (!(f2_hz < 0.5 * sample_rate_hz))
    bad("f2", fmt::format("must be below the Nyquist frequency {} Hz", 0.5 * sample_rate_hz), f2_hz);
  if (!(duration_s > 0) || !std::isfinite(duration_s) || duration_s > 600)
    bad("duration", "must be in (0, 600] s", duration_s);
  if (!(fade_in_s >= 0) || !std::isfinite(fade_in_s)) bad("fade_in", "must be >= 0 s", fade_in_s);
  if (!(fade_out_s >= 0) || !std::isfinite(fade_out_s)) bad("fade_out", "must be >= 0 s", fade_out_s);
  if (fade_in_s + fade_out_s > 0.5 * actual_duration_s())
    bad("fade_in", "fade-in plus fade-out must not exceed half the sweep", fade_in_s + fade_out_s);
  if (!(amplitude > 0 && amplitude <= 1)) bad("amplitude", "must be in (0, 1] full scale", amplitude);
  if (samples() < 16) bad("duration", "the sweep has fewer than 16 samples", duration_s);
}

double SweepParams::rate_s() const {
  const double l = duration_s / std::log(f2_hz / f1_hz);
  if (!synchronized) return l;
  return std::max(1.0, std::round(f1_hz * l)) / f1_hz;
}

double SweepParams::actual_duration_s() const { return rate_s() * std::log(f2_hz / f1_hz); }

int SweepParams::samples() const { return static_cast<int>(std::lround(actual_duration_s() * sample_rate_hz)); }

double SweepParams::harmonic_advance_s(int k) const { return rate_s() * std::log(static_cast<double>(k)); }

namespace {
double fade(double t, double len) {  // half-Hann 0 -> 1 over [0, len]
  if (len <= 0 || t >= len) return 1.0;
  if (t <= 0) return 0.0;
  return 0.5 * (1.0 - std::cos(M_PI * t / len));
}
}  // namespace

std::vector<double> generate_sweep(const SweepParams& p) {
  const int n = p.samples();
  const double L = p.rate_s(), T = p.actual_duration_s();
  std::vector<double> x(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double t = i / p.sample_rate_hz;
    // phase modulo 2 pi computed from the exact expression; f1 L (e^{t/L} - 1) in cycles.
    const double cycles = p.f1_hz * L * std::expm1(t / L);
    const double frac = cycles - std::floor(cycles);
    const double w = fade(t, p.fade_in_s) * fade(T - t, p.fade_out_s);
    x[static_cast<size_t>(i)] = p.amplitude * w * std::sin(2.0 * M_PI * frac);
  }
  return x;
}

std::vector<double> farina_inverse_filter(const SweepParams& p) {
  const std::vector<double> x = generate_sweep(p);
  const size_t n = x.size();
  const double L = p.rate_s();
  std::vector<double> inv(n);
  for (size_t i = 0; i < n; ++i) inv[i] = x[n - 1 - i] * std::exp(-(static_cast<double>(i) / p.sample_rate_hz) / L);
  const double fc = std::sqrt(p.f1_hz * p.f2_hz);
  const double g = std::abs(dtft(x.data(), n, fc, p.sample_rate_hz) * dtft(inv.data(), n, fc, p.sample_rate_hz));
  for (double& v : inv) v /= g;
  return inv;
}

}  // namespace metrobot::signal
