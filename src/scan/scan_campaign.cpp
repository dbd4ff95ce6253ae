#include "metrobot/scan/scan_campaign.hpp"

#include <cmath>

namespace metrobot::scan {
namespace {

Iso3 station(const Vec3& c, double lat, double az, double r) {
  const Vec3 p = c + r * Vec3(std::cos(lat) * std::cos(az), std::cos(lat) * std::sin(az), std::sin(lat));
  const Vec3 z = (c - p).normalized();
  Vec3 x = z.cross(Vec3::UnitZ());
  if (x.norm() < 1e-9) x = Vec3::UnitX();  // straight above: any horizontal x
  return look_frame(p, z, x.normalized());
}

Vec3 random_unit(Rng& rng) {
  Vec3 v = random_normal3(rng, 1.0);
  while (v.norm() < 1e-6) v = random_normal3(rng, 1.0);
  return v.normalized();
}

}  // namespace

std::vector<Iso3> ring_camera_poses(const Vec3& c, double lat, double r, int count, double az0) {
  std::vector<Iso3> out;
  for (int k = 0; k < count; ++k) out.push_back(station(c, lat, az0 + 2 * M_PI * k / count, r));
  return out;
}

std::vector<Iso3> half_sphere_camera_poses(const Vec3& c, const std::vector<double>& lats, double r, int n) {
  std::vector<Iso3> out;
  for (size_t i = 0; i < lats.size(); ++i) {
    const double az0 = (i % 2) ? M_PI / n : 0.0;
    for (const Iso3& T : ring_camera_poses(c, lats[i], r, n, az0)) out.push_back(T);
  }
  return out;
}

Iso3 hand_eye_with_error(const Iso3& X_true, double t, double a, Rng& rng) {
  Iso3 E = Iso3::Identity();
  E.translation() = t * random_unit(rng);
  E.linear() = rotation_exp(a * random_unit(rng));
  return X_true * E;
}

}  // namespace metrobot::scan
