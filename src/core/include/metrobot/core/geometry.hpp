#pragma once
// SE(3) / SO(3) helpers. Naming: T_a_b maps coordinates in frame b to frame a.
// Units: metres and radians. RPY follows URDF: R = Rz(yaw) * Ry(pitch) * Rx(roll).
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace metrobot {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Iso3 = Eigen::Isometry3d;

/// Seeded generator used everywhere (never a global one).
using Rng = std::mt19937_64;

Mat3 rpy_to_matrix(const Vec3& rpy);
/// Inverse of rpy_to_matrix; pitch in [-pi/2, pi/2].
Vec3 matrix_to_rpy(const Mat3& R);
Iso3 make_transform(const Vec3& xyz, const Vec3& rpy);
Mat3 skew(const Vec3& v);
/// Rotation vector (axis * angle) of R, angle in [0, pi].
Vec3 rotation_log(const Mat3& R);
Mat3 rotation_exp(const Vec3& w);
/// Geodesic angle between two rotations, rad.
double rotation_angle(const Mat3& A, const Mat3& B);
/// Unit vector orthogonal to `a` (deterministic choice).
Vec3 any_orthogonal(const Vec3& a);
/// Frame at `p` whose z axis points along `z_dir`, x axis as close as possible
/// to `x_hint` (any_orthogonal(z) if parallel), y = z x x.
Iso3 look_frame(const Vec3& p, const Vec3& z_dir, const Vec3& x_hint);
/// Uniformly distributed random rotation.
Mat3 random_rotation(Rng& rng);
/// Small random rotation: rotation vector with N(0, sigma^2) per axis.
Mat3 random_small_rotation(Rng& rng, double sigma_rad);
Vec3 random_normal3(Rng& rng, double sigma);

/// Least-squares rigid transform T such that dst_i ~= T * src_i (Kabsch/Umeyama
/// without scale, Arun et al. 1987 with the reflection fix). Needs >= 3
/// non-colinear pairs; returns false otherwise.
bool fit_rigid(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, Iso3& T_dst_src);

/// 4x4 row-major nested vector (JSON convention) and back.
std::vector<std::vector<double>> to_rows(const Iso3& T);
Iso3 from_rows(const std::vector<std::vector<double>>& rows);

}  // namespace metrobot
