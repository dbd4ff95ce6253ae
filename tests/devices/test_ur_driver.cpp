// The UR driver (ur_driver.hpp) against the fake UR controller
// (tests/support/fake_ur_controller.cpp, a separate process on loopback
// ports): a 24-waypoint campaign through the runner with a protective stop
// in every fifth move (each waypoint measured exactly once, the joint targets
// the controller received equal to the plan to 1e-6 rad), the protective
// stop left to the user when the config does not allow unlocking, a path
// that does not start at the robot refused without motion, and the bad
// peers: a refused protocol version, an unknown RTDE variable, garbage, a
// closed stream, no data, nobody listening.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fake_ur.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/devices/registry.hpp"
#include "metrobot/devices/simulated_file_device.hpp"
#include "metrobot/devices/ur_driver.hpp"
#include "metrobot/execution/journal.hpp"
#include "metrobot/execution/runner.hpp"
#include "metrobot/robot/robot_model.hpp"
#include "test_util.hpp"

using namespace metrobot;
using namespace metrobot::exec;
using namespace metrobot::dev;
namespace fs = std::filesystem;

namespace {

KinematicChain ur10e() {
  static RobotModel m = RobotModel::from_urdf_file(std::string(METROBOT_DATA_DIR) + "/robots/ur10e.urdf");
  return m.chain("tool0");
}

Eigen::VectorXd start_q() {
  Eigen::VectorXd q(6);
  q << 0, -1.57, 1.57, -1.57, -1.57, 0;
  return q;
}

UrDriverOptions options_of(const testutil::FakeUr& fake) {
  UrDriverOptions o;
  o.rtde_port = fake.port("rtde");
  o.script_port = fake.port("script");
  o.dashboard_port = fake.port("dashboard");
  o.connect_timeout_s = 2;
  o.recover_protective_stops = true;
  o.unlock_timeout_s = 5;
  return o;
}

std::vector<CampaignWaypoint> waypoints(int n) {
  std::vector<CampaignWaypoint> w;
  Eigen::VectorXd prev = start_q();
  for (int i = 0; i < n; ++i) {
    CampaignWaypoint c;
    c.id = i;
    c.q = start_q();
    c.q[0] = -0.6 + 0.05 * i;
    c.q[1] = i % 2 ? -1.4 : -1.7;
    c.q[4] = -1.57 + 0.02 * i;
    c.reachable = true;
    Eigen::VectorXd mid = 0.5 * (prev + c.q);
    c.path = {prev, mid, c.q};
    prev = c.q;
    w.push_back(c);
  }
  return w;
}

SimulatedDeviceOptions fast_device() {
  SimulatedDeviceOptions o;
  o.settle_time_s = 0.05;
  o.measure_time_s = 0.05;
  o.time_scale = 0.1;
  return o;
}

}  // namespace

