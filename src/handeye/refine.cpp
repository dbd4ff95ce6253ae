// Maximum-likelihood refinement of X and Z on all absolute poses (Ceres). The
// only translation unit of the module that includes Ceres.
#include <algorithm>
#include <chrono>
#include <cmath>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Cholesky>

#include "metrobot/core/error.hpp"
#include "metrobot/handeye/handeye.hpp"

namespace metrobot::handeye {

using Mat6 = Eigen::Matrix<double, 6, 6>;

namespace {

// Camera-frame residual of a measured camera pose against a prediction.
Vec6 residual(const Iso3& C_meas, const Iso3& C_pred) {
  Vec6 r;
  r.head<3>() = rotation_log(C_meas.linear() * C_pred.linear().transpose());
  r.tail<3>() = C_meas.translation() - C_pred.translation();
  return r;
}

Iso3 perturbed(const Iso3& T, const Vec6& d) {
  Iso3 out = Iso3::Identity();
  out.linear() = rotation_exp(d.head<3>()) * T.linear();
  out.translation() = T.translation() + d.tail<3>();
  return out;
}

// Whitened residual of one pose. Parameters: 6-vectors d = [w; v] applied to
// the reference transforms as (Exp(w) R0, t0 + v).
struct PoseResidual {
  PoseResidual(const Iso3& P, const Iso3& C, const Iso3& X0, const Iso3& Z0, const Mat6& W) : W_(W) {
    const Iso3 Pi = P.inverse();
    RPi_ = Pi.linear();
    tPi_ = Pi.translation();
    RC_ = C.linear();
    tC_ = C.translation();
    RX0_ = X0.linear();
    tX0_ = X0.translation();
    RZ0_ = Z0.linear();
    tZ0_ = Z0.translation();
  }

  template <typename T>
  bool operator()(const T* const dx, const T* const dz, T* out) const {
    using M3 = Eigen::Matrix<T, 3, 3>;
    using V3 = Eigen::Matrix<T, 3, 1>;
    M3 Ex, Ez;
    ceres::AngleAxisToRotationMatrix(dx, Ex.data());
    ceres::AngleAxisToRotationMatrix(dz, Ez.data());
    const M3 RX = Ex * RX0_.cast<T>();
    const M3 RZ = Ez * RZ0_.cast<T>();
    const V3 tX = tX0_.cast<T>() + V3(dx[3], dx[4], dx[5]);
    const V3 tZ = tZ0_.cast<T>() + V3(dz[3], dz[4], dz[5]);
    // Predicted camera pose X^-1 P^-1 Z.
    const M3 RXt = RX.transpose();
    const M3 Rpred = RXt * RPi_.cast<T>() * RZ;
    const V3 tpred = RXt * (RPi_.cast<T>() * tZ + tPi_.cast<T>() - tX);
    const M3 Rerr = RC_.cast<T>() * Rpred.transpose();
    Eigen::Matrix<T, 6, 1> r;
    T aa[3];
    ceres::RotationMatrixToAngleAxis(Rerr.data(), aa);
    r << aa[0], aa[1], aa[2], tC_.cast<T>() - tpred;
    Eigen::Map<Eigen::Matrix<T, 6, 1>> res(out);
    res = W_.cast<T>() * r;
    return true;
  }

  Mat6 W_;
  Mat3 RPi_, RC_, RX0_, RZ0_;
  Vec3 tPi_, tC_, tX0_, tZ0_;
};

Mat6 whitening(const Mat6& cov) {
  Eigen::LLT<Mat6> llt(cov);
  MB_DEMAND(llt.info() == Eigen::Success, "effective covariance must be positive definite");
  const Mat6 L = llt.matrixL();
  return L.inverse();
}

}  // namespace

Mat6 effective_covariance(const Iso3& P, const Iso3& X, const Iso3& Z, Mode m, const NoiseModel& n) {
  Mat6 cov = Mat6::Zero();
  cov.diagonal() << Vec3::Constant(n.camera_rotation_rad * n.camera_rotation_rad),
      Vec3::Constant(n.camera_translation_m * n.camera_translation_m);
  if (n.robot_rotation_rad <= 0 && n.robot_translation_m <= 0) return cov;
  // The noise acts on the measured T_base_flange; P is it (eye-in-hand) or its inverse.
  const Iso3 T_bf = m == Mode::EyeInHand ? P : P.inverse();
  const Iso3 Xi = X.inverse();
  auto predict = [&](const Vec6& d) {
    const Iso3 Tp = perturbed(T_bf, d);
    const Iso3 Pp = m == Mode::EyeInHand ? Tp : Iso3(Tp.inverse());
    return Iso3(Xi * Pp.inverse() * Z);
  };
  const Iso3 C0 = predict(Vec6::Zero());
  Mat6 J;
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Vec6 d = Vec6::Zero();
    d[k] = h;
    J.col(k) = (residual(C0, predict(-d)) - residual(C0, predict(d))) / (2 * h);
  }
  Vec6 s;
  s << Vec3::Constant(n.robot_rotation_rad * n.robot_rotation_rad),
      Vec3::Constant(n.robot_translation_m * n.robot_translation_m);
  cov += J * s.asDiagonal() * J.transpose();
  return 0.5 * (cov + cov.transpose());
}

