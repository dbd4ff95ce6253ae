// Campaign runner with the simulated driver and scripted devices: every
// waypoint measured once with correct checksums, unreachable ones skipped,
// failures retried then `failed` without stopping the campaign, stop flag ->
// paused and a resume completes the rest.
#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "metrobot/core/hash.hpp"
#include "metrobot/devices/simulated_driver.hpp"
#include "metrobot/devices/simulated_file_device.hpp"
#include "metrobot/execution/journal.hpp"
#include "metrobot/execution/runner.hpp"
#include "metrobot/robot/robot_model.hpp"
#include "test_util.hpp"

using namespace metrobot;
using namespace metrobot::exec;
using namespace metrobot::dev;
namespace fs = std::filesystem;

namespace {
using testutil::home;
using testutil::panda;
std::vector<CampaignWaypoint> waypoints(int n, std::vector<int> unreachable = {}) {
  std::vector<CampaignWaypoint> w;
  Eigen::VectorXd prev = home();
  for (int i = 0; i < n; ++i) {
    CampaignWaypoint c;
    c.id = i;
    c.q = home();
    c.q[0] = -1.0 + 0.1 * i;
    c.q[1] = i % 2 ? 0.2 : -0.2;
    c.T_base_tool.translation() << 0.5, 0.01 * i, 0.3;
    if (std::find(unreachable.begin(), unreachable.end(), i) != unreachable.end()) {
      c.reachable = false;
      c.reason = "collision: tool with table";
    } else {
      c.reachable = true;
      c.path = {prev, c.q};
      prev = c.q;
    }
    w.push_back(c);
  }
  return w;
}

/// Wraps the simulated file device with scripted failures and a hook.
class ScriptedDevice : public MeasurementDevice {
 public:
  explicit ScriptedDevice(SimulatedDeviceOptions o) : inner_(o) {}
  std::string name() const override { return "scripted"; }
  MeasurementReply measure(const MeasurementRequest& r) override {
    ++calls[r.waypoint_id];
    if (hook) hook(r);
    auto it = fail_first.find(r.waypoint_id);
    if (it != fail_first.end() && r.attempt <= it->second) return {MeasureStatus::Timeout, {}, {}, "scripted timeout"};
    if (lost_from >= 0 && r.waypoint_id >= lost_from) return {MeasureStatus::Lost, {}, {}, "no frames for 1.0 s"};
    auto reply = inner_.measure(r);
    if (bad_checksum.count(r.waypoint_id)) reply.files[0].sha256 = std::string(64, '0');
    return reply;
  }
  std::map<int, int> fail_first;  ///< waypoint -> number of failing attempts
  std::set<int> bad_checksum;
  int lost_from = -1;  ///< from this waypoint on, the device is lost
  std::map<int, int> calls;
  std::function<void(const MeasurementRequest&)> hook;

 private:
  SimulatedFileDevice inner_;
};

SimulatedDeviceOptions fast_device() {
  SimulatedDeviceOptions o;
  o.settle_time_s = 0.1;
  o.measure_time_s = 0.1;
  o.time_scale = 0.01;
  return o;
}
SimulatedDriverOptions fast_driver() {
  SimulatedDriverOptions o;
  o.time_scale = 0.01;
  return o;
}
int count_events(const Journal& j, const std::string& type, int w) {
  int n = 0;
  for (const auto& e : j.events()) n += e.type == type && e.waypoint == w;
  return n;
}
}  // namespace

