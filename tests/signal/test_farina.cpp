// Farina deconvolution on synthetic recordings of a known system.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "metrobot/signal/deconvolution.hpp"
#include "metrobot/signal/sweep.hpp"
#include "metrobot/signal/synthetic.hpp"
#include "signal_test_util.hpp"

using namespace metrobot;
using namespace metrobot::signal;
using signal_test::band_error;
using signal_test::log_frequencies;

namespace {
SweepParams test_sweep() {
  SweepParams p;
  p.f1_hz = 20;
  p.f2_hz = 20000;
  p.duration_s = 4.0;
  p.sample_rate_hz = 48000;
  p.amplitude = 0.5;
  return p;
}
}  // namespace

// Done-when: within 0.1 dB and 1 degree over 100 Hz - 10 kHz at 40 dB SNR,
// with the weak nonlinearity y + 0.01 y^2 + 0.005 y^3 on the loudspeaker.
TEST(Farina, MatchesKnownResponseAt40dBSnrWithWeakNonlinearity) {
  const SweepParams sp = test_sweep();
  const auto x = generate_sweep(sp);
  SyntheticOptions so;
  so.system = LinearSystem::loudspeaker_at(1.3, sp.sample_rate_hz);
  so.polynomial = {0.01, 0.005};
  so.snr_db = 40;
  so.seed = 7;
  const auto rec = synthesize_recording(x, sp.sample_rate_hz, so);
  EXPECT_NEAR(20 * std::log10(rec.signal_rms / rec.noise_rms), 40.0, 1e-9);
  const auto d = deconvolve_sweep(rec.recording, sp);
  ASSERT_EQ(d.status, SignalStatus::Ok);
  const auto freqs = log_frequencies(100, 10000, 301);
  auto truth = [&](double f) { return so.system.response(f, sp.sample_rate_hz); };
  const auto e = band_error(
      freqs, [&](double f) { return d.linear.response(f); }, truth);
  std::printf("farina, 40 dB SNR, a2 = 0.01, a3 = 0.005: max %.4f dB (at %.0f Hz), %.4f deg (at %.0f Hz)\n", e.max_db,
              e.worst_db_f, e.max_deg, e.worst_deg_f);
  EXPECT_LT(e.max_db, 0.1);
  EXPECT_LT(e.max_deg, 1.0);
  // The propagation delay r / c is in the phase (time origin = sweep start): the peak of h.
  EXPECT_NEAR(d.linear.peak_time_s(), 1.3 / 343.0, 3e-4);
  // The quality figure: high where the SNR is high.
  for (double f : {200.0, 1000.0, 5000.0}) EXPECT_GT(d.coherence(f), 0.99) << f;
}

// Noise-free, a stronger 2nd-order term: without separating the harmonics
// (the whole deconvolution) the 2nd harmonic ripples the estimate by
// ~a2 A / 2; with the linear window it is gone.
TEST(Farina, HarmonicSeparationRemovesDistortionFromTheLinearResponse) {
  const SweepParams sp = test_sweep();
  const auto x = generate_sweep(sp);
  SyntheticOptions so;
  so.system = LinearSystem::loudspeaker_at(1.0, sp.sample_rate_hz);
  so.polynomial = {0.1};  // even order only: no compression of the fundamental
  const auto rec = synthesize_recording(x, sp.sample_rate_hz, so);
  const auto d = deconvolve_sweep(rec.recording, sp);
  ASSERT_EQ(d.status, SignalStatus::Ok);
  const auto freqs = log_frequencies(100, 10000, 301);
  auto truth = [&](double f) { return so.system.response(f, sp.sample_rate_hz); };
  const auto sep = band_error(
      freqs, [&](double f) { return d.linear.response(f); }, truth);
  const auto raw = band_error(
      freqs, [&](double f) { return d.unwindowed_response(f); }, truth);
  std::printf("a2 = 0.1, noise-free: separated max %.5f dB / %.4f deg, not separated max %.4f dB / %.3f deg\n",
              sep.max_db, sep.max_deg, raw.max_db, raw.max_deg);
  EXPECT_LT(sep.max_db, 0.01);
  EXPECT_LT(sep.max_deg, 0.1);
  EXPECT_GT(raw.max_db, 0.1);
  EXPECT_LT(sep.max_db, raw.max_db / 10);
}

