// Closed-form hand-eye solvers (Park-Martin, Daniilidis, Li/Shah Kronecker)
// and the degeneracy tests. Numeric kernels: they return a status, never throw.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "metrobot/handeye/handeye.hpp"

namespace metrobot::handeye {

std::string mode_name(Mode m) { return m == Mode::EyeInHand ? "eye_in_hand" : "eye_to_hand"; }
std::string x_name(Mode m) { return m == Mode::EyeInHand ? "T_flange_camera" : "T_base_camera"; }
std::string z_name(Mode m) { return m == Mode::EyeInHand ? "T_base_target" : "T_flange_target"; }

std::vector<Iso3> robot_side(const std::vector<Iso3>& T_base_flange, Mode m) {
  if (m == Mode::EyeInHand) return T_base_flange;
  std::vector<Iso3> out;
  out.reserve(T_base_flange.size());
  for (const Iso3& T : T_base_flange) out.push_back(T.inverse());
  return out;
}

MotionPairs make_pairs(const std::vector<Iso3>& P, const std::vector<Iso3>& C, double min_angle_rad,
                       double max_angle_rad) {
  MotionPairs mp;
  const int n = static_cast<int>(std::min(P.size(), C.size()));
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      Iso3 A = P[j].inverse() * P[i];
      const double ang = Eigen::AngleAxisd(A.linear()).angle();
      if (!(ang >= min_angle_rad && ang <= max_angle_rad)) continue;
      mp.A.push_back(A);
      mp.B.push_back(C[j] * C[i].inverse());
      mp.index.emplace_back(i, j);
    }
  return mp;
}