TEST(Runner, MeasuresEveryWaypointOnceWithCorrectChecksums) {
  const auto dir = testutil::temp_dir("runner");
  SimulatedDriver driver(panda(), home(), fast_driver());
  ScriptedDevice dev(fast_device());
  Journal journal(dir);
  journal.append("started", -1);
  RunnerContext ctx{"c", dir, nullptr, {}};
  int progress_calls = 0;
  ctx.on_progress = [&](int, int total) {
    ++progress_calls;
    EXPECT_EQ(total, 8);
  };
  const auto wps = waypoints(8);
  const auto s = run_waypoints(wps, driver, dev, journal, {}, ctx);
  EXPECT_EQ(s.measured, 8);
  EXPECT_EQ(s.failed, 0);
  EXPECT_EQ(s.remaining, 0);
  EXPECT_FALSE(s.paused);
  EXPECT_EQ(progress_calls, 8);
  EXPECT_EQ(journal.events().back().type, "finished");
  for (const auto& w : wps) {
    EXPECT_EQ(count_events(journal, "measured", w.id), 1);
    EXPECT_EQ(count_events(journal, "reached", w.id), 1);
    EXPECT_EQ(dev.calls[w.id], 1);
  }
  // journal order per waypoint: planned < reached < measured
  int last_type = -1, last_w = -1;
  const std::vector<std::string> order = {"planned", "reached", "measured"};
  for (const auto& e : journal.events()) {
    auto it = std::find(order.begin(), order.end(), e.type);
    if (it == order.end()) continue;
    const int t = int(it - order.begin());
    if (e.waypoint != last_w) {
      EXPECT_EQ(t, 0);
      EXPECT_EQ(e.waypoint, last_w + 1);
    } else {
      EXPECT_EQ(t, last_type + 1);
    }
    last_type = t, last_w = e.waypoint;
  }
  const auto st = replay(journal.events(), {0, 1, 2, 3, 4, 5, 6, 7});
  ASSERT_EQ(st.measured.size(), 8u);
  for (const auto& m : st.measured) {
    ASSERT_EQ(m.files.size(), 1u);
    EXPECT_EQ(m.files[0].first, "data/" + SimulatedFileDevice::file_name(m.waypoint));
    EXPECT_EQ(m.files[0].second, testutil::sha256sum(dir + "/" + m.files[0].first));
  }
  // the robot ends at the last target
  EXPECT_LT((driver.joint_state() - wps.back().q).norm(), 1e-9);
  fs::remove_all(dir);
}

TEST(Runner, UnreachableWaypointsAreSkippedWithTheirReason) {
  const auto dir = testutil::temp_dir("runner");
  SimulatedDriver driver(panda(), home(), fast_driver());
  ScriptedDevice dev(fast_device());
  Journal journal(dir);
  const auto s = run_waypoints(waypoints(6, {1, 4}), driver, dev, journal, {}, {"c", dir, nullptr, {}});
  EXPECT_EQ(s.measured, 4);
  EXPECT_EQ(s.skipped, 2);
  const auto st = replay(journal.events(), {0, 1, 2, 3, 4, 5});
  ASSERT_EQ(st.skipped.size(), 2u);
  EXPECT_EQ(st.skipped[0], std::make_pair(1, std::string("collision: tool with table")));
  EXPECT_EQ(st.skipped[1].first, 4);
  EXPECT_EQ(dev.calls.count(1), 0u);  // never measured
  EXPECT_FALSE(fs::exists(dir + "/data/wp_00001.json"));
  fs::remove_all(dir);
}

TEST(Runner, DeviceFailuresAreRetriedThenFailedAndTheCampaignContinues) {
  const auto dir = testutil::temp_dir("runner");
  SimulatedDriver driver(panda(), home(), fast_driver());
  ScriptedDevice dev(fast_device());
  dev.fail_first = {{1, 2}, {3, 100}};  // 1 recovers on the 3rd attempt, 3 never does
  dev.bad_checksum = {5};               // the device lies about its file: caught by the runner
  Journal journal(dir);
  ExecutionOptions opt;
  opt.measure_retries = 2;
  const auto s = run_waypoints(waypoints(7), driver, dev, journal, opt, {"c", dir, nullptr, {}});
  EXPECT_EQ(s.measured, 5);
  EXPECT_EQ(s.failed, 2);
  EXPECT_FALSE(s.paused);
  EXPECT_EQ(dev.calls[1], 3);
  EXPECT_EQ(dev.calls[3], 3);  // 1 + measure_retries
  EXPECT_EQ(dev.calls[5], 3);
  EXPECT_EQ(count_events(journal, "measured", 1), 1);
  EXPECT_EQ(count_events(journal, "measured", 6), 1);  // after the failures
  const auto st = replay(journal.events(), {0, 1, 2, 3, 4, 5, 6});
  ASSERT_EQ(st.failed.size(), 2u);
  EXPECT_EQ(st.failed[0].first, 3);
  EXPECT_NE(st.failed[0].second.find("timeout"), std::string::npos) << st.failed[0].second;
  EXPECT_EQ(st.failed[1].first, 5);
  EXPECT_NE(st.failed[1].second.find("checksum mismatch"), std::string::npos) << st.failed[1].second;
  fs::remove_all(dir);
}

