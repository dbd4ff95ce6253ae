#pragma once
// The "room" of tests/support/jack_loopback.cpp: a peaking biquad (RBJ
// Audio EQ Cookbook: 1 kHz, +6 dB, Q = 1), then a first-order low-pass at
// 8 kHz (bilinear, not pre-warped), times `gain`. step() runs the difference
// equations sample by sample; response() is the rational function
// B(z) / A(z) at z = e^{i 2 pi f / fs}, which the tests compare the measured
// transfer function with.
#include <cmath>
#include <complex>

namespace testutil {

struct LoopFilter {
  double gain = 0.5;
  double b[3] = {1, 0, 0}, a[3] = {1, 0, 0};  // biquad, a[0] = 1
  double lb[2] = {1, 0}, la[2] = {1, 0};      // first-order, la[0] = 1
  double x1 = 0, x2 = 0, y1 = 0, y2 = 0, u1 = 0, v1 = 0;

  void design(double fs) {
    const double pi = 3.14159265358979323846;
    const double A = std::pow(10.0, 6.0 / 40.0), w0 = 2 * pi * 1000.0 / fs, alpha = std::sin(w0) / (2 * 1.0);
    const double a0 = 1 + alpha / A;
    b[0] = (1 + alpha * A) / a0;
    b[1] = -2 * std::cos(w0) / a0;
    b[2] = (1 - alpha * A) / a0;
    a[1] = -2 * std::cos(w0) / a0;
    a[2] = (1 - alpha / A) / a0;
    const double k = std::tan(pi * 8000.0 / fs);  // bilinear low-pass
    lb[0] = lb[1] = k / (1 + k);
    la[1] = (k - 1) / (1 + k);
  }
  double step(double x) {
    const double y = b[0] * x + b[1] * x1 + b[2] * x2 - a[1] * y1 - a[2] * y2;
    x2 = x1;
    x1 = x;
    y2 = y1;
    y1 = y;
    const double v = lb[0] * y + lb[1] * u1 - la[1] * v1;
    u1 = y;
    v1 = v;
    return gain * v;
  }
  std::complex<double> response(double f, double fs) const {
    const std::complex<double> zi = std::polar(1.0, -2 * 3.14159265358979323846 * f / fs);  // z^-1
    const std::complex<double> biquad = (b[0] + b[1] * zi + b[2] * zi * zi) / (1.0 + a[1] * zi + a[2] * zi * zi);
    const std::complex<double> low = (lb[0] + lb[1] * zi) / (1.0 + la[1] * zi);
    return gain * biquad * low;
  }
};

}  // namespace testutil
