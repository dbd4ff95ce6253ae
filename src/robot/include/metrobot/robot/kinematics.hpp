#pragma once
// Forward kinematics and Jacobians of a KinematicChain. Frames are expressed
// in the chain's base link frame. q in rad (revolute) or m (prismatic).
#include <vector>

#include "metrobot/robot/robot_model.hpp"

namespace metrobot {

using Jacobian6 = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// Motion of one joint: rotation about / translation along its axis.
Iso3 joint_motion(const Joint& j, double q);

/// T_base_tip(q).
Iso3 forward_kinematics(const KinematicChain& chain, const Eigen::VectorXd& q);

/// T_base_link for the child link of every joint of the chain, in chain order.
std::vector<Iso3> link_frames(const KinematicChain& chain, const Eigen::VectorXd& q);

/// Geometric Jacobian of the point `p_tip` (given in the tip frame) and of the
/// tip orientation: rows 0-2 linear velocity of the point, rows 3-5 angular
/// velocity, both in the base frame; column i is joint q[i].
Jacobian6 geometric_jacobian(const KinematicChain& chain, const Eigen::VectorXd& q, const Vec3& p_tip = Vec3::Zero());

/// Central-difference version of geometric_jacobian (for tests and checks).
Jacobian6 numeric_jacobian(const KinematicChain& chain, const Eigen::VectorXd& q, const Vec3& p_tip = Vec3::Zero(),
                           double h = 1e-6);

/// Singularity measures of the Jacobian at q: smallest singular values and
/// Yoshikawa manipulability of the translation and rotation blocks.
struct SingularityMeasures {
  double sigma_min_translation = 0, sigma_min_rotation = 0;
  double manipulability_translation = 0, manipulability_rotation = 0;
  double sigma_min = 0;  ///< of the full 6xN Jacobian
};
SingularityMeasures singularity_measures(const KinematicChain& chain, const Eigen::VectorXd& q);

}  // namespace metrobot
