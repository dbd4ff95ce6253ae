#pragma once
// Scan campaign geometry and simulation helpers (no execution dependency;
// the campaign itself runs in jobs/scan_jobs on the campaign runner).
//
// Camera stations look at the object centre c: station (latitude phi,
// azimuth a) puts the optical centre at c + r (cos phi cos a, cos phi sin a,
// sin phi) in the base frame, z (optical axis) towards c, x horizontal.
#include <vector>

#include "metrobot/core/geometry.hpp"
#include "metrobot/scan/types.hpp"

namespace metrobot::scan {

/// Ring: `count` azimuths a0 + 2 pi k / count at one latitude.
std::vector<Iso3> ring_camera_poses(const Vec3& centre, double latitude_rad, double radius_m, int count,
                                    double azimuth0_rad = 0.0);
/// Half sphere: one ring per latitude (azimuths staggered by half a step on alternate rings).
std::vector<Iso3> half_sphere_camera_poses(const Vec3& centre, const std::vector<double>& latitudes_rad,
                                           double radius_m, int count_per_ring);

/// A hand-eye error of exactly `translation_m` and `rotation_rad` in random
/// (seeded) directions, applied on the camera side: X_initial = X_true * E.
Iso3 hand_eye_with_error(const Iso3& X_true, double translation_m, double rotation_rad, Rng& rng);

}  // namespace metrobot::scan
