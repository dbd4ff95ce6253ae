// Simulated driver (timing against the trapezoid formula, stop(), protective
// stop + recover, joint state following the motion) and simulated file device.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/devices/simulated_driver.hpp"
#include "metrobot/devices/simulated_file_device.hpp"
#include "metrobot/robot/robot_model.hpp"
#include "test_util.hpp"

using namespace metrobot;
using namespace metrobot::exec;
using namespace metrobot::dev;
namespace fs = std::filesystem;

namespace {
using testutil::home;
using testutil::panda;
double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
// Independent formula: rest-to-rest, peak velocity v, acceleration a.
double trapezoid(double d, double v, double a) {
  const double t_acc = v / a, d_acc = v * t_acc;  // accelerate + decelerate distance
  if (d >= d_acc) return 2 * t_acc + (d - d_acc) / v;
  return 2 * std::sqrt(d / a);
}
}  // namespace

TEST(SimulatedDriver, TrapezoidDurationMatchesTheFormula) {
  EXPECT_NEAR(trapezoid_duration(1.0, 0.5, 1.0), 2.5, 1e-12);                 // cruise: 1/0.5 + 0.5/1
  EXPECT_NEAR(trapezoid_duration(0.1, 1.0, 1.0), 2 * std::sqrt(0.1), 1e-12);  // triangle
  EXPECT_NEAR(trapezoid_duration(-0.1, 1.0, 1.0), 2 * std::sqrt(0.1), 1e-12);
  EXPECT_EQ(trapezoid_duration(0.0, 1.0, 1.0), 0.0);
  // continuous at the switch d = v^2/a
  EXPECT_NEAR(trapezoid_duration(1.0 - 1e-12, 1.0, 1.0), trapezoid_duration(1.0 + 1e-12, 1.0, 1.0), 1e-6);
}

TEST(SimulatedDriver, MoveTakesTheTrapezoidTimeOfTheSlowestJoint) {
  const auto chain = panda();
  SimulatedDriverOptions o;
  o.time_scale = 0.1;
  o.acceleration_limit_rad_s2 = 10;
  SimulatedDriver d(chain, home(), o);
  const MotionLimits lim{0.3, 0.4};
  Eigen::VectorXd mid = home(), goal = home();
  mid[0] += 1.2;   // joint 1: 2.175 rad/s URDF limit
  mid[4] -= 0.05;  // small move of joint 5
  goal = mid;
  goal[6] += 2.0;  // joint 7: 2.61 rad/s
  double expected = 0;
  {
    double t1 = 0, t2 = 0;
    for (int i = 0; i < 7; ++i) {
      const double v = chain.joints[chain.active[i]].velocity * lim.velocity_scaling, a = 10 * lim.acceleration_scaling;
      t1 = std::max(t1, trapezoid(std::abs(mid[i] - home()[i]), v, a));
      t2 = std::max(t2, trapezoid(std::abs(goal[i] - mid[i]), v, a));
    }
    expected = t1 + t2;
  }
  EXPECT_NEAR(d.path_duration({home(), mid, goal}, lim), expected, 1e-9);
  EXPECT_GT(expected, 2.0);  // a realistic move, not a jump
  const double t0 = now_s();
  const auto r = d.move({home(), mid, goal}, lim);
  const double wall = now_s() - t0;
  ASSERT_EQ(r.status, MoveStatus::Reached) << r.message;
  // Simulated time is honoured (tolerances leave room for a loaded CI machine).
  EXPECT_NEAR(wall, expected * o.time_scale, 0.1 + 0.05 * expected * o.time_scale);
  EXPECT_NEAR(r.duration_s, wall, 0.05);
  EXPECT_LT((d.joint_state() - goal).norm(), 1e-12);
  EXPECT_LT((r.q_final - goal).norm(), 1e-12);
}

TEST(SimulatedDriver, JointStateFollowsTheMotionAndStopInterrupts) {
  const auto chain = panda();
  SimulatedDriverOptions o;
  o.time_scale = 0.5;
  SimulatedDriver d(chain, home(), o);
  Eigen::VectorXd goal = home();
  goal[0] += 2.5;
  const MotionLimits lim{0.3, 0.3};
  const double full = d.path_duration({home(), goal}, lim) * o.time_scale;
  ASSERT_GT(full, 1.5);
  Eigen::VectorXd seen_mid;
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    seen_mid = d.joint_state();
    d.stop();
  });
  const double t0 = now_s();
  const auto r = d.move({home(), goal}, lim);
  const double wall = now_s() - t0;
  t.join();
  EXPECT_EQ(r.status, MoveStatus::Stopped);
  EXPECT_LT(wall, 1.0);                      // stopped at ~0.4 s, not after the full move (> 1.5 s)
  EXPECT_GT(seen_mid[0], home()[0] + 0.01);  // it was moving
  EXPECT_LT(seen_mid[0], goal[0] - 0.5);
  EXPECT_GE(d.joint_state()[0], seen_mid[0]);
  EXPECT_LT(d.joint_state()[0], goal[0]);
  for (int i = 1; i < 7; ++i) EXPECT_DOUBLE_EQ(d.joint_state()[i], home()[i]);  // only joint 1 moves
  // the next move starts from where it stopped and completes
  const auto r2 = d.move({d.joint_state(), goal}, {1.0, 1.0});
  EXPECT_EQ(r2.status, MoveStatus::Reached);
  EXPECT_LT((d.joint_state() - goal).norm(), 1e-12);
}