void noise_model_fit(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const Iso3& X, const Iso3& Z,
                     const SolveOptions& o, HandEyeResult& out) {
  // Raw (non-robust) whitened chi-square.
  out.chi2 = 0;
  const Iso3 Xi = X.inverse();
  const int n = static_cast<int>(P.size());
  for (int i = 0; i < n; ++i) {
    const Mat6 Wi = whitening(effective_covariance(P[i], X, Z, o.mode, o.noise));
    out.chi2 += (Wi * residual(C[i], Iso3(Xi * P[i].inverse() * Z))).squaredNorm();
  }
  out.dof = 6 * n - 12;
  out.sigma0 = out.dof > 0 ? std::sqrt(out.chi2 / out.dof) : 0.0;
}

void refine(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const Iso3& X0, const Iso3& Z0,
            const SolveOptions& o, HandEyeResult& out) {
  const auto t0 = std::chrono::steady_clock::now();
  MB_DEMAND(P.size() == C.size() && P.size() >= 3, "refine() needs matching pose lists of at least 3");
  Iso3 X = X0, Z = Z0;
  const int n = static_cast<int>(P.size());
  out.iterations = 0;
  out.converged = true;
  std::vector<Mat6> W(n);
  // Pass 1: weights at the start; pass 2: weights re-linearised at the pass-1
  // solution, parameters re-centred; the covariance is taken at its solution.
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < n; ++i) W[i] = whitening(effective_covariance(P[i], X, Z, o.mode, o.noise));
    double dx[6] = {0, 0, 0, 0, 0, 0}, dz[6] = {0, 0, 0, 0, 0, 0};
    ceres::Problem::Options popt;
    popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(popt);
    for (int i = 0; i < n; ++i) {
      ceres::LossFunction* loss = nullptr;
      if (o.loss == RobustLoss::Huber) loss = new ceres::HuberLoss(o.loss_scale);
      if (o.loss == RobustLoss::Cauchy) loss = new ceres::CauchyLoss(o.loss_scale);
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PoseResidual, 6, 6, 6>(new PoseResidual(P[i], C[i], X, Z, W[i])), loss, dx,
          dz);
    }
    ceres::Solver::Options sopt;
    sopt.linear_solver_type = ceres::DENSE_QR;
    sopt.max_num_iterations = o.max_iterations;
    sopt.function_tolerance = 1e-12;
    sopt.gradient_tolerance = 1e-14;
    sopt.parameter_tolerance = 1e-12;
    sopt.logging_type = ceres::SILENT;
    sopt.minimizer_progress_to_stdout = false;
    sopt.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(sopt, &problem, &summary);
    out.iterations += static_cast<int>(summary.iterations.size());
    out.converged = out.converged && summary.termination_type == ceres::CONVERGENCE;
    out.termination = summary.message;
    if (pass == 1) {
      ceres::Covariance::Options copt;
      copt.algorithm_type = ceres::DENSE_SVD;
      copt.null_space_rank = -1;
      copt.min_reciprocal_condition_number = 1e-14;
      ceres::Covariance cov(copt);
      std::vector<std::pair<const double*, const double*>> blocks = {{dx, dx}, {dx, dz}, {dz, dz}};
      out.has_covariance = cov.Compute(blocks, &problem);
      if (out.has_covariance) {
        Eigen::Matrix<double, 6, 6, Eigen::RowMajor> b;
        cov.GetCovarianceBlock(dx, dx, b.data());
        out.covariance.block<6, 6>(0, 0) = b;
        cov.GetCovarianceBlock(dx, dz, b.data());
        out.covariance.block<6, 6>(0, 6) = b;
        out.covariance.block<6, 6>(6, 0) = b.transpose();
        cov.GetCovarianceBlock(dz, dz, b.data());
        out.covariance.block<6, 6>(6, 6) = b;
        for (int k = 0; k < 6; ++k) {
          out.std_X[k] = std::sqrt(std::max(0.0, out.covariance(k, k)));
          out.std_Z[k] = std::sqrt(std::max(0.0, out.covariance(6 + k, 6 + k)));
        }
      }
    }
    X = perturbed(X, Eigen::Map<const Vec6>(dx));
    Z = perturbed(Z, Eigen::Map<const Vec6>(dz));
  }
  out.X = X;
  out.Z = Z;
  noise_model_fit(P, C, X, Z, o, out);
  // A posteriori variance factor: the noise the residuals show, never below the model's.
  out.variance_factor = std::max(1.0, out.sigma0 * out.sigma0);
  if (out.has_covariance) {
    out.covariance *= out.variance_factor;
    out.std_X *= std::sqrt(out.variance_factor);
    out.std_Z *= std::sqrt(out.variance_factor);
  }
  out.pose_residuals = pose_residual_stats(P, C, X, Z);
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace metrobot::handeye
