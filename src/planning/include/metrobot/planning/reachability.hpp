#pragma once
// Reachability of measurement poses: inverse kinematics (multi-start DLS,
// optional free rotation about the sensor axis), joint limits, collisions and
// singularities, with a reason for every unreachable pose.
#include <string>
#include <vector>

#include "metrobot/planning/collision_world.hpp"
#include "metrobot/planning/trajectories.hpp"
#include "metrobot/robot/ik.hpp"

namespace metrobot::plan {

struct ReachabilityOptions {
  Iso3 T_tip_sensor = Iso3::Identity();  ///< sensor (TCP) frame in the tip-link frame
  bool free_rotation = true;             ///< rotation about the sensor axis is free
  int rotation_samples = 12;             ///< tried rotations about the sensor axis
  int solutions_wanted = 3;              ///< valid solutions gathered before choosing the closest
  /// Singularity thresholds: smallest singular value of the translation rows
  /// (m/rad) and of the rotation rows (rad/rad) of the Jacobian at the goal.
  double min_sigma_translation = 0.02;
  double min_sigma_rotation = 0.05;
  IkOptions ik = [] {
    IkOptions o;
    o.restarts = 4;
    return o;
  }();
  void validate() const;
};

enum class Verdict { Reachable, OutOfReach, JointLimits, Collision, Singularity };
const char* to_string(Verdict v);

struct WaypointResult {
  int id = 0;
  Verdict verdict = Verdict::OutOfReach;
  std::string reason;  ///< "" when reachable, else the code and a detail ("collision: link panda_link4 / object wall")
  Eigen::VectorXd q;   ///< chosen configuration (reachable only)
  double sigma_translation = 0, sigma_rotation = 0;  ///< at q
  double clearance_m = 0;                            ///< robot-cell distance at q
};

class ReachabilityChecker {
 public:
  ReachabilityChecker(const KinematicChain& chain, const CollisionWorld& world, const ReachabilityOptions& options);
  /// Checks one pose; among valid solutions picks the one closest to q_prev.
  WaypointResult check(const MeasurementPose& pose, const Eigen::VectorXd& q_prev, Rng& rng) const;

 private:
  KinematicChain chain_, wide_;  // wide_: joint limits widened to +-pi (classifies "limits")
  const CollisionWorld& world_;
  ReachabilityOptions o_;
};

}  // namespace metrobot::plan
