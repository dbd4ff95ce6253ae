// Welch H1 against a loop-back reference on synthetic recordings.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "metrobot/signal/sweep.hpp"
#include "metrobot/signal/synthetic.hpp"
#include "metrobot/signal/welch.hpp"
#include "signal_test_util.hpp"

using namespace metrobot;
using namespace metrobot::signal;
using signal_test::band_error;
using signal_test::log_frequencies;

TEST(Welch, H1MatchesKnownResponseAt40dBSnrWithCoherenceNearOne) {
  const double fs = 48000;
  Rng rng(11);
  const auto e = white_noise(static_cast<size_t>(4 * fs), 0.2, rng);
  SyntheticOptions so;
  so.system = LinearSystem::loudspeaker_at(1.3, fs);
  so.polynomial = {0.01, 0.005};
  so.snr_db = 40;
  so.seed = 12;
  const auto rec = synthesize_recording(e, fs, so);
  const auto w = welch_h1(rec.reference, rec.recording, fs);
  ASSERT_EQ(w.status, SignalStatus::Ok);
  const auto freqs = log_frequencies(100, 10000, 301);
  // The loudspeaker nonlinearity's odd term scales the best linear fit by
  // 1 + 3 a3 sigma^2 (Bussgang) for Gaussian excitation: 0.06 % here.
  const double bussgang = 1.0 + 3 * 0.005 * 0.2 * 0.2;
  const auto err = band_error(
      freqs, [&](double f) { return w.response(f); }, [&](double f) { return bussgang * so.system.response(f, fs); });
  double cmin = 1;
  for (double f : freqs) cmin = std::min(cmin, w.coherence(f));
  std::printf(
      "welch H1, 40 dB SNR: max %.4f dB (at %.0f Hz), %.4f deg (at %.0f Hz), coherence >= %.5f, %d segments, "
      "delay %d samples\n",
      err.max_db, err.worst_db_f, err.max_deg, err.worst_deg_f, cmin, w.segments, w.delay_samples);
  EXPECT_LT(err.max_db, 0.1);
  EXPECT_LT(err.max_deg, 1.0);
  EXPECT_GT(cmin, 0.99);
  EXPECT_NEAR(w.delay_samples, 1.3 / 343.0 * fs, 3.0);
}

// The coherence is a real SNR measure: with white excitation and white noise,
// gamma^2(f) = |H|^2 S_ee / (|H|^2 S_ee + S_nn).
TEST(Welch, CoherenceFollowsTheSignalToNoiseRatio) {
  const double fs = 48000;
  Rng rng(3);
  const auto e = white_noise(static_cast<size_t>(8 * fs), 0.2, rng);
  SyntheticOptions so;
  so.system = LinearSystem::loudspeaker_at(1.0, fs);
  so.snr_db = 3;
  so.seed = 4;
  const auto rec = synthesize_recording(e, fs, so);
  WelchOptions o;  // default segment: short ones bias gamma^2 low where the response is long (near the high-pass)
  const auto w = welch_h1(rec.reference, rec.recording, fs, o);
  ASSERT_EQ(w.status, SignalStatus::Ok);
  double worst = 0;
  const double n = rec.noise_rms * rec.noise_rms;
  for (double f : {200.0, 500.0, 1000.0, 2000.0, 5000.0, 10000.0}) {
    // third-octave averages of the estimate and of the prediction (one estimate fluctuates)
    double c = 0, want = 0;
    int count = 0;
    const double df = fs / o.segment_length;
    for (double g = std::ceil(f * std::pow(2.0, -1.0 / 6) / df) * df; g <= f * std::pow(2.0, 1.0 / 6);
         g += df, ++count) {
      const double s = std::norm(so.system.response(g, fs)) * 0.04;
      c += w.coherence(g);
      want += s / (s + n);
    }
    c /= count;
    want /= count;
    std::printf("  %g Hz: coherence %.4f, predicted %.4f\n", f, c, want);
    worst = std::max(worst, std::abs(c - want));
  }
  std::printf("welch coherence at 3 dB SNR: largest deviation from |H|^2 S_ee / (|H|^2 S_ee + S_nn) = %.4f\n", worst);
  EXPECT_LT(worst, 0.03);  // estimator bias ~0.01 here (segment vs response length)
}

// A sweep as excitation also works with the loop-back reference.
TEST(Welch, H1WithSweepExcitation) {
  SweepParams sp;
  sp.duration_s = 4;
  const auto x = generate_sweep(sp);
  SyntheticOptions so;
  so.system = LinearSystem::loudspeaker_at(0.8, sp.sample_rate_hz);
  so.snr_db = 40;
  const auto rec = synthesize_recording(x, sp.sample_rate_hz, so);
  const auto w = welch_h1(rec.reference, rec.recording, sp.sample_rate_hz);
  ASSERT_EQ(w.status, SignalStatus::Ok);
  const auto err = band_error(
      log_frequencies(100, 10000, 201), [&](double f) { return w.response(f); },
      [&](double f) { return so.system.response(f, sp.sample_rate_hz); });
  std::printf("welch H1 with a sweep, 40 dB SNR: max %.4f dB (at %.0f Hz), %.4f deg (at %.0f Hz), delay %d\n",
              err.max_db, err.worst_db_f, err.max_deg, err.worst_deg_f, w.delay_samples);
  for (double f : {100.0, 300.0, 1000.0, 3000.0, 10000.0}) {
    const cd r = w.response(f) / so.system.response(f, sp.sample_rate_hz);
    std::printf("  %g Hz: ratio %.5f %+.3f deg, coherence %.5f\n", f, std::abs(r), std::arg(r) * 180 / M_PI,
                w.coherence(f));
  }
  EXPECT_LT(err.max_db, 0.1);
  EXPECT_LT(err.max_deg, 1.0);
}

TEST(Welch, KernelReportsBadInputsWithoutThrowing) {
  std::vector<double> a(1000, 0.1), b(1000, 0.1);
  EXPECT_EQ(welch_h1(a, b, 48000).status, SignalStatus::TooShort);
  EXPECT_EQ(welch_h1({}, b, 48000).status, SignalStatus::EmptyInput);
  b[3] = INFINITY;
  EXPECT_EQ(welch_h1(a, b, 48000).status, SignalStatus::NonFinite);
  WelchOptions o;
  o.overlap = 1.0;
  EXPECT_EQ(welch_h1(a, a, 48000, o).status, SignalStatus::InvalidParameter);
}
