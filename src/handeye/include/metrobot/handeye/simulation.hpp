#pragma once
// Simulated hand-eye data: camera stations on a half-sphere around the target
// centre, every camera looking at it, with noise on the camera poses and on the
// robot poses (the NoiseModel of handeye.hpp), drawn from a seeded Rng.
//
// Station (latitude phi, azimuth a) puts the camera at
//   r (cos phi cos a, cos phi sin a, sin phi)  in the target frame,
// its optical (z) axis through the target origin and its x axis horizontal
// (perpendicular to the target's z axis). Azimuths are a0 + 2 pi k / n_az,
// k = 0..n_az-1 (the full circle), for every latitude. Each station can be
// repeated with other rolls about the optical axis (rolls_rad) and with the
// optical axis tilted off the target by +-tilt_rad (alternating sign about
// the camera x axis, the target then off-centre in the image): wider pose
// spreads that separate the camera's depth offset from the target's height,
// which one look-at set cannot (see docs/ARCHITECTURE.md, hand-eye).
// The robot poses follow from the truth: eye-in-hand
//   T_base_flange = Z T_camera_target^-1 X^-1  (X = T_flange_camera, Z = T_base_target),
// eye-to-hand
//   T_base_flange = X T_camera_target Z^-1     (X = T_base_camera, Z = T_flange_target).
#include <vector>

#include "metrobot/core/geometry.hpp"
#include "metrobot/handeye/handeye.hpp"

namespace metrobot::handeye {

struct SimulationOptions {
  Mode mode = Mode::EyeInHand;
  std::vector<double> latitudes_rad = {1.0471975511965976, 0.7853981633974483, 0.5235987755982988};
  int azimuths = 8;                 ///< stations per latitude over the full circle
  double azimuth_offset_rad = 0.0;  ///< a0
  double radius_m = 0.2;            ///< camera to target-centre distance
  /// Roll of the camera about its optical axis. Default: station n takes
  /// 0, +2.1, -2.1 rad in turn (cycle_rolls), so the 24 stations see the
  /// target at three rolls 120 deg apart; {0} is the plain look-at set, whose
  /// error has a long tail (build/bench/handeye_design).
  std::vector<double> rolls_rad = {0.0, 2.1, -2.1};
  bool cycle_rolls = true;  ///< station n takes rolls_rad[n % size]; false: every station once per roll
  double tilt_rad = 0.0;    ///< optical axis off the target by +-tilt (0: looks at the centre)
  /// Ground truth X and Z (see the file comment for their frames).
  Iso3 X = make_transform(Vec3(0.035, -0.02, 0.06), Vec3(0.05, -0.08, 1.6));
  Iso3 Z = make_transform(Vec3(0.5, 0.1, 0.02), Vec3(0.0, 0.0, 0.3));
  NoiseModel noise;       ///< noise added to the measured poses (zero sigmas allowed)
  void validate() const;  ///< InputError naming the bad field
};

struct SimulatedData {
  PoseData measured;  ///< noisy robot and camera poses
  PoseData truth;     ///< the same stations without noise
  Iso3 X, Z;          ///< ground truth
};

/// T_target_camera of every station, in the order latitudes x azimuths x rolls
/// (x 1 with cycle_rolls).
std::vector<Iso3> half_sphere_stations(const SimulationOptions& o);

/// Half-sphere stations (latitudes x azimuths x rolls) with noise drawn from `rng`.
SimulatedData simulate_half_sphere(const SimulationOptions& o, Rng& rng);

/// Applies the noise model to one pose: (Exp(w) R, t + v).
Iso3 perturb_pose(const Iso3& T, double sigma_rotation_rad, double sigma_translation_m, Rng& rng);

}  // namespace metrobot::handeye
