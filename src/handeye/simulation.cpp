#include "metrobot/handeye/simulation.hpp"

#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"

namespace metrobot::handeye {

void SimulationOptions::validate() const {
  if (latitudes_rad.empty()) throw InputError("", 0, "latitudes_rad", "needs at least one latitude");
  for (double l : latitudes_rad)
    if (!(l > 0 && l <= M_PI / 2))
      throw InputError("", 0, "latitudes_rad", "latitudes must be in (0, pi/2] rad", fmt::format("{}", l));
  if (azimuths < 1) throw InputError("", 0, "azimuths", "must be >= 1", std::to_string(azimuths));
  if (rolls_rad.empty()) throw InputError("", 0, "rolls_rad", "needs at least one roll (0: none)");
  for (double r : rolls_rad)
    if (!(std::abs(r) <= M_PI))
      throw InputError("", 0, "rolls_rad", "rolls must be in [-pi, pi] rad", fmt::format("{}", r));
  if (!(tilt_rad >= 0 && tilt_rad < 0.7))
    throw InputError("", 0, "tilt_rad", "must be in [0, 0.7) rad (the target must stay in view)",
                     fmt::format("{}", tilt_rad));
  if (!(radius_m > 0 && std::isfinite(radius_m)))
    throw InputError("", 0, "radius_m", "must be > 0 m", fmt::format("{}", radius_m));
  for (auto [v, f] : {std::pair{noise.camera_rotation_rad, "camera_rotation_rad"},
                      std::pair{noise.camera_translation_m, "camera_translation_m"},
                      std::pair{noise.robot_rotation_rad, "robot_rotation_rad"},
                      std::pair{noise.robot_translation_m, "robot_translation_m"}})
    if (!(v >= 0 && std::isfinite(v))) throw InputError("", 0, f, "must be >= 0", fmt::format("{}", v));
}

Iso3 perturb_pose(const Iso3& T, double sigma_rotation_rad, double sigma_translation_m, Rng& rng) {
  Iso3 out = T;
  if (sigma_rotation_rad > 0) out.linear() = random_small_rotation(rng, sigma_rotation_rad) * T.linear();
  if (sigma_translation_m > 0) out.translation() = T.translation() + random_normal3(rng, sigma_translation_m);
  return out;
}

std::vector<Iso3> half_sphere_stations(const SimulationOptions& o) {
  o.validate();
  std::vector<Iso3> out;
  int n = 0;
  const size_t repeats = o.cycle_rolls ? 1 : o.rolls_rad.size();
  for (double lat : o.latitudes_rad)
    for (int k = 0; k < o.azimuths; ++k)
      for (size_t r = 0; r < repeats; ++r) {
        const double roll = o.cycle_rolls ? o.rolls_rad[size_t(n) % o.rolls_rad.size()] : o.rolls_rad[r];
        const double az = o.azimuth_offset_rad + 2.0 * M_PI * k / o.azimuths;
        const Vec3 p = o.radius_m * Vec3(std::cos(lat) * std::cos(az), std::cos(lat) * std::sin(az), std::sin(lat));
        const Vec3 z = -p.normalized();
        Vec3 x = z.cross(Vec3::UnitZ());
        x = x.norm() > 1e-9 ? Vec3(x.normalized()) : any_orthogonal(z);
        const Vec3 y = z.cross(x);
        Iso3 T_target_camera = Iso3::Identity();
        T_target_camera.linear().col(0) = x;
        T_target_camera.linear().col(1) = y;
        T_target_camera.linear().col(2) = z;
        T_target_camera.translation() = p;
        if (roll != 0.0)
          T_target_camera.linear() =
              T_target_camera.linear() * Eigen::AngleAxisd(roll, Vec3::UnitZ()).toRotationMatrix();
        if (o.tilt_rad > 0) {
          const double t = (n % 2 ? -1.0 : 1.0) * o.tilt_rad;
          T_target_camera.linear() = T_target_camera.linear() * Eigen::AngleAxisd(t, Vec3::UnitX()).toRotationMatrix();
        }
        out.push_back(T_target_camera);
        ++n;
      }
  return out;
}

SimulatedData simulate_half_sphere(const SimulationOptions& o, Rng& rng) {
  o.validate();
  SimulatedData s;
  s.X = o.X;
  s.Z = o.Z;
  s.measured.robot_source = s.truth.robot_source = "simulated robot poses";
  s.measured.camera_source = s.truth.camera_source = "simulated camera poses";
  for (const Iso3& T_target_camera : half_sphere_stations(o)) {
    const Iso3 C = T_target_camera.inverse();
    // P X C = Z  =>  P = Z C^-1 X^-1; T_base_flange = P (eye-in-hand) or P^-1.
    const Iso3 P = o.Z * T_target_camera * o.X.inverse();
    const Iso3 T_bf = o.mode == Mode::EyeInHand ? P : Iso3(P.inverse());
    s.truth.T_base_flange.push_back(T_bf);
    s.truth.T_camera_target.push_back(C);
  }
  // Draw order: per station camera noise, then robot noise.
  for (size_t i = 0; i < s.truth.T_base_flange.size(); ++i) {
    s.measured.T_camera_target.push_back(
        perturb_pose(s.truth.T_camera_target[i], o.noise.camera_rotation_rad, o.noise.camera_translation_m, rng));
    s.measured.T_base_flange.push_back(
        perturb_pose(s.truth.T_base_flange[i], o.noise.robot_rotation_rad, o.noise.robot_translation_m, rng));
  }
  return s;
}

}  // namespace metrobot::handeye