TEST(SimulatedDriver, ProtectiveStopRefusesMovesUntilRecover) {
  const auto chain = panda();
  SimulatedDriverOptions o;
  o.time_scale = 0.01;
  o.protective_stop_probability = 0.5;
  o.seed = 11;
  SimulatedDriver d(chain, home(), o);
  Eigen::VectorXd a = home(), b = home();
  b[1] += 0.5;
  int stops = 0, reached = 0;
  for (int i = 0; i < 40; ++i) {
    const Eigen::VectorXd target = i % 2 ? a : b;
    auto r = d.move({d.joint_state(), target}, {0.5, 0.5});
    if (r.status == MoveStatus::ProtectiveStop) {
      ++stops;
      // stopped part-way, and refuses to move until recovered
      EXPECT_GT((d.joint_state() - target).norm(), 0.0);
      auto refused = d.move({d.joint_state(), target}, {0.5, 0.5});
      EXPECT_EQ(refused.status, MoveStatus::Error);
      EXPECT_NE(refused.message.find("recover"), std::string::npos);
      std::string msg;
      EXPECT_TRUE(d.recover(&msg));
      EXPECT_NE(msg.find("protective stop"), std::string::npos);
    } else {
      ASSERT_EQ(r.status, MoveStatus::Reached);
      ++reached;
      EXPECT_LT((d.joint_state() - target).norm(), 1e-12);
    }
  }
  EXPECT_GT(stops, 8);  // about half of the ~40 non-refused moves
  EXPECT_GT(reached, 8);
}

TEST(SimulatedDriver, TimeoutFaultAndValidation) {
  const auto chain = panda();
  SimulatedDriverOptions o;
  o.time_scale = 0.01;
  o.timeout_probability = 0.999;
  SimulatedDriver d(chain, home(), o);
  Eigen::VectorXd b = home();
  b[2] += 0.3;
  EXPECT_EQ(d.move({home(), b}, {0.5, 0.5}).status, MoveStatus::Timeout);
  EXPECT_TRUE(d.recover(nullptr));
  EXPECT_EQ(d.move({home(), Eigen::VectorXd::Zero(3)}, {0.5, 0.5}).status, MoveStatus::Error);  // wrong size
  SimulatedDriverOptions bad;
  bad.protective_stop_probability = 1.0;
  EXPECT_THROW(bad.validate(), InputError);
  bad = {};
  bad.time_scale = -1;
  EXPECT_THROW(bad.validate(), InputError);
}

TEST(ExecutionSimulatedDevice, WritesOneDurableFilePerWaypointWithItsChecksum) {
  const auto dir = testutil::temp_dir("device");
  SimulatedDeviceOptions o;
  o.measure_time_s = 0.2;
  o.settle_time_s = 0.4;
  o.time_scale = 0.1;
  SimulatedFileDevice dev(o);
  EXPECT_NEAR(dev.settle_time_s(), 0.04, 1e-12);
  MeasurementRequest req;
  req.campaign_id = "c1";
  req.waypoint_id = 42;
  req.q = home();
  req.T_base_tool.translation() << 0.3, 0.4, 0.0;
  req.data_dir = dir;
  const double t0 = now_s();
  auto r = dev.measure(req);
  EXPECT_GE(now_s() - t0, 0.02 - 1e-3);
  ASSERT_EQ(r.status, MeasureStatus::Ok) << r.message;
  ASSERT_EQ(r.files.size(), 1u);
  EXPECT_EQ(r.files[0].path, "wp_00042.json");
  EXPECT_EQ(r.files[0].sha256, testutil::sha256sum(dir + "/wp_00042.json"));
  const auto j = nlohmann::json::parse(testutil::slurp(dir + "/wp_00042.json"));
  EXPECT_EQ(j["campaign_id"], "c1");
  EXPECT_EQ(j["waypoint"], 42);
  EXPECT_EQ(j["attempt"], 1);
  EXPECT_NEAR(j["reading"]["range_m"].get<double>(), 0.5, 1e-3);
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    ++n;
    EXPECT_FALSE(is_temp_file_name(e.path().filename().string()));
  }
  EXPECT_EQ(n, 1);
  // a second measurement overwrites the same file atomically
  req.attempt = 2;
  r = dev.measure(req);
  ASSERT_EQ(r.status, MeasureStatus::Ok);
  EXPECT_EQ(nlohmann::json::parse(testutil::slurp(dir + "/wp_00042.json"))["attempt"], 2);
  EXPECT_EQ(sha256_file(dir + "/wp_00042.json"), r.files[0].sha256);
  fs::remove_all(dir);
}

TEST(ExecutionSimulatedDevice, SeededFailures) {
  const auto dir = testutil::temp_dir("device");
  SimulatedDeviceOptions o;
  o.measure_time_s = 0;
  o.failure_probability = 0.3;
  o.seed = 5;
  auto count = [&] {
    SimulatedFileDevice dev(o);
    MeasurementRequest req;
    req.data_dir = dir;
    req.q = home();
    int failed = 0;
    for (int i = 0; i < 200; ++i) {
      req.waypoint_id = i;
      failed += dev.measure(req).status == MeasureStatus::Failed;
    }
    return failed;
  };
  const int a = count(), b = count();
  EXPECT_EQ(a, b);  // deterministic from the seed
  EXPECT_GT(a, 35);
  EXPECT_LT(a, 85);
  EXPECT_TRUE(is_temp_file_name(".wp_00001.json.tmp.123"));
  EXPECT_FALSE(is_temp_file_name("wp_00001.json"));
  fs::remove_all(dir);
}
