// The synthetic-recording generator against its own stated truth, measured
// independently of the deconvolution: steady-state sinusoids.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "metrobot/signal/synthetic.hpp"

using namespace metrobot;
using namespace metrobot::signal;

namespace {
// Complex amplitude P of y ~ Re{P e^{i w t}} over [n0, n1) by least squares
// on cos / sin (integer number of periods not required: both fitted).
cd steady_amplitude(const std::vector<double>& y, double f, double fs, size_t n0, size_t n1) {
  double cc = 0, ss = 0, cs = 0, yc = 0, ys = 0;
  for (size_t n = n0; n < n1; ++n) {
    const double c = std::cos(2 * M_PI * f * n / fs), s = std::sin(2 * M_PI * f * n / fs);
    cc += c * c;
    ss += s * s;
    cs += c * s;
    yc += y[n] * c;
    ys += y[n] * s;
  }
  const double det = cc * ss - cs * cs;
  const double a = (yc * ss - ys * cs) / det, b = (ys * cc - yc * cs) / det;  // y = a cos + b sin
  return cd(a, -b);                                                           // Re{(a - i b) e^{iwt}}
}
}  // namespace

TEST(Synthetic, SinusoidsThroughTheSystemMatchItsResponse) {
  const double fs = 48000;
  const LinearSystem sys = LinearSystem::loudspeaker_at(1.3, fs);
  double worst = 0;
  for (double f : {100.0, 1000.0, 2000.0, 9000.0}) {
    std::vector<double> e(static_cast<size_t>(fs));
    for (size_t n = 0; n < e.size(); ++n) e[n] = 0.5 * std::cos(2 * M_PI * f * n / fs);
    SyntheticOptions so;
    so.system = sys;
    so.tail_s = 0;
    const auto r = synthesize_recording(e, fs, so);
    const cd p = steady_amplitude(r.recording, f, fs, 12000, 36000);  // away from the on/off transients
    worst = std::max(worst, std::abs(p / (0.5 * sys.response(f, fs)) - 1.0));
  }
  std::printf("synthetic: steady-state sinusoids vs LinearSystem::response: largest relative error %.2e\n", worst);
  EXPECT_LT(worst, 1e-4);
}

TEST(Synthetic, PolynomialHarmonicsAndNoiseLevel) {
  const double fs = 48000, f = 1000, A = 0.5, a2 = 0.05, a3 = 0.02;
  std::vector<double> e(static_cast<size_t>(fs));
  for (size_t n = 0; n < e.size(); ++n) e[n] = A * std::cos(2 * M_PI * f * n / fs);
  SyntheticOptions so;
  so.polynomial = {a2, a3};
  so.tail_s = 0;
  const auto r = synthesize_recording(e, fs, so);
  // A cos + a2 A^2 cos^2 + a3 A^3 cos^3: fundamental A + 3 a3 A^3 / 4, 2nd a2 A^2 / 2, 3rd a3 A^3 / 4.
  EXPECT_NEAR(std::abs(steady_amplitude(r.recording, f, fs, 4800, 43200)), A + 0.75 * a3 * A * A * A, 1e-6);
  EXPECT_NEAR(std::abs(steady_amplitude(r.recording, 2 * f, fs, 4800, 43200)), 0.5 * a2 * A * A, 1e-6);
  EXPECT_NEAR(std::abs(steady_amplitude(r.recording, 3 * f, fs, 4800, 43200)), 0.25 * a3 * A * A * A, 1e-6);
  // Hammerstein and Wiener placements agree for a unit system.
  so.nonlinearity_at_output = true;
  const auto w = synthesize_recording(e, fs, so);
  double d = 0;
  for (size_t n = 1000; n + 1000 < e.size(); ++n) d = std::max(d, std::abs(w.recording[n] - r.recording[n]));
  EXPECT_LT(d, 1e-6);  // not exactly: the abrupt start of the cosine is not band-limited
  // Seeded noise at the requested SNR; the same seed gives the same recording.
  so.nonlinearity_at_output = false;
  so.snr_db = 20;
  so.seed = 5;
  const auto n1 = synthesize_recording(e, fs, so), n2 = synthesize_recording(e, fs, so);
  EXPECT_EQ(n1.recording, n2.recording);
  double pn = 0;
  for (size_t n = 0; n < e.size(); ++n) pn += std::pow(n1.recording[n] - r.recording[n], 2);
  EXPECT_NEAR(10 * std::log10(r.signal_rms * r.signal_rms / (pn / e.size())), 20.0, 0.05);
}
