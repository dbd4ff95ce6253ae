// Exponential sweep: definition, synchronisation, inverse filter.
#include <cmath>

#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"
#include "metrobot/signal/fft.hpp"
#include "metrobot/signal/sweep.hpp"

using namespace metrobot;
using namespace metrobot::signal;

TEST(Sweep, MatchesFarinaDefinitionAndIsSynchronized) {
  SweepParams p;
  p.f1_hz = 20;
  p.f2_hz = 20000;
  p.duration_s = 2.0;
  p.sample_rate_hz = 48000;
  const double L = p.rate_s();
  EXPECT_NEAR(p.f1_hz * L, std::round(p.f1_hz * L), 1e-9);  // f1 L integer (Novak 2010)
  EXPECT_NEAR(p.actual_duration_s(), L * std::log(1000.0), 1e-12);
  EXPECT_NEAR(p.actual_duration_s(), 2.0, 0.5 / p.f1_hz * std::log(1000.0));
  const auto x = generate_sweep(p);
  ASSERT_EQ(static_cast<int>(x.size()), p.samples());
  // Away from the fades: A sin(2 pi f1 L (e^{t/L} - 1)).
  for (int n : {5000, 20000, 50000, 90000}) {
    const double t = n / p.sample_rate_hz;
    EXPECT_NEAR(x[static_cast<size_t>(n)], p.amplitude * std::sin(2 * M_PI * p.f1_hz * L * std::expm1(t / L)), 1e-9);
  }
  EXPECT_NEAR(x[0], 0.0, 1e-12);        // fade-in starts at 0
  EXPECT_LT(std::abs(x.back()), 1e-3);  // and fade-out ends at ~0
  // Harmonic property: sin(k phi(t)) = sin(phi(t + L ln k)) for integer f1 L.
  for (int k : {2, 3, 5}) {
    const double t = 0.3, dt = p.harmonic_advance_s(k);
    const double phi_t = 2 * M_PI * p.f1_hz * L * std::expm1(t / L);
    const double phi_s = 2 * M_PI * p.f1_hz * L * std::expm1((t + dt) / L);
    EXPECT_NEAR(std::sin(k * phi_t), std::sin(phi_s), 1e-7) << k;
  }
}

TEST(Sweep, InverseFilterGivesFlatBandLimitedImpulse) {
  SweepParams p;
  p.duration_s = 2.0;
  const auto x = generate_sweep(p);
  const auto inv = farina_inverse_filter(p);
  const int n = next_fft_size(static_cast<int>(2 * x.size()));
  const auto X = rfft(x, n), I = rfft(inv, n);
  std::vector<cd> C(X.size());
  for (size_t k = 0; k < C.size(); ++k) C[k] = X[k] * I[k];
  const auto c = irfft(C, n);
  size_t peak = 0;
  for (size_t i = 0; i < c.size(); ++i)
    if (std::abs(c[i]) > std::abs(c[peak])) peak = i;
  EXPECT_EQ(peak, x.size() - 1);
  // The linear response: +-50 ms around the peak.
  const size_t half = static_cast<size_t>(0.05 * p.sample_rate_hz);
  double worst = 0;
  for (double f = 200; f <= 5000; f *= 1.05) {
    const double db = 20 * std::log10(std::abs(dtft(c.data() + peak - half, 2 * half, f, p.sample_rate_hz)));
    worst = std::max(worst, std::abs(db));
  }
  std::printf("inverse filter: peak at sample %zu, magnitude within %.3f dB over 200 Hz - 5 kHz\n", peak, worst);
  EXPECT_LT(worst, 0.2);
}

TEST(Sweep, ValidateNamesTheField) {
  SweepParams p;
  p.f2_hz = 30000;  // above Nyquist at 48 kHz
  try {
    p.validate("sweep.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "sweep.f2");
    EXPECT_EQ(e.file(), "sweep.yaml");
  }
  p = SweepParams{};
  p.amplitude = 1.5;
  EXPECT_THROW(p.validate(), InputError);
}

TEST(Fft, ForwardInverseAndDtftAgree) {
  const int n = 1000;
  std::vector<double> x(n);
  for (int i = 0; i < n; ++i) x[static_cast<size_t>(i)] = std::sin(0.01 * i * i) + 0.1 * i / n;
  const auto X = rfft(x, n);
  for (int k : {0, 1, 37, 500}) {
    const cd d = dtft(x.data(), x.size(), k * 48000.0 / n, 48000.0);
    EXPECT_LT(std::abs(d - X[static_cast<size_t>(k)]), 1e-9 * (1 + std::abs(d)));
  }
  const auto y = irfft(X, n);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(y[static_cast<size_t>(i)], x[static_cast<size_t>(i)], 1e-12);
  EXPECT_EQ(next_fft_size(1001), 1024);
  EXPECT_EQ(next_fft_size(999) % 2, 0);
}
