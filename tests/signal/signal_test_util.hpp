#pragma once
// Shared helpers of the signal tests: error of an estimate against a known
// response over a log-spaced band.
#include <cmath>
#include <complex>
#include <functional>
#include <vector>

namespace signal_test {

inline std::vector<double> log_frequencies(double f1, double f2, int n) {
  std::vector<double> f(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) f[static_cast<size_t>(i)] = f1 * std::pow(f2 / f1, static_cast<double>(i) / (n - 1));
  return f;
}

struct BandError {
  double max_db = 0, max_deg = 0, worst_db_f = 0, worst_deg_f = 0;
};

/// max |20 log10 |est/truth|| (dB) and max |arg(est/truth)| (degrees).
inline BandError band_error(const std::vector<double>& freqs, const std::function<std::complex<double>(double)>& est,
                            const std::function<std::complex<double>(double)>& truth) {
  BandError e;
  for (double f : freqs) {
    const std::complex<double> r = est(f) / truth(f);
    const double db = std::abs(20.0 * std::log10(std::abs(r)));
    const double deg = std::abs(std::arg(r)) * 180.0 / M_PI;
    if (db > e.max_db) {
      e.max_db = db;
      e.worst_db_f = f;
    }
    if (deg > e.max_deg) {
      e.max_deg = deg;
      e.worst_deg_f = f;
    }
  }
  return e;
}

}  // namespace signal_test
