// Simulated measurements and prediction errors against hand-computed truth.
#include <gtest/gtest.h>

#include <cmath>

#include "metrobot/acoustics/evaluation.hpp"

namespace metrobot::acoustics {
namespace {

cd monopole(const Vec3& s, const Vec3& x, double f) {
  const double k = 2 * M_PI * f / 343.0, r = (x - s).norm();
  return std::exp(cd(0, -k * r)) / (4 * M_PI * r);
}

TEST(SimulateMeasurements, NoiseFreeRowsArePointMajorAndTheAnalyticField) {
  const std::vector<Vec3> pts = {{0.3, 0, 0}, {0, 0.4, 0}, {0, 0, -0.5}};
  std::vector<Source> src(1);
  const auto m = simulate_measurements(pts, src, {250, 500}, MicrophoneOptions{}, Medium{}, 3);
  ASSERT_EQ(m.point_inside, -1);
  ASSERT_EQ(m.samples.size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(m.samples[i].x_m, pts[i / 2]);
    EXPECT_EQ(m.samples[i].frequency_hz, i % 2 ? 500.0 : 250.0);
    EXPECT_LT(std::abs(m.samples[i].pressure_pa - monopole(Vec3::Zero(), pts[i / 2], m.samples[i].frequency_hz)),
              1e-15);
  }
  const auto inside = simulate_measurements({{0.3, 0, 0}, {0, 0, 0}}, src, {250}, MicrophoneOptions{}, Medium{}, 3);
  EXPECT_EQ(inside.point_inside, 1);
  EXPECT_EQ(inside.source_inside, 0);
  EXPECT_TRUE(inside.samples.empty());
}

TEST(EvaluatePrediction, ErrorsPerFrequencyAndTheFirstUnmatchedRow) {
  std::vector<PressureSample> ref, pred;
  for (int i = 0; i < 4; ++i) {
    const Vec3 x(0.1 * i, 0.2, 0);
    ref.push_back({x, 100, cd(1.0 + i, 0)});
    ref.push_back({x, 200, cd(0, 2.0)});
    pred.push_back({x + Vec3(0, 0, 1e-8), 200, cd(0, 2.0 * 1.1)});  // 10 % too loud, within the tolerance
    pred.push_back({x, 100, cd(1.0 + i, 0) * std::exp(cd(0, 0.02))});
  }
  const PredictionError e = evaluate_prediction(pred, ref, 1e-6);
  ASSERT_EQ(e.unmatched_reference, -1);
  ASSERT_EQ(e.frequencies.size(), 2u);
  EXPECT_EQ(e.frequencies[0].frequency_hz, 100);
  EXPECT_EQ(e.frequencies[0].points, 4u);
  EXPECT_NEAR(e.frequencies[0].relative_l2_error, 2 * std::sin(0.01), 1e-12);  // |e^{i a} - 1| = 2 sin(a/2)
  EXPECT_NEAR(e.frequencies[1].relative_l2_error, 0.1, 1e-12);
  EXPECT_NEAR(e.frequencies[1].max_error_pa, 0.2, 1e-12);
  EXPECT_NEAR(e.frequencies[1].max_error_relative, 0.1, 1e-12);
  const double num = 4 * 0.04 + (1 + 4 + 9 + 16) * std::pow(2 * std::sin(0.01), 2), den = 4 * 4 + 30;
  EXPECT_NEAR(e.relative_l2_error, std::sqrt(num / den), 1e-12);
  ref.push_back({Vec3(5, 5, 5), 100, cd(1, 0)});
  EXPECT_EQ(evaluate_prediction(pred, ref, 1e-6).unmatched_reference, 8);
}

}  // namespace
}  // namespace metrobot::acoustics
