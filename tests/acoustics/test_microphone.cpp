// Noise models: the unbiased model is unbiased, the seed's one shrinks amplitudes by e^{-s^2/2}.
#include <cmath>

#include <gtest/gtest.h>

#include "metrobot/acoustics/microphone.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

namespace {
cd mean_of(const MicrophoneOptions& o, cd p, int n, unsigned long seed, double* rel_var = nullptr) {
  Rng rng(seed);
  cd sum = 0;
  double var = 0;
  for (int i = 0; i < n; ++i) {
    const cd q = add_measurement_noise(p, o, rng);
    sum += q;
    var += std::norm(q - p);
  }
  if (rel_var) *rel_var = var / n / std::norm(p);
  return sum / double(n);
}
}  // namespace

TEST(Microphone, UnbiasedNoiseHasMeanPAndTheRequestedVariance) {
  const cd p(0.03, -0.04);  // |P| = 0.05 Pa
  const int n = 200000;
  for (double sigma : {0.05, 0.3}) {
    MicrophoneOptions o;
    o.sigma_measure = sigma;
    double var = 0;
    const cd m = mean_of(o, p, n, 7, &var);
    const double se = sigma * std::abs(p) / std::sqrt(double(n));  // standard error of the mean
    EXPECT_LT(std::abs(m - p), 4 * se) << sigma;
    EXPECT_NEAR(var, sigma * sigma, 0.02 * sigma * sigma);
    EXPECT_DOUBLE_EQ(o.mean_factor(), 1.0);
  }
}

TEST(Microphone, BiasedSeedModelShrinksTheMeanByThePredictedFactor) {
  const cd p(0.03, -0.04);
  const int n = 200000;
  struct Case {
    double sigma, phase;
  };
  // sigma_phi = sigma, and the seed's apparent 2 pi sigma (4.8 % shrink at 5 %).
  for (Case c : {Case{0.05, -1}, Case{0.3, -1}, Case{0.05, 2 * M_PI * 0.05}}) {
    MicrophoneOptions o;
    o.sigma_measure = c.sigma;
    o.biased = true;
    o.biased_phase_sigma_rad = c.phase;
    const double sphi = c.phase < 0 ? c.sigma : c.phase;
    const double factor = std::exp(-0.5 * sphi * sphi);
    EXPECT_DOUBLE_EQ(o.mean_factor(), factor);
    const cd m = mean_of(o, p, n, 11);
    const double se = std::hypot(c.sigma, sphi) * std::abs(p) / std::sqrt(double(n));
    EXPECT_LT(std::abs(m - factor * p), 4 * se) << c.sigma << " " << sphi;
    // The shrink is resolved: the mean is further from P than 4 standard errors.
    EXPECT_GT(std::abs(m - p), 4 * se) << c.sigma << " " << sphi;
    // And the direction is along P (amplitude shrink, no phase bias).
    EXPECT_NEAR(std::arg(m / p), 0, 4 * se / std::abs(p));
  }
}

TEST(Microphone, PositioningNoiseIsPerPointSeededAndHasTheRequestedSpread) {
  std::vector<Vec3> x(20000, Vec3(0.1, 0.2, 0.3));
  Rng a(5), b(5);
  const auto pa = perturb_positions(x, 0.002, a), pb = perturb_positions(x, 0.002, b);
  ASSERT_EQ(pa.size(), x.size());
  double s2 = 0;
  Vec3 mean = Vec3::Zero();
  for (size_t i = 0; i < x.size(); ++i) {
    EXPECT_EQ(pa[i], pb[i]);
    mean += pa[i] - x[i];
    s2 += (pa[i] - x[i]).squaredNorm();
  }
  mean /= double(x.size());
  EXPECT_LT(mean.norm(), 4 * 0.002 / std::sqrt(double(x.size())) * std::sqrt(3.0));
  EXPECT_NEAR(std::sqrt(s2 / (3.0 * x.size())), 0.002, 0.02 * 0.002);
  Rng c(5);
  EXPECT_EQ(perturb_positions(x, 0.0, c)[3], x[3]);
}
