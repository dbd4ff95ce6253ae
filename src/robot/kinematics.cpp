#include "metrobot/robot/kinematics.hpp"

#include <Eigen/SVD>

namespace metrobot {

Iso3 joint_motion(const Joint& j, double q) {
  Iso3 M = Iso3::Identity();
  switch (j.type) {
    case JointType::Revolute:
    case JointType::Continuous:
      M.linear() = Eigen::AngleAxisd(q, j.axis).toRotationMatrix();
      break;
    case JointType::Prismatic:
      M.translation() = q * j.axis;
      break;
    case JointType::Fixed:
      break;
  }
  return M;
}

std::vector<Iso3> link_frames(const KinematicChain& chain, const Eigen::VectorXd& q) {
  std::vector<Iso3> out;
  out.reserve(chain.joints.size());
  Iso3 T = Iso3::Identity();
  int qi = 0;
  for (const Joint& j : chain.joints) {
    T = T * j.origin;
    if (j.movable()) T = T * joint_motion(j, q[qi++]);
    out.push_back(T);
  }
  return out;
}

Iso3 forward_kinematics(const KinematicChain& chain, const Eigen::VectorXd& q) {
  Iso3 T = Iso3::Identity();
  int qi = 0;
  for (const Joint& j : chain.joints) {
    T = T * j.origin;
    if (j.movable()) T = T * joint_motion(j, q[qi++]);
  }
  return T;
}

Jacobian6 geometric_jacobian(const KinematicChain& chain, const Eigen::VectorXd& q, const Vec3& p_tip) {
  Jacobian6 J(6, chain.dof());
  std::vector<Vec3> axes, origins;
  Iso3 T = Iso3::Identity();
  int qi = 0;
  std::vector<const Joint*> movers;
  for (const Joint& j : chain.joints) {
    T = T * j.origin;
    if (j.movable()) {
      axes.push_back(T.linear() * j.axis);
      origins.push_back(T.translation());
      movers.push_back(&j);
      T = T * joint_motion(j, q[qi++]);
    }
  }
  const Vec3 p = T * p_tip;
  for (int i = 0; i < chain.dof(); ++i) {
    if (movers[i]->type == JointType::Prismatic) {
      J.col(i) << axes[i], Vec3::Zero();
    } else {
      J.col(i) << axes[i].cross(p - origins[i]), axes[i];
    }
  }
  return J;
}

Jacobian6 numeric_jacobian(const KinematicChain& chain, const Eigen::VectorXd& q, const Vec3& p_tip, double h) {
  Jacobian6 J(6, chain.dof());
  for (int i = 0; i < chain.dof(); ++i) {
    Eigen::VectorXd qp = q, qm = q;
    qp[i] += h;
    qm[i] -= h;
    Iso3 Tp = forward_kinematics(chain, qp), Tm = forward_kinematics(chain, qm);
    Vec3 dp = (Tp * p_tip - Tm * p_tip) / (2 * h);
    Vec3 dw = rotation_log(Tp.linear() * Tm.linear().transpose()) / (2 * h);
    J.col(i) << dp, dw;
  }
  return J;
}

SingularityMeasures singularity_measures(const KinematicChain& chain, const Eigen::VectorXd& q) {
  Jacobian6 J = geometric_jacobian(chain, q);
  SingularityMeasures s;
  auto sv = [](const Eigen::MatrixXd& A) { return Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues(); };
  Eigen::VectorXd st = sv(J.topRows(3)), sr = sv(J.bottomRows(3)), sa = sv(J);
  s.sigma_min_translation = st.size() ? st[st.size() - 1] : 0;
  s.sigma_min_rotation = sr.size() ? sr[sr.size() - 1] : 0;
  s.sigma_min = sa.size() >= 6 ? sa[5] : 0;
  s.manipulability_translation = st.prod();
  s.manipulability_rotation = sr.prod();
  return s;
}

}  // namespace metrobot
