// Measurement service inside a campaign: the runner (simulated driver,
// durable journal) with the Python reference device behind the loopback
// client. A late device, a device that dies mid-campaign and one that sends
// garbage are reported in the journal, retried as configured, and nothing
// already measured is lost (files and journal checksums re-checked with
// coreutils' sha256sum).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "fake_peer.hpp"
#include "test_util.hpp"

#include "metrobot/core/error.hpp"
#include "metrobot/devices/service_device.hpp"
#include "metrobot/devices/simulated_driver.hpp"
#include "metrobot/execution/journal.hpp"
#include "metrobot/execution/runner.hpp"
#include "metrobot/robot/robot_model.hpp"

using namespace metrobot;
using namespace metrobot::exec;
using namespace metrobot::dev;
namespace fs = std::filesystem;

namespace {

const std::string kDevice = std::string(METROBOT_SOURCE_DIR) + "/examples/devices/reference_device.py";

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "metrobot-svc-campaign-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp");
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string sha256sum(const fs::path& file) {
  FILE* p = ::popen(("sha256sum '" + file.string() + "'").c_str(), "r");
  if (p == nullptr) return {};
  char buf[256] = {0};
  std::string out = std::fgets(buf, sizeof buf, p) != nullptr ? buf : "";
  ::pclose(p);
  return out.substr(0, out.find(' '));
}

using testutil::home;
using testutil::panda;

std::vector<CampaignWaypoint> waypoints(int n) {
  std::vector<CampaignWaypoint> w;
  Eigen::VectorXd prev = home();
  for (int i = 0; i < n; ++i) {
    CampaignWaypoint c;
    c.id = i;
    c.reachable = true;
    c.q = home();
    c.q[0] = -0.5 + 0.1 * i;
    c.T_base_tool.translation() << 0.5, 0.01 * i, 0.3;
    c.path = {prev, c.q};
    prev = c.q;
    w.push_back(c);
  }
  return w;
}

std::unique_ptr<MeasurementDevice> service(const std::vector<std::string>& flags, int retries, double reply_timeout_s) {
  dev::ServiceDeviceOptions o;
  o.launch_command = {"/usr/bin/python3", kDevice, "--port", "0"};
  o.launch_command.insert(o.launch_command.end(), flags.begin(), flags.end());
  o.retries = retries;
  o.reply_timeout_s = reply_timeout_s;
  o.retry_backoff_s = 0.05;
  return dev::make_service_device(o);
}

struct Outcome {
  RunSummary summary;
  CampaignState state;
};

Outcome run(const fs::path& journal_dir, MeasurementDevice& device, int n, int measure_retries) {
  SimulatedDriverOptions d;
  d.time_scale = 0.002;
  SimulatedDriver driver(panda(), home(), d);
  Journal journal(journal_dir.string());
  ExecutionOptions opt;
  opt.measure_retries = measure_retries;
  RunnerContext ctx;
  ctx.campaign_id = "svc";
  ctx.journal_dir = journal_dir.string();
  Outcome out;
  out.summary = run_waypoints(waypoints(n), driver, device, journal, opt, ctx);
  std::vector<int> ids(n);
  for (int i = 0; i < n; ++i) ids[i] = i;
  out.state = replay(Journal::read(journal_dir.string()), ids);
  return out;
}

// Every measured file exists and matches the journal's checksum.
void expect_measured_files_valid(const fs::path& journal_dir, const CampaignState& st) {
  for (const auto& m : st.measured) {
    ASSERT_FALSE(m.files.empty()) << "waypoint " << m.waypoint;
    for (const auto& [path, sha] : m.files) {
      const fs::path f = journal_dir / path;
      ASSERT_TRUE(fs::is_regular_file(f)) << f;
      EXPECT_EQ(sha256sum(f), sha) << f;
    }
  }
}

std::vector<nlohmann::json> measure_log(const fs::path& log) {
  std::vector<nlohmann::json> out;
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);) {
    auto j = nlohmann::json::parse(line);
    if (j["type"] == "measure") out.push_back(j);
  }
  return out;
}

}  // namespace

TEST(ServiceCampaign, LateDeviceIsRetriedAndEveryWaypointIsMeasured) {
  TempDir tmp;
  const fs::path log = tmp.path / "device.jsonl";
  auto device = service({"--delay", "0.6", "--delay-count", "2", "--log", log.string()}, 2, 0.25);
  const auto out = run(tmp.path / "journal", *device, 5, 0);
  EXPECT_EQ(out.summary.measured, 5);
  EXPECT_EQ(out.summary.failed, 0);
  EXPECT_EQ(out.state.measured.size(), 5u);
  expect_measured_files_valid(tmp.path / "journal", out.state);
  // Requests 1 and 2 were late: waypoint 0 took three tries, the others one.
  const auto reqs = measure_log(log);
  ASSERT_EQ(reqs.size(), 7u);
  EXPECT_EQ(reqs[2]["waypoint"], 0);
  EXPECT_EQ(reqs[2]["try"], 3);
  EXPECT_EQ(reqs[3]["waypoint"], 1);
  EXPECT_EQ(reqs[3]["try"], 1);
}

