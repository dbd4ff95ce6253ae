#include "metrobot/core/geometry.hpp"
#include "metrobot/core/rotation.hpp"

#include <cmath>

#include <Eigen/SVD>

namespace metrobot {

Mat3 rpy_to_matrix(const Vec3& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

Vec3 matrix_to_rpy(const Mat3& R) {
  double pitch = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  double roll, yaw;
  if (std::abs(std::cos(pitch)) > 1e-10) {
    roll = std::atan2(R(2, 1), R(2, 2));
    yaw = std::atan2(R(1, 0), R(0, 0));
  } else {  // gimbal lock: put everything in yaw
    roll = 0.0;
    yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  return {roll, pitch, yaw};
}

Iso3 make_transform(const Vec3& xyz, const Vec3& rpy) {
  Iso3 T = Iso3::Identity();
  T.linear() = rpy_to_matrix(rpy);
  T.translation() = xyz;
  return T;
}

Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Vec3 rotation_log(const Mat3& R) {
  Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

Mat3 rotation_exp(const Vec3& w) {
  double th = w.norm();
  if (th < 1e-300) return Mat3::Identity();
  return Eigen::AngleAxisd(th, w / th).toRotationMatrix();
}

double rotation_angle(const Mat3& A, const Mat3& B) { return Eigen::AngleAxisd(A.transpose() * B).angle(); }

Vec3 any_orthogonal(const Vec3& a) {
  Vec3 n = a.normalized();
  Vec3 t = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return (t - t.dot(n) * n).normalized();
}

Mat3 random_rotation(Rng& rng) {
  std::normal_distribution<double> N(0.0, 1.0);
  Eigen::Quaterniond q(N(rng), N(rng), N(rng), N(rng));
  q.normalize();
  return q.toRotationMatrix();
}

Vec3 random_normal3(Rng& rng, double sigma) {
  std::normal_distribution<double> N(0.0, sigma);
  double x = N(rng), y = N(rng), z = N(rng);
  return {x, y, z};
}

Mat3 random_small_rotation(Rng& rng, double sigma_rad) { return rotation_exp(random_normal3(rng, sigma_rad)); }

bool fit_rigid(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, Iso3& T) {
  const size_t n = src.size();
  if (n < 3 || dst.size() != n) return false;
  Vec3 cs = Vec3::Zero(), cd = Vec3::Zero();
  for (size_t i = 0; i < n; ++i) {
    cs += src[i];
    cd += dst[i];
  }
  cs /= double(n);
  cd /= double(n);
  Mat3 H = Mat3::Zero();
  for (size_t i = 0; i < n; ++i) H += (src[i] - cs) * (dst[i] - cd).transpose();
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 s = svd.singularValues();
  if (s(1) <= 1e-12 * std::max(1.0, s(0))) return false;  // colinear points
  Mat3 D = Mat3::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;
  T = Iso3::Identity();
  T.linear() = svd.matrixV() * D * svd.matrixU().transpose();
  T.translation() = cd - T.linear() * cs;
  return true;
}

std::vector<std::vector<double>> to_rows(const Iso3& T) {
  std::vector<std::vector<double>> r(4, std::vector<double>(4));
  Eigen::Matrix4d M = T.matrix();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) r[i][j] = M(i, j);
  return r;
}

Iso3 from_rows(const std::vector<std::vector<double>>& r) {
  Eigen::Matrix4d M;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) M(i, j) = r.at(i).at(j);
  Iso3 T;
  T.matrix() = M;
  return T;
}

Iso3 look_frame(const Vec3& p, const Vec3& z_dir, const Vec3& x_hint) {
  Vec3 z = z_dir.normalized();
  Vec3 x = x_hint - x_hint.dot(z) * z;
  if (x.norm() < 1e-6) x = any_orthogonal(z);
  x.normalize();
  Iso3 T = Iso3::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = p;
  return T;
}

double orthonormality_error(const Mat3& R) { return (R.transpose() * R - Mat3::Identity()).norm(); }

bool is_rotation(const Mat3& R, double tol) {
  return R.allFinite() && orthonormality_error(R) <= tol && R.determinant() > 0;
}

}  // namespace metrobot