TEST(Runner, ProtectiveStopsAreRecoveredAndRetried) {
  const auto dir = testutil::temp_dir("runner");
  auto o = fast_driver();
  o.protective_stop_probability = 0.4;
  o.seed = 7;
  SimulatedDriver driver(panda(), home(), o);
  ScriptedDevice dev(fast_device());
  Journal journal(dir);
  ExecutionOptions opt;
  opt.move_retries = 10;
  const auto wps = waypoints(10);
  const auto s = run_waypoints(wps, driver, dev, journal, opt, {"c", dir, nullptr, {}});
  EXPECT_EQ(s.measured, 10);
  int retried = 0;
  for (const auto& e : journal.events())
    if (e.type == "reached") {
      retried += e.payload["attempts"].get<int>() > 1;
      // the measurement is taken where the robot really is: at the target
      Eigen::VectorXd q(7);
      for (int i = 0; i < 7; ++i) q[i] = e.payload["q_rad"][i].get<double>();
      EXPECT_LT((q - wps[e.waypoint].q).norm(), 1e-9);
    }
  EXPECT_GT(retried, 0);
  // with no retries allowed, a protective stop fails the waypoint
  const auto dir2 = testutil::temp_dir("runner");
  o.protective_stop_probability = 0.99;
  SimulatedDriver d2(panda(), home(), o);
  Journal j2(dir2);
  opt.move_retries = 0;
  const auto s2 = run_waypoints(waypoints(2), d2, dev, j2, opt, {"c", dir2, nullptr, {}});
  EXPECT_EQ(s2.failed, 2);
  EXPECT_NE(replay(j2.events(), {0, 1}).failed[0].second.find("protective stop"), std::string::npos);
  fs::remove_all(dir);
  fs::remove_all(dir2);
}

TEST(Runner, StopFlagPausesAfterTheCurrentMeasurementAndResumeCompletes) {
  const auto dir = testutil::temp_dir("runner");
  const auto wps = waypoints(9, {7});
  std::atomic<bool> stop{false};
  {
    SimulatedDriver driver(panda(), home(), fast_driver());
    ScriptedDevice dev(fast_device());
    dev.hook = [&](const MeasurementRequest& r) {
      if (r.waypoint_id == 3) stop = true;  // "SIGINT" during the measurement of 3
    };
    Journal journal(dir);
    journal.append("started", -1);
    const auto s = run_waypoints(wps, driver, dev, journal, {}, {"c", dir, &stop, {}});
    EXPECT_TRUE(s.paused);
    EXPECT_EQ(s.measured, 4);  // 0..3: the current measurement completes
    EXPECT_EQ(journal.events().back().type, "paused");
    EXPECT_EQ(count_events(journal, "measured", 3), 1);
    EXPECT_EQ(count_events(journal, "planned", 4), 0);
  }
  {
    stop = false;
    SimulatedDriver driver(panda(), home(), fast_driver());  // a new process: robot at home
    ScriptedDevice dev(fast_device());
    Journal journal(dir);
    journal.append("resumed", -1);
    const auto s = run_waypoints(wps, driver, dev, journal, {}, {"c", dir, &stop, {}});
    EXPECT_FALSE(s.paused);
    EXPECT_EQ(s.measured, 4);  // 4, 5, 6, 8
    EXPECT_EQ(s.skipped, 1);
    EXPECT_EQ(dev.calls.count(2), 0u);  // nothing measured twice
    for (int w : {0, 1, 2, 3, 4, 5, 6, 8}) EXPECT_EQ(count_events(journal, "measured", w), 1) << w;
    EXPECT_EQ(journal.events().back().type, "finished");
  }
  fs::remove_all(dir);
}

