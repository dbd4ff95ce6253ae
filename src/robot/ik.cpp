#include "metrobot/robot/ik.hpp"

#include <cmath>

#include <Eigen/Cholesky>

namespace metrobot {
namespace {

IkResult solve_from(const KinematicChain& chain, const Iso3& target, Eigen::VectorXd q, const IkOptions& o) {
  const Eigen::VectorXd lo = chain.lower(), hi = chain.upper();
  const Eigen::VectorXd mid = 0.5 * (lo + hi), span = (hi - lo).cwiseMax(1e-6);
  const int n = chain.dof();
  IkResult r;
  Eigen::Matrix<double, 6, 1> e;
  double lambda = 1e-2;
  auto error_of = [&](const Eigen::VectorXd& qq, Eigen::Matrix<double, 6, 1>& err) {
    Iso3 T = forward_kinematics(chain, qq);
    err.head<3>() = target.translation() - T.translation();
    err.tail<3>() = rotation_log(target.linear() * T.linear().transpose()) * o.rotation_weight_m;
    return err.squaredNorm();
  };
  double cost = error_of(q, e);
  for (int it = 0; it < o.max_iterations; ++it) {
    r.iterations = it;
    if (e.head<3>().norm() < o.position_tolerance_m &&
        e.tail<3>().norm() / o.rotation_weight_m < o.rotation_tolerance_rad)
      break;
    Jacobian6 J = geometric_jacobian(chain, q);
    J.bottomRows(3) *= o.rotation_weight_m;
    Eigen::Matrix<double, 6, 6> A = J * J.transpose();
    bool improved = false;
    for (int tries = 0; tries < 12 && !improved; ++tries) {
      Eigen::Matrix<double, 6, 6> Ad = A;
      Ad.diagonal().array() += lambda + o.damping * 1e-3;
      const auto ldlt = Ad.ldlt();
      const Eigen::VectorXd dq_task = J.transpose() * ldlt.solve(e);
      // First try the step with a null-space pull towards mid-range
      // (redundant arms), then the plain task step.
      for (int variant = (o.centering_gain > 0 && n > 6) ? 0 : 1; variant < 2 && !improved; ++variant) {
        Eigen::VectorXd dq = dq_task;
        if (variant == 0) {
          Eigen::MatrixXd Jp = J.transpose() * ldlt.solve(Eigen::MatrixXd::Identity(6, 6));
          Eigen::MatrixXd Nmat = Eigen::MatrixXd::Identity(n, n) - Jp * J;
          dq += Nmat * (-o.centering_gain * (q - mid).cwiseQuotient(span));
        }
        Eigen::VectorXd qn = (q + dq).cwiseMax(lo).cwiseMin(hi);
        Eigen::Matrix<double, 6, 1> en;
        double cn = error_of(qn, en);
        if (cn < cost) {
          q = qn;
          e = en;
          cost = cn;
          lambda = std::max(lambda * 0.3, 1e-9);
          improved = true;
        }
      }
      if (!improved) lambda *= 10;
    }
    if (!improved) break;
  }
  r.q = q;
  r.position_error_m = e.head<3>().norm();
  r.rotation_error_rad = e.tail<3>().norm() / o.rotation_weight_m;
  r.status = (r.position_error_m < o.position_tolerance_m * 10 && r.rotation_error_rad < o.rotation_tolerance_rad * 10)
                 ? IkStatus::Converged
                 : IkStatus::NotConverged;
  return r;
}

}  // namespace

IkResult solve_ik(const KinematicChain& chain, const Iso3& target, const Eigen::VectorXd& q_seed, Rng& rng,
                  const IkOptions& o) {
  const Eigen::VectorXd lo = chain.lower(), hi = chain.upper();
  IkResult best;
  best.q = q_seed;
  double best_dist = INFINITY, best_err = INFINITY;
  int converged = 0;
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int s = 0; s <= o.restarts; ++s) {
    Eigen::VectorXd q0(chain.dof());
    if (s == 0) {
      q0 = q_seed.cwiseMax(lo).cwiseMin(hi);
    } else {
      for (int i = 0; i < chain.dof(); ++i) q0[i] = lo[i] + U(rng) * (hi[i] - lo[i]);
    }
    IkResult r = solve_from(chain, target, q0, o);
    if (r.status == IkStatus::Converged) {
      double d = (r.q - q_seed).norm();
      if (best.status != IkStatus::Converged || d < best_dist) {
        best = r;
        best_dist = d;
      }
      if (s == 0 || ++converged >= 3) break;  // the seed itself converged: closest by construction
    } else if (best.status != IkStatus::Converged) {
      double err = r.position_error_m + r.rotation_error_rad * o.rotation_weight_m;
      if (err < best_err) {
        best = r;
        best_err = err;
      }
    }
  }
  return best;
}

}  // namespace metrobot
