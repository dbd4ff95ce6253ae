#pragma once
// Self-collision of a chain's links using the URDF collision primitives and
// FCL. Pairs that can never be checked meaningfully are allowed: links joined
// by one joint (adjacent) or by fixed joints only, and pairs already touching
// at the reference configuration (as an SRDF "default" entry would).
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "metrobot/robot/robot_model.hpp"

namespace metrobot {

class SelfCollisionChecker {
 public:
  /// `q_reference` (default: zeros clamped to the limits) defines the pairs
  /// allowed because they touch there.
  SelfCollisionChecker(const RobotModel& model, const KinematicChain& chain, const Eigen::VectorXd& q_reference = {});
  ~SelfCollisionChecker();
  SelfCollisionChecker(SelfCollisionChecker&&) noexcept;
  SelfCollisionChecker& operator=(SelfCollisionChecker&&) noexcept;

  /// True if any checked pair of link shapes intersects at q.
  bool in_collision(const Eigen::VectorXd& q) const;
  /// Names of the colliding link pairs at q.
  std::vector<std::pair<std::string, std::string>> colliding_pairs(const Eigen::VectorXd& q) const;
  /// Smallest distance over checked pairs (negative or 0 when colliding), m.
  double min_distance(const Eigen::VectorXd& q) const;
  std::size_t checked_pair_count() const;
  std::size_t shape_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace metrobot