// A device that stops answering pauses the campaign at its waypoint, which
// stays pending (not failed): the arm does not go on to visit every other
// waypoint for nothing, and a resume with the device back measures it.
TEST(Runner, ALostDevicePausesWithTheWaypointPendingAndResumeMeasuresIt) {
  const auto dir = testutil::temp_dir("runner-lost");
  const auto wps = waypoints(6);
  {
    SimulatedDriver driver(panda(), home(), fast_driver());
    ScriptedDevice dev(fast_device());
    dev.lost_from = 2;
    Journal journal(dir);
    journal.append("started", -1);
    ExecutionOptions o;
    o.measure_retries = 1;
    const auto s = run_waypoints(wps, driver, dev, journal, o, {"c", dir, nullptr, {}});
    EXPECT_TRUE(s.paused);
    EXPECT_EQ(s.measured, 2);
    EXPECT_EQ(s.failed, 0);
    EXPECT_EQ(dev.calls[2], 2);  // retried once
    EXPECT_EQ(dev.calls.count(3), 0u);
    EXPECT_EQ(count_events(journal, "failed", 2), 0);
    EXPECT_EQ(journal.events().back().type, "paused");
    EXPECT_NE(journal.events().back().payload["reason"].get<std::string>().find(
                  "device lost at waypoint 2: lost: no frames for 1.0 s"),
              std::string::npos);
  }
  {
    SimulatedDriver driver(panda(), home(), fast_driver());
    ScriptedDevice dev(fast_device());  // the device is back
    Journal journal(dir);
    journal.append("resumed", -1);
    const auto s = run_waypoints(wps, driver, dev, journal, {}, {"c", dir, nullptr, {}});
    EXPECT_FALSE(s.paused);
    EXPECT_EQ(s.measured, 4);  // 2..5
    for (int w = 0; w < 6; ++w) EXPECT_EQ(count_events(journal, "measured", w), 1) << w;
  }
  fs::remove_all(dir);
}

TEST(Runner, StopFlagInterruptsAMoveInProgress) {
  const auto dir = testutil::temp_dir("runner");
  auto o = fast_driver();
  o.time_scale = 1.0;  // real time: each move takes seconds
  SimulatedDriver driver(panda(), home(), o);
  ScriptedDevice dev(fast_device());
  Journal journal(dir);
  std::atomic<bool> stop{false};
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    stop = true;
  });
  const auto t0 = std::chrono::steady_clock::now();
  const auto s = run_waypoints(waypoints(3), driver, dev, journal, {}, {"c", dir, &stop, {}});
  t.join();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  EXPECT_TRUE(s.paused);
  EXPECT_EQ(s.measured, 0);
  EXPECT_EQ(count_events(journal, "reached", 0), 0);
  EXPECT_EQ(journal.events().back().type, "paused");
  fs::remove_all(dir);
}

TEST(Runner, StaleTempFilesAreRemoved) {
  const auto dir = testutil::temp_dir("runner");
  testutil::spit(dir + "/.wp_00001.json.tmp.999", "partial");
  testutil::spit(dir + "/wp_00001.json", "{}");
  EXPECT_EQ(remove_stale_temp_files(dir), 1);
  EXPECT_FALSE(fs::exists(dir + "/.wp_00001.json.tmp.999"));
  EXPECT_TRUE(fs::exists(dir + "/wp_00001.json"));
  fs::remove_all(dir);
}