// y = u + a2 u^2 + a3 u^3 on u = A sin(phi): the 2nd harmonic response is
// (a2 A / 2) e^{-i pi/2}, the 3rd -(a3 A^2 / 4), the fundamental
// 1 + 3 a3 A^2 / 4, at L ln k before the linear response (plus the delay).
TEST(Farina, HarmonicResponsesAtPredictedTimesWithPredictedAmplitudes) {
  SweepParams sp = test_sweep();
  sp.duration_s = 3.0;
  const auto x = generate_sweep(sp);
  const double A = sp.amplitude, a2 = 0.05, a3 = 0.02, tau = 48.0 / sp.sample_rate_hz;
  SyntheticOptions so;
  so.system.delay_s = tau;
  so.polynomial = {a2, a3};
  const auto rec = synthesize_recording(x, sp.sample_rate_hz, so);
  DeconvolutionOptions o;
  o.harmonics = 4;
  const auto d = deconvolve_sweep(rec.recording, sp, o);
  ASSERT_EQ(d.status, SignalStatus::Ok);
  ASSERT_EQ(d.harmonics.size(), 3u);
  const double fs = sp.sample_rate_hz;
  const cd want1 = 1.0 + 0.75 * a3 * A * A;
  const cd want2 = cd(0, -1) * (a2 * A / 2);
  const cd want3 = -(a3 * A * A / 4);
  // Times: peaks of |h_k| at origin -L ln k plus the delay.
  EXPECT_NEAR(d.linear.peak_time_s(), tau, 0.5 / fs);
  const auto& h2 = d.harmonics[0];
  const auto& h3 = d.harmonics[1];
  EXPECT_NEAR(h2.origin_s, -sp.rate_s() * std::log(2.0), 1e-12);
  EXPECT_NEAR(h3.origin_s, -sp.rate_s() * std::log(3.0), 1e-12);
  EXPECT_NEAR(h3.peak_time_s(), tau, 0.5 / fs);
  EXPECT_NEAR(h2.peak_time_s(), tau, 1.5 / fs);  // a Hilbert-transformed impulse: peaks one sample either side
  double e1 = 0, e2 = 0, e3 = 0, p2 = 0, p3 = 0, l4 = 0;
  for (double f : {500.0, 1000.0, 2000.0, 4000.0, 8000.0}) {
    const cd dl = std::polar(1.0, 2 * M_PI * f * tau);  // remove the delay
    const cd r1 = d.linear.response(f) * dl, r2 = h2.response(f) * dl, r3 = h3.response(f) * dl;
    e1 = std::max(e1, std::abs(r1 / want1 - 1.0));
    e2 = std::max(e2, std::abs(std::abs(r2) / std::abs(want2) - 1.0));
    e3 = std::max(e3, std::abs(std::abs(r3) / std::abs(want3) - 1.0));
    p2 = std::max(p2, std::abs(std::arg(r2 / want2)) * 180 / M_PI);
    p3 = std::max(p3, std::abs(std::arg(r3 / want3)) * 180 / M_PI);
    l4 = std::max(l4, std::abs(d.harmonics[2].response(f)));
  }
  std::printf(
      "harmonics: |H1| rel err %.2e, |H2| %.2e (phase %.3f deg), |H3| %.2e (phase %.3f deg), |H4| %.2e "
      "(want 0); H2 peak at %+.1f samples, H3 at %+.1f samples of the prediction\n",
      e1, e2, p2, e3, p3, l4, (h2.peak_time_s() - tau) * fs, (h3.peak_time_s() - tau) * fs);
  EXPECT_LT(e1, 1e-3);
  EXPECT_LT(e2, 1e-2);
  EXPECT_LT(e3, 1e-2);
  EXPECT_LT(p2, 0.5);
  EXPECT_LT(p3, 0.5);
  EXPECT_LT(l4, 0.05 * std::abs(want3));
}

TEST(Farina, KernelReportsBadInputsWithoutThrowing) {
  const SweepParams sp = test_sweep();
  std::vector<double> shortrec(static_cast<size_t>(sp.samples() - 1), 0.1);
  EXPECT_EQ(deconvolve_sweep(shortrec, sp).status, SignalStatus::TooShort);
  EXPECT_EQ(deconvolve_sweep({}, sp).status, SignalStatus::EmptyInput);
  std::vector<double> nanrec(static_cast<size_t>(sp.samples() + 10), 0.1);
  nanrec[5] = std::nan("");
  EXPECT_EQ(deconvolve_sweep(nanrec, sp).status, SignalStatus::NonFinite);
  DeconvolutionOptions o;
  o.ir_pre_s = 1.0;  // reaches the 2nd harmonic
  EXPECT_EQ(deconvolve_sweep(nanrec, sp, o).status, SignalStatus::InvalidParameter);
}