// The campaign: 24 waypoints, a protective stop injected in every
// fifth move (20 %), unlocked by the driver through the dashboard (the fake
// refuses for 0.3 s after the stop, as a real arm does for 5 s); every
// waypoint reached and measured exactly once; the targets the controller got
// are the plan's path points to 1e-6 rad.
TEST(UrDriver, CampaignWithProtectiveStopsMeasuresEveryWaypointOnce) {
  testutil::FakeUr fake(
      {"--time-scale", "0.1", "--protective-stop-every", "5", "--stop-fraction", "0.4", "--unlock-delay", "0.3"});
  UrDriver driver(ur10e(), options_of(fake));
  EXPECT_EQ(driver.controller_version(), "5.11.1.108");
  EXPECT_LT((driver.joint_state() - start_q()).norm(), 1e-12);
  const auto dir = testutil::temp_dir("ur-campaign");
  SimulatedFileDevice device(fast_device());
  Journal journal(dir);
  journal.append("started", -1);
  ExecutionOptions eo;
  eo.move_retries = 3;
  eo.velocity_scaling = 0.5;
  eo.acceleration_scaling = 0.5;
  const auto wps = waypoints(24);
  const RunSummary s = run_waypoints(wps, driver, device, journal, eo, {"ur", dir, nullptr, {}});
  EXPECT_EQ(s.measured, 24);
  EXPECT_EQ(s.failed, 0);
  EXPECT_FALSE(s.paused);
  std::map<int, int> measured, reached, stops;
  for (const auto& e : journal.events()) {
    if (e.type == "measured") ++measured[e.waypoint];
    if (e.type == "reached") ++reached[e.waypoint];
  }
  for (const auto& w : wps) {
    EXPECT_EQ(measured[w.id], 1) << w.id;
    EXPECT_EQ(reached[w.id], 1) << w.id;
  }
  // Every program's last target is a waypoint's; each waypoint's path points were sent, to 1e-6 rad.
  const auto got = fake.targets();
  std::map<int, std::vector<Eigen::VectorXd>> by_program;
  for (const auto& [p, q] : got) by_program[p].push_back(q);
  const int programs = int(by_program.size());
  std::printf("%d programs for 24 waypoints (%d protective stops), %zu movej targets\n", programs, programs - 24,
              got.size());
  EXPECT_GE(programs, 24 + 24 / 5 - 1);  // the retries after the stops
  size_t w = 0;
  double worst = 0;
  for (const auto& [p, qs] : by_program) {
    while (w < wps.size() && (qs.back() - wps[w].q).cwiseAbs().maxCoeff() > 1e-6) ++w;
    ASSERT_LT(w, wps.size()) << "program " << p << " ends at no waypoint";
    worst = std::max(worst, (qs.back() - wps[w].q).cwiseAbs().maxCoeff());
    if (qs.size() == 2) worst = std::max(worst, (qs[0] - wps[w].path[1]).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT((driver.joint_state() - wps.back().q).cwiseAbs().maxCoeff(), 1e-4);
  fs::remove_all(dir);
}

// A protective stop on the third segment of a five-point path: after the
// unlock the move goes on along the plan from where the arm stopped (the
// next program holds the path's last two points), never straight back to a
// point it had passed.
TEST(UrDriver, RetryAfterAStopMidPathGoesOnAlongThePlan) {
  testutil::FakeUr fake({"--time-scale", "0.1", "--protective-stop-every", "2", "--stop-segment", "3",
                         "--stop-fraction", "0.5", "--unlock-delay", "0.2"});
  UrDriver driver(ur10e(), options_of(fake));
  std::vector<CampaignWaypoint> wps;
  Eigen::VectorXd prev = start_q();
  for (int i = 0; i < 4; ++i) {
    CampaignWaypoint c;
    c.id = i;
    c.reachable = true;
    c.q = prev;
    c.q[0] += 0.4;
    c.q[4] += 0.2;
    for (int k = 0; k <= 4; ++k)
      c.path.push_back(prev + (c.q - prev) * (k / 4.0) + Eigen::VectorXd::Unit(6, 1) * (k % 2 ? 0.05 : 0.0));
    prev = c.q;
    wps.push_back(c);
  }
  const auto dir = testutil::temp_dir("ur-midpath");
  SimulatedFileDevice device(fast_device());
  Journal journal(dir);
  journal.append("started", -1);
  const RunSummary s = run_waypoints(wps, driver, device, journal, {}, {"ur", dir, nullptr, {}});
  EXPECT_EQ(s.measured, 4);
  EXPECT_FALSE(s.paused);
  std::map<int, std::vector<Eigen::VectorXd>> by_program;
  for (const auto& [p, q] : fake.targets()) by_program[p].push_back(q);
  // Every second program was stopped on its third segment; the next program is that waypoint's retry.
  int p = 1, retries = 0;
  for (const auto& w : wps) {
    const auto& first = by_program[p];
    ASSERT_EQ(first.size(), 4u) << "program " << p;  // the plan's path points 1-4
    for (int k = 0; k < 4; ++k) EXPECT_LT((first[size_t(k)] - w.path[size_t(k + 1)]).cwiseAbs().maxCoeff(), 1e-12);
    if (p % 2 == 0) {
      const auto& retry = by_program[p + 1];
      ASSERT_EQ(retry.size(), 2u) << "the retry after program " << p;
      EXPECT_LT((retry[0] - w.path[3]).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((retry[1] - w.path[4]).cwiseAbs().maxCoeff(), 1e-12);
      ++p, ++retries;
    }
    ++p;
  }
  EXPECT_EQ(retries, 3);
  EXPECT_EQ(int(by_program.size()), p - 1);
  fs::remove_all(dir);
}

// Without recover_protective_stops the driver leaves the stop to a person:
// recover() is false with the reason, and the runner pauses the campaign
// rather than failing every waypoint after it.
TEST(UrDriver, ProtectiveStopIsTheUsersWhenTheConfigSaysSo) {
  testutil::FakeUr fake({"--time-scale", "0.1", "--protective-stop-every", "3", "--stop-fraction", "0.3"});
  UrDriverOptions o = options_of(fake);
  o.recover_protective_stops = false;
  UrDriver driver(ur10e(), o);
  const auto dir = testutil::temp_dir("ur-user-stop");
  SimulatedFileDevice device(fast_device());
  Journal journal(dir);
  journal.append("started", -1);
  const auto wps = waypoints(6);
  const RunSummary s = run_waypoints(wps, driver, device, journal, {}, {"ur", dir, nullptr, {}});
  EXPECT_TRUE(s.paused);
  EXPECT_EQ(s.measured, 2);
  EXPECT_EQ(s.failed, 0);
  std::string reason;
  for (const auto& e : journal.events())
    if (e.type == "paused") reason = e.payload.value("reason", "");
  EXPECT_NE(reason.find("PROTECTIVE_STOP"), std::string::npos) << reason;
  EXPECT_NE(reason.find("recover_protective_stops"), std::string::npos) << reason;
  std::string why;
  EXPECT_FALSE(driver.recover(&why));
  const MoveResult again = driver.move({driver.joint_state(), wps[2].q}, {});
  EXPECT_EQ(again.status, MoveStatus::ProtectiveStop);  // nothing moves until someone clears it
  EXPECT_EQ(fake.targets().size(), 3u * 2u);            // three programs of two movej each, none after the stop
  fs::remove_all(dir);
}

// A path that does not start where the robot is would be motion nobody
// planned: refused, nothing sent to the controller.
TEST(UrDriver, PathNotStartingAtTheRobotIsRefusedWithoutMotion) {
  testutil::FakeUr fake({"--time-scale", "0.1"});
  UrDriver driver(ur10e(), options_of(fake));
  Eigen::VectorXd elsewhere = start_q(), beyond = start_q();
  elsewhere[2] += 0.05;
  beyond[2] += 0.1;
  const MoveResult r = driver.move({elsewhere, beyond}, {});
  EXPECT_EQ(r.status, MoveStatus::Error);
  EXPECT_NE(r.message.find("not moved"), std::string::npos) << r.message;
  EXPECT_TRUE(fake.targets().empty());
  EXPECT_LT((driver.joint_state() - start_q()).norm(), 1e-12);
  // The move program itself: one movej per point after the first, 17 digits.
  const std::string p = driver.move_program({start_q(), elsewhere}, {});
  EXPECT_EQ(p.rfind("def metrobot_move():\n  movej([0, -1.5700000000000001, 1.6200000000000001", 0), 0u) << p;
  EXPECT_NE(p.find("\nend\n"), std::string::npos);
}

// A resumed campaign: the robot stopped (or finished) somewhere on the
// planned path; the move goes on from there along the plan, and a robot off
// the path is not moved.
TEST(UrDriver, RemainingPathFollowsThePlanFromWhereTheRobotIs) {
  Eigen::VectorXd a = start_q(), b = start_q(), c = start_q();
  b[0] += 0.4;
  c[0] += 0.4, c[1] += 0.3;
  const std::vector<Eigen::VectorXd> path = {a, b, c};
  EXPECT_EQ(remaining_path(path, a, 1e-3).size(), 3u);
  const Eigen::VectorXd mid = 0.5 * (b + c);
  auto r = remaining_path(path, mid, 1e-3);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_LT((r[0] - mid).norm(), 1e-15);
  EXPECT_LT((r[1] - c).norm(), 1e-15);
  r = remaining_path(path, c, 1e-3);  // already there: a zero move to the target
  ASSERT_EQ(r.size(), 2u);
  EXPECT_LT((r[1] - c).norm(), 1e-15);
  Eigen::VectorXd off = mid;
  off[3] += 0.01;
  EXPECT_TRUE(remaining_path(path, off, 1e-3).empty());
}

// A program the controller does not run (a URScript error on the pendant):
// the move ends within about a second (a Timeout, stopj sent), not at the
// move's timeout; a second one in a row and recover() gives up, so that a
// campaign pauses instead of failing every waypoint.
TEST(UrDriver, ProgramTheControllerDoesNotRunEndsWithinASecondAndTwiceIsNotRecovered) {
  testutil::FakeUr fake({"--time-scale", "0.1", "--ignore-programs"});
  UrDriver driver(ur10e(), options_of(fake));
  const auto wps = waypoints(1);
  MoveResult r = driver.move(wps[0].path, {});
  EXPECT_EQ(r.status, MoveStatus::Timeout);
  EXPECT_NE(r.message.find("did not run the move program within 1 s"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("stopj sent"), std::string::npos) << r.message;
  EXPECT_LT(r.duration_s, 3.0);
  EXPECT_LT((driver.joint_state() - start_q()).norm(), 1e-12);
  std::string why;
  EXPECT_TRUE(driver.recover(&why)) << why;  // once may be a late start
  r = driver.move(wps[0].path, {});
  EXPECT_EQ(r.status, MoveStatus::Timeout);
  EXPECT_FALSE(driver.recover(&why));
  EXPECT_NE(why.find("ran none of the last 2 move programs"), std::string::npos) << why;
}

// A controller that starts programs late: within program_start_timeout_s it
// is simply waited for; beyond it the program is replaced by stopj before it
// ever runs and the runner's retry measures the waypoint, once.
TEST(UrDriver, LateStartsAreWaitedForOrStoppedAndRetried) {
  for (const double late : {0.4, 1.6}) {
    testutil::FakeUr fake({"--time-scale", "0.1", "--late-start", std::to_string(late), "--late-start-every", "3"});
    UrDriver driver(ur10e(), options_of(fake));
    const auto dir = testutil::temp_dir("ur-late");
    SimulatedFileDevice device(fast_device());
    Journal journal(dir);
    journal.append("started", -1);
    const auto wps = waypoints(7);
    const RunSummary s = run_waypoints(wps, driver, device, journal, {}, {"ur", dir, nullptr, {}});
    EXPECT_EQ(s.measured, 7) << late;
    EXPECT_EQ(s.failed, 0) << late;
    EXPECT_FALSE(s.paused) << late;
    int retried = 0;
    std::map<int, int> measured;
    for (const auto& e : journal.events()) {
      if (e.type == "measured") ++measured[e.waypoint];
      if (e.type == "reached") retried += e.payload["attempts"].get<int>() > 1;
    }
    for (const auto& w : wps) EXPECT_EQ(measured[w.id], 1) << w.id;
    // 0.4 s: programs 3 and 6 start late and are waited for. 1.6 s: programs 3, 6 and 9 (the retries count)
    // are stopped before they run, and each retry (the next program, not late) moves the arm.
    EXPECT_EQ(retried, late < 1 ? 0 : 3) << late;
    std::set<int> programs;
    for (const auto& [p, q] : fake.targets()) programs.insert(p);
    EXPECT_EQ(int(programs.size()), late < 1 ? 7 : 10) << late;
    EXPECT_LT((driver.joint_state() - wps.back().q).cwiseAbs().maxCoeff(), 1e-4);
    fs::remove_all(dir);
  }
}

// Bad peers when connecting: an InputError naming the driver, the port and
// what the controller said.
TEST(UrDriver, BadPeersAreClearErrorsWhenConnecting) {
  auto refused = [](std::vector<std::string> args, const std::string& want) {
    testutil::FakeUr fake(args);
    UrDriverOptions o = options_of(fake);
    o.data_timeout_s = 0.3;
    try {
      UrDriver d(ur10e(), o);
      ADD_FAILURE() << "connected despite " << want;
    } catch (const InputError& e) {
      std::printf("%s\n", e.what());
      EXPECT_EQ(e.field(), "driver");
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("127.0.0.1:"), std::string::npos) << e.what();
    }
  };
  refused({"--refuse-version"}, "refused RTDE protocol version 2");
  refused({"--not-found", "actual_qd"}, "'actual_qd' (NOT_FOUND)");
  refused({"--no-data"}, "no RTDE data");
  refused({"--close-after", "0"}, "closed the connection");
  refused({"--garbage-after", "0"}, "garbage");
  refused({"--local-mode"}, "Remote Control");
  // Nobody listening.
  UrDriverOptions o;
  o.rtde_port = 1;  // nothing listens on port 1 here
  o.connect_timeout_s = 1;
  try {
    UrDriver d(ur10e(), o);
    ADD_FAILURE() << "connected to nothing";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:1"), std::string::npos) << e.what();
  }
}

// A controller that stops answering during a campaign: the move ends with
// Error naming it, the driver cannot recover, and the campaign pauses (a
// resume goes on from there) with what was measured kept in the journal.
TEST(UrDriver, StreamThatClosesMidCampaignPausesTheCampaign) {
  testutil::FakeUr fake({"--time-scale", "0.1", "--close-after", "150"});
  UrDriverOptions o = options_of(fake);
  o.data_timeout_s = 0.5;
  UrDriver driver(ur10e(), o);
  const auto dir = testutil::temp_dir("ur-closed");
  SimulatedFileDevice device(fast_device());
  Journal journal(dir);
  journal.append("started", -1);
  const auto wps = waypoints(24);
  const RunSummary s = run_waypoints(wps, driver, device, journal, {}, {"ur", dir, nullptr, {}});
  EXPECT_TRUE(s.paused);
  EXPECT_GT(s.measured, 0);
  EXPECT_EQ(s.failed, 0);
  EXPECT_EQ(s.remaining, 24 - s.measured);
  std::string reason;
  for (const auto& e : journal.events())
    if (e.type == "paused") reason = e.payload.value("reason", "");
  std::printf("paused after %d of 24: %s\n", s.measured, reason.c_str());
  EXPECT_NE(reason.find("closed the connection"), std::string::npos) << reason;
  EXPECT_NE(reason.find("127.0.0.1:"), std::string::npos) << reason;
  fs::remove_all(dir);
}

// The registry makes it from a `driver:` section and checks the keys.
TEST(UrDriver, RegistryReadsTheDriverSection) {
  EXPECT_EQ(driver_type_from_string("ur"), DriverType::Ur);
  DriverConfig c;
  c.source = "campaign.yaml";
  c.section = {{"host", "10.0.0.5"}, {"rtde_port", 30004}, {"recover_protective_stops", true}};
  EXPECT_NO_THROW(check_driver_config(DriverType::Ur, c));
  const auto j = effective_driver_config(DriverType::Ur, c);
  EXPECT_EQ(j["type"], "ur");
  EXPECT_EQ(j["host"], "10.0.0.5");
  EXPECT_EQ(j["dashboard_port"], 29999);
  EXPECT_TRUE(j["recover_protective_stops"].get<bool>());
  c.section = {{"rtde_port", 70000}};
  try {
    check_driver_config(DriverType::Ur, c);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "driver.rtde_port");
    EXPECT_EQ(e.file(), "campaign.yaml");
  }
  c.section = {{"hots", "10.0.0.5"}};
  EXPECT_THROW(check_driver_config(DriverType::Ur, c), InputError);
}
