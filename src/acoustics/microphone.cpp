#include "metrobot/acoustics/microphone.hpp"

#include <cmath>
#include <random>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"

namespace metrobot::acoustics {

void MicrophoneOptions::validate() const {
  if (!(std::isfinite(sigma_position_m) && sigma_position_m >= 0))
    throw InputError("", 0, "sigma_position_m", "must be >= 0 (m)", fmt::format("{}", sigma_position_m));
  if (!(std::isfinite(sigma_measure) && sigma_measure >= 0))
    throw InputError("", 0, "sigma_measure", "must be >= 0 (relative, 0.05 = 5 %)", fmt::format("{}", sigma_measure));
  if (!std::isfinite(biased_phase_sigma_rad)) throw InputError("", 0, "biased_phase_sigma_rad", "must be finite (rad)");
}

cd add_measurement_noise(cd p, const MicrophoneOptions& o, Rng& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  if (o.sigma_measure == 0 && (!o.biased || o.phase_sigma() == 0)) return p;
  if (!o.biased) {
    const double s = o.sigma_measure * std::abs(p) / std::sqrt(2.0);
    const double a = n01(rng), b = n01(rng);
    return p + cd(s * a, s * b);
  }
  const double ea = o.sigma_measure * n01(rng);
  const double ephi = o.phase_sigma() * n01(rng);
  return p * (1.0 + ea) * std::exp(cd(0, ephi));
}

std::vector<Vec3> perturb_positions(const std::vector<Vec3>& x, double sigma, Rng& rng) {
  std::vector<Vec3> out;
  out.reserve(x.size());
  for (const auto& p : x) out.push_back(sigma > 0 ? Vec3(p + random_normal3(rng, sigma)) : p);
  return out;
}

}  // namespace metrobot::acoustics
