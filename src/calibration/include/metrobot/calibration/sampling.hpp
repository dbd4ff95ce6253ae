#pragma once
// Reachable and task-oriented sampling of configurations (seed, section 2:
// "reachable and task-oriented sampling of the robot workspace").
#include <string>
#include <vector>

#include "metrobot/robot/robot_model.hpp"

namespace metrobot::calib {

struct SamplingOptions {
  /// "random": uniform in the joint limits; "scan": tool pointing at
  /// `scan_center` from a half-sphere of radius `scan_radius_m`, as a 3D scan would.
  std::string sampler = "random";
  /// z of the table plane in the base frame, m (--table-height).
  double table_height_m = 0.0;
  /// Markers and the origins of the links after the second movable joint
  /// stay this far above the table plane, m (--clearance).
  double clearance_m = 0.05;
  bool check_self_collision = true;
  int max_attempts_per_sample = 400;
  Vec3 scan_center_m = Vec3(0.5, 0.0, 0.15);  ///< base frame, m (--scan-center)
  double scan_radius_m = 0.35;                ///< m (--scan-radius)
  double scan_min_elevation_rad = 0.25;       ///< lowest viewing direction above horizontal
  void validate() const;
};

struct SamplingResult {
  std::vector<Eigen::VectorXd> configurations;
  int attempts = 0;
  int rejected_table = 0, rejected_collision = 0, rejected_ik = 0;
  std::string summary() const;
};

/// Draws `n` valid configurations. Throws InputError when fewer than n are
/// found within the attempt budget (the workspace cannot host them).
/// `field` names the option that asked for n (for the message).
SamplingResult sample_configurations(const RobotModel& robot, const KinematicChain& chain,
                                     const std::vector<Vec3>& markers, int n, const SamplingOptions& options, Rng& rng,
                                     const std::string& field = "--candidates");

}  // namespace metrobot::calib