TEST(ServiceCampaign, DeviceDyingMidCampaignFailsTheRestAndLosesNothingMeasured) {
  TempDir tmp;
  auto device = service({"--die-after", "3"}, 1, 2.0);
  const auto out = run(tmp.path / "journal", *device, 6, 1);
  EXPECT_EQ(out.summary.measured, 3);
  EXPECT_EQ(out.summary.failed, 3);
  ASSERT_EQ(out.state.measured.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(out.state.measured[i].waypoint, i);
  expect_measured_files_valid(tmp.path / "journal", out.state);
  ASSERT_EQ(out.state.failed.size(), 3u);
  EXPECT_EQ(out.state.failed[0].first, 3);
  EXPECT_NE(out.state.failed[0].second.find("exited with status 3"), std::string::npos) << out.state.failed[0].second;
  // Only the files of the measured waypoints are in the data folder.
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(tmp.path / "journal" / "data")) n += e.is_regular_file();
  EXPECT_EQ(n, 3);
}

TEST(ServiceCampaign, GarbageIsReportedAsFailedAndEarlierWaypointsStayMeasured) {
  TempDir tmp;
  const fs::path log = tmp.path / "device.jsonl";
  auto device = service({"--garbage-after", "2", "--garbage-kind", "wrong-id", "--log", log.string()}, 1, 2.0);
  const int measure_retries = 1;
  const auto out = run(tmp.path / "journal", *device, 4, measure_retries);
  EXPECT_EQ(out.summary.measured, 2);
  EXPECT_EQ(out.summary.failed, 2);
  expect_measured_files_valid(tmp.path / "journal", out.state);
  ASSERT_EQ(out.state.failed.size(), 2u);
  EXPECT_NE(out.state.failed[0].second.find("garbage reply"), std::string::npos) << out.state.failed[0].second;
  EXPECT_NE(out.state.failed[0].second.find("does not match request id"), std::string::npos);
  // Retries as configured: 2 good + 2 waypoints x (1 + measure_retries) attempts x (1 + device retries) tries.
  EXPECT_EQ(measure_log(log).size(), 2u + 2u * (1 + measure_retries) * 2u);
}

// Issue 17.5: a service device that is not listening used to send the robot to
// every waypoint and fail each one (8 waypoints, 15 s, exit 4). The runner now
// checks the device before the first motion: zero moves, an InputError naming
// host:port, and a `paused` event so that status tells why.
TEST(ServiceCampaign, UnreachableDeviceStopsTheRunBeforeTheRobotMoves) {
  TempDir tmp;
  dev::ServiceDeviceOptions o;
  o.port = testutil::closed_port();
  o.connect_timeout_s = 1.0;
  o.retries = 0;
  auto device = dev::make_service_device(o);
  SimulatedDriverOptions d;
  d.time_scale = 0.002;
  SimulatedDriver driver(panda(), home(), d);
  const std::string jdir = (tmp.path / "journal").string();
  Journal journal(jdir);
  RunnerContext ctx;
  ctx.campaign_id = "svc";
  ctx.journal_dir = jdir;
  try {
    run_waypoints(waypoints(4), driver, *device, journal, ExecutionOptions{}, ctx);
    FAIL() << "an unreachable device must end the run";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "device");
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(o.port)), std::string::npos) << e.what();
  }
  EXPECT_EQ(driver.move_count(), 0);
  const auto events = Journal::read(jdir);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().type, "paused");
  for (const auto& e : events) EXPECT_NE(e.type, "reached");
}

// The same through `metrobot campaign run`: exit 2 before planning, the
// message names the address, and nothing is written (no journal, no campaign.json).
TEST(ServiceCampaign, CliRefusesAnUnreachableDeviceWithExit2AndWritesNothing) {
  TempDir tmp;
  const int port = testutil::closed_port();
  std::string y = testutil::campaign_yaml(8, 0.01);
  const std::string from = y.substr(y.find("device:"));
  y.replace(y.find("device:"), from.size(),
            "device: {type: service, host: 127.0.0.1, port: " + std::to_string(port) +
                ", connect_timeout_s: 1, retries: 0}\n");
  const std::string cfg = (tmp.path / "c.yaml").string(), dir = (tmp.path / "j").string();
  testutil::spit(cfg, y);
  const auto r = testutil::run_cli({"campaign", "run", cfg, "--journal", dir});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("127.0.0.1:" + std::to_string(port)), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not reachable"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir)) << "a refused campaign writes nothing";
}
