#pragma once
// Static gravity loads of a serial chain: the generalised force that gravity
// exerts at each joint (for joint compliance: deflection = torque /
// stiffness). Frames: the chain's base link frame, gravity along -z of it
// unless given. Units: kg, m, N, N m.
#include <vector>

#include "metrobot/robot/robot_model.hpp"

namespace metrobot {

/// Standard gravity, m/s^2.
inline constexpr double kStandardGravity = 9.80665;

/// A point mass carried by a link of a chain.
struct ChainMass {
  int joint = -1;             ///< index into KinematicChain::joints: the mass rides on that joint's child link
  double mass_kg = 0;         ///< >= 0
  Vec3 com_m = Vec3::Zero();  ///< centre of mass in that link's frame
};

/// Generalised gravity force at q, one entry per active joint (N m for a
/// revolute joint, N for a prismatic one): tau_i = sum over the masses
/// carried by joint i of (J_i(p))^T m g, i.e. for a revolute joint
/// a_i . ((p - o_i) x m g) with a_i, o_i its axis and origin in the base
/// frame. Positive tau_i turns joint i in its positive direction (the way
/// the links sag), so an elastic joint settles at q + tau / k.
Eigen::VectorXd gravity_torque(const KinematicChain& chain, const std::vector<ChainMass>& masses,
                               const Eigen::VectorXd& q, const Vec3& g_base = Vec3(0, 0, -kStandardGravity));

}  // namespace metrobot
