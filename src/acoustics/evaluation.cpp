// Simulated measurements and prediction errors.
#include "metrobot/acoustics/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <map>

namespace metrobot::acoustics {

SimulatedMeasurements simulate_measurements(const std::vector<Vec3>& commanded, const std::vector<Source>& sources,
                                            const std::vector<double>& freqs, const MicrophoneOptions& mic,
                                            const Medium& medium, unsigned long seed) {
  SimulatedMeasurements out;
  Rng rng(seed);
  const auto actual = perturb_positions(commanded, mic.sigma_position_m, rng);
  for (size_t i = 0; i < actual.size(); ++i)
    for (size_t s = 0; s < sources.size(); ++s)
      if (!(clearance(sources[s], actual[i]) > 1e-9)) {
        out.point_inside = static_cast<long>(i);
        out.source_inside = static_cast<long>(s);
        out.position_inside_m = actual[i];
        return out;
      }
  out.samples.reserve(commanded.size() * freqs.size());
  for (size_t i = 0; i < commanded.size(); ++i)
    for (double f : freqs) {
      const cd p = pressure(sources, actual[i], f, medium);
      out.samples.push_back({commanded[i], f, add_measurement_noise(p, mic, rng)});
    }
  return out;
}

PredictionError evaluate_prediction(const std::vector<PressureSample>& pred, const std::vector<PressureSample>& ref,
                                    double tol) {
  PredictionError out;
  // Predicted rows sorted by (frequency, x) for range look-ups.
  std::vector<size_t> order(pred.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return pred[a].frequency_hz != pred[b].frequency_hz ? pred[a].frequency_hz < pred[b].frequency_hz
                                                        : pred[a].x_m.x() < pred[b].x_m.x();
  });
  struct Acc {
    double num = 0, den = 0, max_err = 0, max_ref = 0;
    size_t n = 0;
  };
  std::map<double, Acc> acc;
  for (size_t r = 0; r < ref.size(); ++r) {
    const auto& q = ref[r];
    const double ftol = 1e-9 * q.frequency_hz;
    auto lo = std::lower_bound(order.begin(), order.end(), 0, [&](size_t a, int) {
      return pred[a].frequency_hz < q.frequency_hz - ftol ||
             (std::abs(pred[a].frequency_hz - q.frequency_hz) <= ftol && pred[a].x_m.x() < q.x_m.x() - tol);
    });
    const PressureSample* hit = nullptr;
    for (auto it = lo; it != order.end(); ++it) {
      const auto& p = pred[*it];
      if (p.frequency_hz > q.frequency_hz + ftol) break;
      if (std::abs(p.frequency_hz - q.frequency_hz) <= ftol && p.x_m.x() > q.x_m.x() + tol) break;
      if (std::abs(p.frequency_hz - q.frequency_hz) <= ftol && (p.x_m - q.x_m).norm() <= tol) {
        hit = &p;
        break;
      }
    }
    if (!hit) {
      out.unmatched_reference = static_cast<long>(r);
      return out;
    }
    Acc& a = acc[q.frequency_hz];
    const double e = std::abs(hit->pressure_pa - q.pressure_pa);
    a.num += e * e;
    a.den += std::norm(q.pressure_pa);
    a.max_err = std::max(a.max_err, e);
    a.max_ref = std::max(a.max_ref, std::abs(q.pressure_pa));
    ++a.n;
  }
  double num = 0, den = 0;
  for (const auto& [f, a] : acc) {
    num += a.num;
    den += a.den;
    out.frequencies.push_back({f, a.n, a.den > 0 ? std::sqrt(a.num / a.den) : std::sqrt(a.num), a.max_err,
                               a.max_ref > 0 ? a.max_err / a.max_ref : a.max_err});
  }
  out.relative_l2_error = den > 0 ? std::sqrt(num / den) : std::sqrt(num);
  return out;
}

}  // namespace metrobot::acoustics
