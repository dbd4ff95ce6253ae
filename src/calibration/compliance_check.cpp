#include "metrobot/calibration/compliance_check.hpp"

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <boost/math/special_functions/gamma.hpp>

namespace metrobot::calib {

double ComplianceCheck::stiffness(int i) const {
  return identified[i] && compliance[i] > 0 ? 1.0 / compliance[i] : INFINITY;
}

double ComplianceCheck::stiffness_std(int i) const {
  return identified[i] && compliance[i] > 0 ? compliance_std[i] / (compliance[i] * compliance[i]) : INFINITY;
}

namespace {

/// Residuals r = predicted - observed, the rigid Jacobian A and the
/// compliance columns C (dp/dq_i tau_i), observed coordinates only.
void stack(const CalibrationModel& model, const IdentificationResult& res, const std::vector<Observation>& data,
           const std::vector<ChainMass>& masses, Eigen::VectorXd& r, Eigen::MatrixXd& A, Eigen::MatrixXd& C) {
  const int n = res.n_residuals, p = static_cast<int>(res.estimated.size()), N = model.dof();
  r.resize(n);
  A.resize(n, p);
  C.resize(n, N);
  Eigen::MatrixXd J;
  std::vector<Vec3> pts;
  int row = 0;
  for (const auto& ob : data) {
    model.jacobian(res.T_tracker_base_fit, res.values, ob.q, res.estimated, J, &pts);
    const Eigen::MatrixXd Jq = model.joint_jacobian(res.T_tracker_base_fit, res.values, ob.q);
    const Eigen::VectorXd tau = gravity_torque(model.chain(), masses, ob.q);
    for (int m = 0; m < model.n_markers(); ++m) {
      if (!ob.markers[m].allFinite() || row + 3 > n) continue;
      r.segment<3>(row) = pts[m] - ob.markers[m];
      A.middleRows(row, 3) = J.middleRows(3 * m, 3);
      C.middleRows(row, 3) = Jq.middleRows(3 * m, 3) * tau.asDiagonal();
      row += 3;
    }
  }
  r.conservativeResize(row);
  A.conservativeResize(row, p);
  C.conservativeResize(row, N);
}

}  // namespace

ComplianceCheck check_compliance(const CalibrationModel& model, const IdentificationResult& res,
                                 const std::vector<Observation>& data, const std::vector<ChainMass>& masses,
                                 const Adequacy& adequacy) {
  ComplianceCheck c;
  const int N = model.dof();
  c.joints = model.chain().active_joint_names();
  c.compliance = c.compliance_std = Eigen::VectorXd::Zero(N);
  c.identified.assign(N, false);
  c.held_reason.assign(N, "");
  if (!adequacy.tested || masses.empty() || res.n_residuals == 0) return c;
  Eigen::VectorXd r;
  Eigen::MatrixXd A, C;
  stack(model, res, data, masses, r, A, C);
  // What the rigid parameters cannot absorb: C minus its projection on A's range.
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(A.rows(), A.cols());
  const Eigen::MatrixXd Cp = C - Q * (Q.transpose() * C);
  std::vector<int> kept;
  for (int i = 0; i < N; ++i) {
    const double full = C.col(i).norm(), left = Cp.col(i).norm();
    if (!(full > 1e-12 * std::sqrt(static_cast<double>(C.rows()))))
      c.held_reason[i] = "gravity exerts no torque about this joint in these configurations";
    else if (left < 1e-3 * full)
      c.held_reason[i] = "indistinguishable from the geometric parameters in these configurations";
    else
      kept.push_back(i);
  }
  c.tested = true;
  c.n_identified = static_cast<int>(kept.size());
  if (kept.empty()) return c;
  Eigen::MatrixXd K(Cp.rows(), kept.size());
  for (size_t k = 0; k < kept.size(); ++k) K.col(k) = Cp.col(kept[k]);
  const Eigen::VectorXd s = K.colwise().norm().transpose();
  const Eigen::MatrixXd Ks = K * s.cwiseInverse().asDiagonal();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(Ks.transpose() * Ks);
  const Eigen::VectorXd beta = s.cwiseInverse().asDiagonal() * ldlt.solve(-Ks.transpose() * r);
  const Eigen::VectorXd after = r + K * beta;
  const double sigma2 = (adequacy.sigma_mm * 1e-3) * (adequacy.sigma_mm * 1e-3);
  c.chi2_drop = (r.squaredNorm() - after.squaredNorm()) / sigma2;
  c.p_value = boost::math::gamma_q(0.5 * c.n_identified, 0.5 * std::max(0.0, c.chi2_drop));
  const double excess = adequacy.chi2 - adequacy.dof;
  c.excess_explained = excess > 0 ? std::clamp(c.chi2_drop / excess, 0.0, 1.0) : 0.0;
  const int dof_after = std::max(1, static_cast<int>(r.size()) - static_cast<int>(A.cols()) - c.n_identified);
  const double s2_after = after.squaredNorm() / dof_after;
  c.residual_rms_after_mm = 1e3 * std::sqrt(after.squaredNorm() / std::max<Eigen::Index>(1, r.size()));
  const Eigen::MatrixXd cov = s2_after * s.cwiseInverse().asDiagonal() *
                              ldlt.solve(Eigen::MatrixXd::Identity(s.size(), s.size())) * s.cwiseInverse().asDiagonal();
  for (size_t k = 0; k < kept.size(); ++k) {
    c.identified[kept[k]] = true;
    c.compliance[kept[k]] = beta[k];
    c.compliance_std[kept[k]] = std::sqrt(std::max(0.0, cov(k, k)));
  }
  return c;
}

}  // namespace metrobot::calib
