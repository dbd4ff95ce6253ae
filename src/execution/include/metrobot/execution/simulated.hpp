#pragma once
// Simulated hardware for campaigns: a robot driver that takes realistic time
// and injects faults, and a measurement device that writes one small data file
// per waypoint. Both draw every random event from their own seeded Rng.
#include <atomic>
#include <mutex>
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"
#include "metrobot/execution/device.hpp"
#include "metrobot/execution/driver.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::exec {

/// Duration (s) of a rest-to-rest move of distance d (>= 0) under a
/// trapezoidal velocity profile with peak velocity v and acceleration a:
/// d >= v^2/a: T = d/v + v/a (cruise phase); otherwise T = 2 sqrt(d/a) (triangle).
double trapezoid_duration(double d, double v, double a);

struct SimulatedDriverOptions {
  double time_scale = 1.0;                   ///< wall time / simulated time (1 real time, 0.02 = 50x faster), > 0
  double acceleration_limit_rad_s2 = 10.0;   ///< nominal joint acceleration limit (URDF has none), > 0
  double default_velocity_limit_rad_s = 1.0; ///< used for joints whose URDF velocity limit is 0
  double protective_stop_probability = 0.0;  ///< per move, [0, 1)
  double timeout_probability = 0.0;          ///< per move, [0, 1)
  unsigned long seed = 1;
  void validate() const;  ///< InputError naming the field (driver.*)
};

/// Follows joint paths point to point: every segment is a synchronised
/// rest-to-rest move whose duration is that of the slowest joint
/// (trapezoid_duration under velocity_limit * velocity_scaling and
/// acceleration_limit * acceleration_scaling); the path's duration is the sum.
/// Faults: a protective stop (or a timeout) happens at a random fraction of
/// the move; afterwards moves are refused until recover().
class SimulatedDriver final : public RobotDriver {
 public:
  SimulatedDriver(const KinematicChain& chain, const Eigen::VectorXd& q_start, SimulatedDriverOptions options);
  std::string name() const override { return "simulated"; }
  int dof() const override { return static_cast<int>(vmax_.size()); }
  MoveResult move(const std::vector<Eigen::VectorXd>& path, const MotionLimits& limits) override;
  Eigen::VectorXd joint_state() override;
  void stop() override;
  bool recover(std::string* message) override;

  /// Simulated duration (s, before time_scale) of following `path`.
  double path_duration(const std::vector<Eigen::VectorXd>& path, const MotionLimits& limits) const;
  const Eigen::VectorXd& velocity_limits() const { return vmax_; }
  const SimulatedDriverOptions& options() const { return opt_; }
  /// Moves accepted so far (tests: a refused campaign must not have moved).
  int move_count() const { return moves_.load(); }

 private:
  double segment_duration(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const MotionLimits& limits) const;
  SimulatedDriverOptions opt_;
  Eigen::VectorXd vmax_;
  std::mutex mutex_;
  Eigen::VectorXd q_;
  std::atomic<bool> stop_{false};
  std::atomic<int> moves_{0};
  bool faulted_ = false;
  std::string fault_;
  Rng rng_;
};

struct SimulatedDeviceOptions {
  double settle_time_s = 0.2;        ///< simulated settle time after the robot stops, >= 0
  double measure_time_s = 0.3;       ///< simulated time of one measurement, >= 0
  double failure_probability = 0.0;  ///< per attempt, [0, 1)
  double time_scale = 1.0;           ///< wall time / simulated time, > 0 (the campaign uses driver.time_scale)
  unsigned long seed = 1;
  void validate() const;  ///< InputError naming the field (device.*)
};

/// Writes `wp_NNNNN.json` (campaign id, waypoint, attempt, pose, joints, a
/// fake reading) into request.data_dir atomically (temp name in the same
/// directory, write, fsync, rename, fsync directory) and returns it with its
/// SHA-256. Fails (without writing) with probability failure_probability.
class SimulatedFileDevice final : public MeasurementDevice {
 public:
  explicit SimulatedFileDevice(SimulatedDeviceOptions options);
  std::string name() const override { return "simulated-file"; }
  double settle_time_s() const override { return opt_.settle_time_s * opt_.time_scale; }
  MeasurementReply measure(const MeasurementRequest& request) override;

  /// File name used for a waypoint: wp_00042.json.
  static std::string file_name(int waypoint_id);

 private:
  SimulatedDeviceOptions opt_;
  Rng rng_;
};

/// Atomic, durable write of `content` to dir/name: dir/.name.tmp.PID, write,
/// fsync, rename, fsync(dir). Temp names start with '.' and contain ".tmp."
/// (see is_temp_file_name) so that a resumed campaign can remove leftovers.
void write_file_durable(const std::string& dir, const std::string& name, const std::string& content);
bool is_temp_file_name(const std::string& file_name);

}  // namespace metrobot::exec
