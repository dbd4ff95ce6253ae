#pragma once
// Universal Robots driver (CB3 and e-Series, issue 13.1), over the
// controller's documented public interfaces only:
//  - state from RTDE (TCP 30004, protocol version 2, big-endian packages:
//    uint16 size including the 3-byte header, uint8 type): the version
//    request `V`, the controller version `v`, text messages `M`, the output
//    recipe `O` (a frequency and a comma-separated variable list; the reply
//    names each variable's type, NOT_FOUND for an unknown one), start `S`,
//    pause `P` and the data packages `U`. Subscribed: timestamp, actual_q,
//    actual_qd, actual_TCP_pose, robot_mode, safety_mode, runtime_state,
//    read by a thread that keeps the latest state;
//  - motion as one URScript program per move on the secondary client
//    interface (TCP 30002): `def metrobot_move():` with one movej per path
//    point (joint targets to 17 significant digits, a and v from the URDF's
//    velocity limits and MotionLimits) and `end`; the move is done when
//    actual_q is within `joint_tolerance_rad` of the last point, actual_qd
//    below `velocity_tolerance_rad_s` and runtime_state stopped; stop() sends
//    `stopj(a)`;
//  - the dashboard server (TCP 29999, one line per command): `is in remote
//    control` when connecting (an e-Series in Local mode runs no external
//    program: refused), `close safety popup`, `unlock protective stop`. A move program the controller has not started
//    `program_start_timeout_s` after it was sent (a late start) is replaced by stopj and the move ends in
//    MoveStatus::Timeout, which the runner retries; two such programs in a row and recover() returns false
//    (the controller runs none), so the campaign pauses. A protective stop (safety_mode 3) or an
//    emergency stop during a move is MoveStatus::ProtectiveStop; recover() unlocks it (retrying while the controller
//    refuses, it must be 5 s old on a real arm) when `recover_protective_stops` is set, and otherwise returns false
//    with the reason, so that the campaign pauses (exec::run_waypoints). Every other way a move can end short of its
//    target (timeout, stop(), a lost link, a mode change, a program the controller did not run within 1 s) sends stopj
//    first. The reader fails the link after `data_timeout_s` without data, and a move starts from a state received
//    after it was called. It never powers the arm on or releases its brakes (both move it a little): a person does.
// A move never starts from anywhere but the robot's own state: a path whose
// first point is more than `start_tolerance_rad` from actual_q is followed
// from where the robot is when it lies on one of the path's segments (a
// resumed campaign: the controller finished or stopped the move metrobot
// was killed in), and refused otherwise (MoveStatus::Error, nothing sent). Bad peers (a refused protocol version,
// a NOT_FOUND variable, garbage, a closed connection, no data) are an
// InputError naming "driver" and what the controller said when connecting,
// and MoveStatus::Error during a campaign (the runner pauses or fails the
// waypoint; the journal keeps what was measured). Made by
// dev::make_driver("ur") from a `driver:` section (docs/CONFIG.md).
#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/execution/driver.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace metrobot::dev {

struct UrDriverOptions {
  std::string host = "127.0.0.1";
  int rtde_port = 30004, script_port = 30002, dashboard_port = 29999;
  bool recover_protective_stops = false;  ///< let the driver unlock a protective stop itself
  double rtde_frequency_hz = 125;         ///< CB3 125, e-Series up to 500
  double connect_timeout_s = 5;
  double data_timeout_s = 1;                ///< no RTDE data for this long: the controller stopped answering
  double joint_tolerance_rad = 1e-4;        ///< reached: every joint this close to the target
  double velocity_tolerance_rad_s = 1e-3;   ///< and every joint slower than this
  double start_tolerance_rad = 1e-3;        ///< a path must start this close to actual_q
  double acceleration_limit_rad_s2 = 10;    ///< nominal joint acceleration (URDF has none), times the scaling
  double default_velocity_limit_rad_s = 1;  ///< for joints whose URDF velocity limit is 0
  double move_timeout_factor = 3;           ///< timeout: this times the move's nominal duration, plus 2 s
  double unlock_timeout_s = 30;             ///< recover(): keep asking the dashboard this long
  double program_start_timeout_s = 1;       ///< a program not seen running this long after it was sent: stopj, Timeout
  void validate() const;                    ///< InputError naming driver.<field>
  template <class A>
  void serialize(A& a);
  static UrDriverOptions from_json(const nlohmann::json& section, const std::string& source);
  nlohmann::json to_json() const;  ///< every field, with "type": "ur"
};

/// The RTDE guide's names: robot_mode (-1 NO_CONTROLLER, 0 DISCONNECTED, ... 7 RUNNING, 8 UPDATING_FIRMWARE),
/// safety_mode (1 NORMAL, 2 REDUCED, 3 PROTECTIVE_STOP, ... 13 SYSTEM_THREE_POSITION_ENABLING_STOP) and
/// runtime_state (0 STOPPING, 1 STOPPED, 2 PLAYING, 3 PAUSING, 4 PAUSED, 5 RESUMING); "UNKNOWN" otherwise.
const char* ur_robot_mode_name(int mode);
const char* ur_safety_mode_name(int mode);
const char* ur_runtime_state_name(unsigned state);

/// The controller's state as RTDE last reported it.
struct UrState {
  double timestamp_s = 0;
  Eigen::Matrix<double, 6, 1> q = Eigen::Matrix<double, 6, 1>::Zero(), qd = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> tcp = Eigen::Matrix<double, 6, 1>::Zero();
  int robot_mode = -1, safety_mode = 0;
  unsigned runtime_state = 0;
  long packages = 0;  ///< data packages received so far
};

class UrDriver final : public exec::RobotDriver {
 public:
  /// Connects to the three interfaces and starts the RTDE stream; InputError
  /// naming "driver" with the host, the port and what the controller said.
  UrDriver(const KinematicChain& chain, UrDriverOptions options);
  ~UrDriver() override;
  std::string name() const override { return "ur"; }
  int dof() const override { return 6; }
  exec::MoveResult move(const std::vector<Eigen::VectorXd>& path, const exec::MotionLimits& limits) override;
  Eigen::VectorXd joint_state() override;
  void stop() override;
  bool recover(std::string* message) override;

  UrState state() const;
  /// "major.minor.bugfix.build" from `v`, and the RTDE protocol version in use.
  const std::string& controller_version() const { return controller_version_; }
  int protocol_version() const { return 2; }
  /// The URScript program a move sends (tests, `hardware check`).
  std::string move_program(const std::vector<Eigen::VectorXd>& path, const exec::MotionLimits& limits) const;

  struct Link;  ///< the three connections (ur_driver.cpp)

 private:
  void read_loop();
  bool wait_state(UrState& s, long after, double timeout_s, std::string& why);
  bool dashboard(const std::string& command, std::string& reply, std::string& why);
  bool send_script(const std::string& program, std::string& why);
  struct Movej {
    double a, v;  ///< rad/s^2, rad/s
  };
  Movej movej_speed(const exec::MotionLimits& limits) const;
  double nominal_duration(const std::vector<Eigen::VectorXd>& path, const exec::MotionLimits& limits) const;
  UrDriverOptions opt_;
  Eigen::VectorXd vmax_;
  std::unique_ptr<Link> link_;
  std::string controller_version_;
  uint8_t recipe_id_ = 0;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  UrState state_;
  std::string link_error_;  ///< set by the reader when the RTDE link fails
  std::atomic<bool> stop_{false}, closing_{false};
  int unstarted_ = 0;  ///< move programs in a row the controller did not run (recover() gives up at 2)
  std::thread reader_;
};

}  // namespace metrobot::dev