namespace {

Mat3 nearest_rotation(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

// Z = mean over poses of P_i X C_i (chordal rotation mean, arithmetic translation mean).
Iso3 average_Z(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const Iso3& X) {
  Mat3 S = Mat3::Zero();
  Vec3 t = Vec3::Zero();
  for (size_t i = 0; i < P.size(); ++i) {
    const Iso3 Zi = P[i] * X * C[i];
    S += Zi.linear();
    t += Zi.translation();
  }
  Iso3 Z = Iso3::Identity();
  Z.linear() = nearest_rotation(S);
  Z.translation() = t / static_cast<double>(P.size());
  return Z;
}

// t_X from (R_A - I) t_X = R_X t_B - t_A over all pairs.
bool solve_translation(const MotionPairs& mp, const Mat3& R_X, Vec3& t_X) {
  const int n = static_cast<int>(mp.A.size());
  Eigen::MatrixXd M(3 * n, 3);
  Eigen::VectorXd r(3 * n);
  for (int k = 0; k < n; ++k) {
    M.middleRows<3>(3 * k) = mp.A[k].linear() - Mat3::Identity();
    r.segment<3>(3 * k) = R_X * mp.B[k].translation() - mp.A[k].translation();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  if (!(s.size() == 3 && s[2] > 1e-9 * std::max(1.0, s[0]))) return false;
  t_X = svd.solve(r);
  return t_X.allFinite();
}

bool usable(const std::vector<Iso3>& P, const std::vector<Iso3>& C, std::string& why) {
  if (P.size() != C.size()) {
    why = "robot and camera pose counts differ";
    return false;
  }
  if (P.size() < 3) {
    why = "need at least 3 poses";
    return false;
  }
  return true;
}

}  // namespace

ClosedFormResult solve_park(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const SolveOptions& o) {
  ClosedFormResult res;
  if (!usable(P, C, res.message)) return res;
  const MotionPairs mp = make_pairs(P, C, o.min_rotation_rad, o.max_pair_angle_rad);
  if (mp.A.size() < 2) {
    res.message = "fewer than 2 motion pairs with a usable rotation";
    return res;
  }
  // log R_A = R_X log R_B: orthogonal Procrustes on the rotation vectors.
  Mat3 H = Mat3::Zero();
  for (size_t k = 0; k < mp.A.size(); ++k)
    H += rotation_log(mp.A[k].linear()) * rotation_log(mp.B[k].linear()).transpose();
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (!(svd.singularValues()[1] > 1e-12 * std::max(1e-300, svd.singularValues()[0]))) {
    res.message = "rotation axes are parallel: R_X is not determined";
    return res;
  }
  const Mat3 R_X = nearest_rotation(H);
  Vec3 t_X;
  if (!solve_translation(mp, R_X, t_X)) {
    res.message = "translation system is rank deficient";
    return res;
  }
  res.X.linear() = R_X;
  res.X.translation() = t_X;
  res.Z = average_Z(P, C, res.X);
  res.ok = true;
  return res;
}

ClosedFormResult solve_daniilidis(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const SolveOptions& o) {
  ClosedFormResult res;
  if (!usable(P, C, res.message)) return res;
  const MotionPairs mp = make_pairs(P, C, o.min_rotation_rad, o.max_pair_angle_rad);
  const int n = static_cast<int>(mp.A.size());
  if (n < 2) {
    res.message = "fewer than 2 motion pairs with a usable rotation";
    return res;
  }
  // Dual quaternion (q, q') of a transform: q' = 1/2 (0, t) q.
  auto dual = [](const Iso3& T, Eigen::Quaterniond& q, Eigen::Quaterniond& qd) {
    q = Eigen::Quaterniond(T.linear()).normalized();
    const Vec3 t = T.translation();
    Eigen::Quaterniond tq(0.0, t.x(), t.y(), t.z());
    qd = tq * q;
    qd.coeffs() *= 0.5;
  };
  Eigen::MatrixXd T(6 * n, 8);
  for (int k = 0; k < n; ++k) {
    Eigen::Quaterniond qa, qad, qb, qbd;
    dual(mp.A[k], qa, qad);
    dual(mp.B[k], qb, qbd);
    // A and B rotate by the same angle: their scalar parts must agree, which
    // fixes the relative sign of the two quaternions of the pair.
    if (qa.w() < 0) {
      qa.coeffs() *= -1;
      qad.coeffs() *= -1;
    }
    if (qb.w() < 0) {
      qb.coeffs() *= -1;
      qbd.coeffs() *= -1;
    }
    const Vec3 a = qa.vec(), ad = qad.vec(), b = qb.vec(), bd = qbd.vec();
    Eigen::Matrix<double, 6, 8> S = Eigen::Matrix<double, 6, 8>::Zero();
    S.block<3, 1>(0, 0) = a - b;
    S.block<3, 3>(0, 1) = skew(a + b);
    S.block<3, 1>(3, 0) = ad - bd;
    S.block<3, 3>(3, 1) = skew(ad + bd);
    S.block<3, 1>(3, 4) = a - b;
    S.block<3, 3>(3, 5) = skew(a + b);
    T.middleRows<6>(6 * k) = S;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(T, Eigen::ComputeThinV);
  const Eigen::MatrixXd& V = svd.matrixV();
  const Eigen::VectorXd& sv = svd.singularValues();
  if (!(sv[5] > 1e-9 * std::max(1e-300, sv[0]))) {
    res.message = "the dual-quaternion system has a null space larger than 2 (degenerate motions)";
    return res;
  }
  // Solution = l1 v7 + l2 v8 with |q| = 1 and q . q' = 0 (unit dual quaternion).
  const Eigen::Vector4d u1 = V.block<4, 1>(0, 6), v1 = V.block<4, 1>(4, 6);
  const Eigen::Vector4d u2 = V.block<4, 1>(0, 7), v2 = V.block<4, 1>(4, 7);
  Eigen::Matrix2d M;
  M << u1.dot(v1), 0.5 * (u1.dot(v2) + u2.dot(v1)), 0.5 * (u1.dot(v2) + u2.dot(v1)), u2.dot(v2);
  Eigen::Matrix2d G;  // |q|^2 = l^T G l
  G << u1.dot(u1), u1.dot(u2), u1.dot(u2), u2.dot(u2);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(M);
  const Eigen::Vector2d e = es.eigenvalues();
  std::vector<Eigen::Vector2d> cand;
  if (e[0] <= 0 && e[1] >= 0) {  // indefinite: l^T M l = 0 on two directions
    const double a = std::sqrt(std::max(0.0, e[1])), b = std::sqrt(std::max(0.0, -e[0]));
    for (double sgn : {1.0, -1.0}) {
      Eigen::Vector2d l = a * es.eigenvectors().col(0) + sgn * b * es.eigenvectors().col(1);
      if (l.norm() > 0) cand.push_back(l.normalized());
    }
  }
  if (cand.empty())  // noise made M definite: the closest to orthogonality
    cand.push_back(std::abs(e[0]) < std::abs(e[1]) ? es.eigenvectors().col(0) : es.eigenvectors().col(1));
  // The root with the larger |q| is the well-conditioned one.
  Eigen::Vector2d best = cand[0];
  for (const auto& l : cand)
    if (l.dot(G * l) > best.dot(G * best)) best = l;
  const double qn2 = best.dot(G * best);
  if (!(qn2 > 1e-12)) {
    res.message = "no unit dual quaternion in the null space";
    return res;
  }
  best /= std::sqrt(qn2);
  const Eigen::Vector4d q = best[0] * u1 + best[1] * u2;
  const Eigen::Vector4d qd = best[0] * v1 + best[1] * v2;
  // Stored as (w, x, y, z) in the SVD unknowns.
  Eigen::Quaterniond Q(q[0], q[1], q[2], q[3]), Qd(qd[0], qd[1], qd[2], qd[3]);
  Q.normalize();
  Eigen::Quaterniond tq = Qd * Q.conjugate();
  res.X.linear() = Q.toRotationMatrix();
  res.X.translation() = 2.0 * tq.vec();
  if (!res.X.matrix().allFinite()) {
    res.message = "non-finite solution";
    return res;
  }
  res.Z = average_Z(P, C, res.X);
  res.ok = true;
  return res;
}

ClosedFormResult solve_shah(const std::vector<Iso3>& P, const std::vector<Iso3>& C) {
  ClosedFormResult res;
  if (!usable(P, C, res.message)) return res;
  const int n = static_cast<int>(P.size());
  // P_i X = Z Q_i with Q_i = C_i^-1:  R_P R_X - R_Z R_Q = 0, column-major vec:
  // (I kron R_P) vec(R_X) - (R_Q^T kron I) vec(R_Z) = 0.
  Eigen::MatrixXd K(9 * n, 18);
  std::vector<Iso3> Q(n);
  for (int i = 0; i < n; ++i) {
    Q[i] = C[i].inverse();
    const Mat3 RP = P[i].linear(), RQ = Q[i].linear();
    Eigen::Matrix<double, 9, 18> Ki = Eigen::Matrix<double, 9, 18>::Zero();
    for (int c = 0; c < 3; ++c) {
      Ki.block<3, 3>(3 * c, 3 * c) = RP;                                                            // I kron R_P
      for (int r = 0; r < 3; ++r) Ki.block<3, 3>(3 * c, 9 + 3 * r) = -RQ(r, c) * Mat3::Identity();  // R_Q^T kron I
    }
    K.middleRows<9>(9 * i) = Ki;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(K, Eigen::ComputeThinV);
  const Eigen::VectorXd& sv = svd.singularValues();
  if (!(sv[16] > 1e-9 * std::max(1e-300, sv[0]))) {
    res.message = "the rotation system has a null space larger than 1 (parallel rotation axes)";
    return res;
  }
  Eigen::Matrix<double, 18, 1> v = svd.matrixV().col(17);
  Mat3 RX = Eigen::Map<const Mat3>(v.data());
  Mat3 RZ = Eigen::Map<const Mat3>(v.data() + 9);
  const double d = RX.determinant();
  if (!(std::abs(d) > 1e-300)) {
    res.message = "rotation null vector is singular";
    return res;
  }
  const double s = std::copysign(std::cbrt(std::abs(d)), d);
  RX = nearest_rotation(RX / s);
  RZ = nearest_rotation(RZ / s);
  // R_P t_X - t_Z = R_Z t_Q - t_P.
  Eigen::MatrixXd M(3 * n, 6);
  Eigen::VectorXd r(3 * n);
  for (int i = 0; i < n; ++i) {
    M.block<3, 3>(3 * i, 0) = P[i].linear();
    M.block<3, 3>(3 * i, 3) = -Mat3::Identity();
    r.segment<3>(3 * i) = RZ * Q[i].translation() - P[i].translation();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> ts(M, Eigen::ComputeThinU | Eigen::ComputeThinV);
  if (!(ts.singularValues()[5] > 1e-9 * std::max(1e-300, ts.singularValues()[0]))) {
    res.message = "translation system is rank deficient";
    return res;
  }
  const Eigen::VectorXd t = ts.solve(r);
  res.X.linear() = RX;
  res.X.translation() = t.head<3>();
  res.Z.linear() = RZ;
  res.Z.translation() = t.tail<3>();
  res.ok = res.X.matrix().allFinite() && res.Z.matrix().allFinite();
  if (!res.ok) res.message = "non-finite solution";
  return res;
}

Conditioning check_conditioning(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const SolveOptions& o) {
  Conditioning c;
  c.n_poses = static_cast<int>(P.size());
  if (P.size() != C.size()) {
    c.field = "rows";
    c.reason = fmt::format("the robot file has {} poses and the camera file {}: one camera pose per robot pose",
                           P.size(), C.size());
    return c;
  }
  if (P.size() < 3) {
    c.field = "rows";
    c.reason =
        fmt::format("{} poses given: hand-eye calibration needs at least 3 (two independent rotations)", P.size());
    return c;
  }
  // Rotation axes of every relative robot motion that rotates noticeably.
  Mat3 S = Mat3::Zero();
  int n_axes = 0;
  std::vector<double> mismatch;
  const int n = static_cast<int>(P.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const Iso3 A = P[j].inverse() * P[i];
      const Eigen::AngleAxisd aa(A.linear());
      c.max_rotation_rad = std::max(c.max_rotation_rad, aa.angle());
      const Eigen::AngleAxisd ab((C[j] * C[i].inverse()).linear());
      mismatch.push_back(std::abs(aa.angle() - ab.angle()));
      if (aa.angle() < o.min_rotation_rad) continue;
      S += aa.axis() * aa.axis().transpose();
      ++n_axes;
    }
  if (!mismatch.empty()) {
    std::nth_element(mismatch.begin(), mismatch.begin() + mismatch.size() / 2, mismatch.end());
    c.rotation_mismatch_rad = mismatch[mismatch.size() / 2];
  }
  c.n_pairs = static_cast<int>(make_pairs(P, C, o.min_rotation_rad, o.max_pair_angle_rad).A.size());
  if (c.max_rotation_rad < o.min_rotation_rad) {
    c.field = "qx,qy,qz,qw";
    c.reason = fmt::format(
        "the robot poses barely rotate (largest relative rotation {:.4f} rad < min_rotation_rad {:.4f}): the "
        "rotation of the hand-eye transform is not observable; rotate the flange between poses",
        c.max_rotation_rad, o.min_rotation_rad);
    return c;
  }
  if (n_axes > 0) {
    Eigen::SelfAdjointEigenSolver<Mat3> es(S / n_axes, Eigen::EigenvaluesOnly);
    const Vec3 ev = es.eigenvalues();  // ascending
    c.axis_spread_rad = std::sqrt(std::max(0.0, ev[1]) / std::max(1e-300, ev[2]));
  }
  if (c.axis_spread_rad < o.min_axis_spread_rad) {
    c.field = "qx,qy,qz,qw";
    c.reason = fmt::format(
        "all relative rotations of the robot poses are about parallel axes (axis spread {:.2e} rad < "
        "min_axis_spread_rad {:.3f}): the translation along that axis is not observable; rotate about at least "
        "two non-parallel axes",
        c.axis_spread_rad, o.min_axis_spread_rad);
    return c;
  }
  if (c.rotation_mismatch_rad > o.max_rotation_mismatch_rad) {
    c.field = "rows";
    c.reason = fmt::format(
        "robot and camera poses do not correspond: the relative rotation angles of pose pairs differ by a median "
        "{:.4f} rad (> max_rotation_mismatch_rad {:.3f}); check the row order and that the files hold "
        "T_base_flange and T_camera_target (quaternion scalar last)",
        c.rotation_mismatch_rad, o.max_rotation_mismatch_rad);
    return c;
  }
  c.ok = true;
  return c;
}

namespace {
/// RMS and max of rotation (rad) and translation (m) residuals, reported in mrad / mm.
struct ResidualAccumulator {
  double r2 = 0, t2 = 0;
  ResidualStats s;
  void add(double r_rad, double t_m) {
    r2 += r_rad * r_rad;
    t2 += t_m * t_m;
    s.rotation_max_mrad = std::max(s.rotation_max_mrad, 1e3 * r_rad);
    s.translation_max_mm = std::max(s.translation_max_mm, 1e3 * t_m);
    ++s.count;
  }
  ResidualStats stats() const {
    ResidualStats out = s;
    if (out.count) {
      out.rotation_rms_mrad = 1e3 * std::sqrt(r2 / out.count);
      out.translation_rms_mm = 1e3 * std::sqrt(t2 / out.count);
    }
    return out;
  }
};
}  // namespace

ResidualStats pose_residual_stats(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const Iso3& X,
                                  const Iso3& Z) {
  ResidualAccumulator acc;
  const Iso3 Xi = X.inverse();
  for (size_t i = 0; i < P.size(); ++i) {
    const Iso3 pred = Xi * P[i].inverse() * Z;
    acc.add(rotation_angle(C[i].linear(), pred.linear()), (C[i].translation() - pred.translation()).norm());
  }
  return acc.stats();
}

ResidualStats motion_consistency_stats(const MotionPairs& mp, const Iso3& X) {
  ResidualAccumulator acc;
  for (size_t k = 0; k < mp.A.size(); ++k) {
    const Iso3 E = (mp.A[k] * X).inverse() * (X * mp.B[k]);
    acc.add(Eigen::AngleAxisd(E.linear()).angle(), E.translation().norm());
  }
  return acc.stats();
}

PoseError pose_error(const Iso3& estimate, const Iso3& truth) {
  return {rotation_angle(estimate.linear(), truth.linear()), (estimate.translation() - truth.translation()).norm()};
}

}  // namespace metrobot::handeye
