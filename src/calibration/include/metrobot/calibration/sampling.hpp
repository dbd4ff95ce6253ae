#pragma once
// Reachable and task-oriented sampling of configurations (seed, section 2:
// "reachable and task-oriented sampling of the robot workspace").
#include <string>
#include <utility>
#include <vector>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::calib {

/// Random: uniform in the joint limits; Scan: tool pointing at
/// `scan_center_m` from a half-sphere of radius `scan_radius_m`, as a 3D scan would.
enum class Sampler { Random, Scan };
/// "random", "scan".
const char* to_string(Sampler s);
/// InputError naming `field` (line 0), listing the names with a did-you-mean,
/// for a name that is not one of them.
Sampler sampler_from_string(const std::string& name, const std::string& field = "sampler");

struct SamplingOptions {
  Sampler sampler = Sampler::Random;
  /// z of the table plane in the base frame, m.
  double table_height_m = 0.0;
  /// Markers and the origins of the links after the second movable joint
  /// stay this far above the table plane, m.
  double clearance_m = 0.05;
  bool check_self_collision = true;
  int max_attempts_per_sample = 400;
  Vec3 scan_center_m = Vec3(0.5, 0.0, 0.15);  ///< base frame, m
  double scan_radius_m = 0.35;                ///< m
  double scan_min_elevation_rad = 0.25;       ///< lowest viewing direction above horizontal
  /// InputError naming the field (table_height_m, clearance_m, scan_center_m, ...).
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
/// `field` names the setting that asked for n (for the message).
SamplingResult sample_configurations(const RobotModel& robot, const KinematicChain& chain,
                                     const std::vector<Vec3>& markers, int n, const SamplingOptions& options, Rng& rng,
                                     const std::string& field = "candidates");

}  // namespace metrobot::calib

namespace metrobot::config {
template <>
struct EnumNames<calib::Sampler> {
  static constexpr std::pair<calib::Sampler, const char*> names[] = {{calib::Sampler::Random, "random"},
                                                                     {calib::Sampler::Scan, "scan"}};
};
}  // namespace metrobot::config
