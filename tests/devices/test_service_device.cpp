// Measurement service (protocol v1): the C++ client against the Python
// reference device (examples/devices/reference_device.py), with the device's
// fault injection: late answers, death mid-campaign, garbage, lying hashes,
// a protocol version mismatch. Hashes are re-checked with coreutils'
// sha256sum, independently of the client's OpenSSL code.
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"
#include "metrobot/devices/service_device.hpp"

namespace fs = std::filesystem;
using metrobot::InputError;
using metrobot::dev::make_service_device;
using metrobot::dev::ServiceDeviceOptions;
using metrobot::exec::MeasurementReply;
using metrobot::exec::MeasurementRequest;
using metrobot::exec::MeasureStatus;

namespace {

const std::string kPython = "/usr/bin/python3";
const std::string kDevice = std::string(METROBOT_SOURCE_DIR) + "/examples/devices/reference_device.py";

std::string status_name(MeasureStatus s) {
  switch (s) {
    case MeasureStatus::Ok:
      return "Ok";
    case MeasureStatus::Failed:
      return "Failed";
    case MeasureStatus::Timeout:
      return "Timeout";
    case MeasureStatus::Lost:
      return "Lost";
  }
  return "?";
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "metrobot-devices-XXXXXX").string();
    char* p = ::mkdtemp(tmpl.data());
    if (p == nullptr) throw std::runtime_error("mkdtemp failed");
    path = p;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

// sha256sum (coreutils), not the client's code.
std::string sha256sum(const fs::path& file) {
  const std::string cmd = "sha256sum '" + file.string() + "'";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return {};
  char buf[256] = {0};
  std::string out;
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  ::pclose(p);
  return out.substr(0, out.find(' '));
}

std::vector<std::string> device_command(const std::vector<std::string>& extra) {
  std::vector<std::string> cmd = {kPython, kDevice, "--port", "0"};
  cmd.insert(cmd.end(), extra.begin(), extra.end());
  return cmd;
}

ServiceDeviceOptions launched(const std::vector<std::string>& extra) {
  ServiceDeviceOptions o;
  o.launch_command = device_command(extra);
  o.connect_timeout_s = 5.0;
  o.reply_timeout_s = 5.0;
  o.retries = 0;
  o.retry_backoff_s = 0.05;
  return o;
}

MeasurementRequest request(const fs::path& dir, int waypoint, int attempt = 1) {
  MeasurementRequest r;
  r.campaign_id = "test-campaign";
  r.waypoint_id = waypoint;
  r.attempt = attempt;
  r.T_base_tool = Eigen::Isometry3d::Identity();
  r.T_base_tool.translation() = Eigen::Vector3d(0.1, 0.2 + 0.01 * waypoint, 0.3);
  r.T_base_tool.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  r.q = Eigen::VectorXd::LinSpaced(7, -0.5, 0.5);
  r.data_dir = dir.string();
  return r;
}

std::vector<nlohmann::json> read_log(const fs::path& log, const std::string& type = "measure") {
  std::vector<nlohmann::json> out;
  std::ifstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    auto j = nlohmann::json::parse(line);
    if (j.value("type", "") == type) out.push_back(j);
  }
  return out;
}

// A device started by the test itself (not by the client), so that the test
// can kill and restart it behind the client's back.
class ManualDevice {
 public:
  explicit ManualDevice(const std::vector<std::string>& extra) {
    const auto cmd = device_command(extra);
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("pipe");
    std::vector<char*> argv;
    for (const auto& a : cmd) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(fds[1], STDOUT_FILENO);
      ::close(fds[0]);
      ::close(fds[1]);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    out_ = ::fdopen(fds[0], "r");
    char line[128] = {0};
    if (std::fgets(line, sizeof line, out_) == nullptr || std::sscanf(line, "LISTENING %d", &port_) != 1)
      throw std::runtime_error("device did not announce its port");
  }
  ~ManualDevice() { kill(SIGKILL); }
  int port() const { return port_; }
  void kill(int sig) {
    if (pid_ > 0) {
      ::kill(pid_, sig);
      ::waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
    if (out_ != nullptr) {
      std::fclose(out_);
      out_ = nullptr;
    }
  }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  FILE* out_ = nullptr;
};

}  // namespace

// ---------------------------------------------------------------- options

TEST(ServiceDeviceOptions, ValidateRejectsNonLoopbackHostsAndBadNumbers) {
  ServiceDeviceOptions ok;
  ok.port = 5555;
  EXPECT_NO_THROW(ok.validate());
  for (const char* h : {"::1", "localhost"}) {
    auto o = ok;
    o.host = h;
    EXPECT_NO_THROW(o.validate()) << h;
  }
  auto expect_field = [](const ServiceDeviceOptions& o, const std::string& field) {
    try {
      o.validate();
      ADD_FAILURE() << "no InputError for " << field;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  for (const char* h : {"192.168.1.10", "10.0.0.1", "example.com", "0.0.0.0", ""}) {
    auto o = ok;
    o.host = h;
    expect_field(o, "device.host");
  }
  auto o = ok;
  o.connect_timeout_s = -1.0;
  expect_field(o, "device.connect_timeout_s");
  o = ok;
  o.reply_timeout_s = -0.5;
  expect_field(o, "device.reply_timeout_s");
  o = ok;
  o.reply_timeout_s = 0.0;
  expect_field(o, "device.reply_timeout_s");
  o = ok;
  o.reply_timeout_s = std::nan("");
  expect_field(o, "device.reply_timeout_s");
  o = ok;
  o.retry_backoff_s = -0.1;
  expect_field(o, "device.retry_backoff_s");
  o = ok;
  o.settle_time_s = -2.0;
  expect_field(o, "device.settle_time_s");
  o = ok;
  o.retries = -1;
  expect_field(o, "device.retries");
  o = ok;
  o.port = 70000;
  expect_field(o, "device.port");
  o = ok;
  o.port = 0;  // nothing to read the port from
  expect_field(o, "device.port");
  // make_service_device validates before doing anything.
  o = ok;
  o.host = "192.168.1.10";
  EXPECT_THROW(make_service_device(o), InputError);
}

TEST(ServiceDeviceOptions, FromJsonReadsEveryKeyAndNamesTheBadOne) {
  const auto j = nlohmann::json::parse(R"({"type": "service", "host": "::1", "port": 4242,
      "launch_command": ["python3", "dev.py"], "connect_timeout_s": 2, "reply_timeout_s": 3.5,
      "retries": 4, "retry_backoff_s": 0.25, "settle_time_s": 0.1})");
  const auto o = ServiceDeviceOptions::from_json(j, "campaign.yaml");
  EXPECT_EQ(o.host, "::1");
  EXPECT_EQ(o.port, 4242);
  EXPECT_EQ(o.launch_command, (std::vector<std::string>{"python3", "dev.py"}));
  EXPECT_DOUBLE_EQ(o.connect_timeout_s, 2.0);
  EXPECT_DOUBLE_EQ(o.reply_timeout_s, 3.5);
  EXPECT_EQ(o.retries, 4);
  EXPECT_DOUBLE_EQ(o.retry_backoff_s, 0.25);
  EXPECT_DOUBLE_EQ(o.settle_time_s, 0.1);

  auto expect = [](const char* text, const std::string& field) {
    try {
      ServiceDeviceOptions::from_json(nlohmann::json::parse(text), "campaign.yaml");
      ADD_FAILURE() << "no InputError for " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
      EXPECT_EQ(e.file(), "campaign.yaml");
    }
  };
  expect(R"({"port": 1, "colour": "red"})", "device.colour");
  expect(R"({"port": "eighty"})", "device.port");
  expect(R"({"port": 1, "reply_timeout_s": "10"})", "device.reply_timeout_s");
  expect(R"({"port": 1, "reply_timeout_s": -3})", "device.reply_timeout_s");
  expect(R"({"port": 1, "launch_command": "python3 dev.py"})", "device.launch_command");
  expect(R"({"port": 1, "host": "10.1.2.3"})", "device.host");
}

// ---------------------------------------------------------------- round trip

TEST(ServiceDevice, RoundTripWritesAVerifiedFileAndPassesMetadataThrough) {
  TempDir tmp;
  const fs::path log = tmp.path / "device-log.jsonl";
  auto opt = launched({"--name", "probe-7", "--settle", "0.25", "--log", log.string()});
  opt.settle_time_s = 0.1;
  int device_pid = 0;
  {
    auto dev = make_service_device(opt);
    EXPECT_EQ(dev->name(), "probe-7");             // from the device's hello
    EXPECT_DOUBLE_EQ(dev->settle_time_s(), 0.25);  // max(options, device)
    const fs::path data = tmp.path / "data";
    const MeasurementReply r = dev->measure(request(data, 12, 2));
    ASSERT_EQ(r.status, MeasureStatus::Ok) << status_name(r.status) << ": " << r.message;
    ASSERT_EQ(r.files.size(), 1u);
    EXPECT_EQ(r.files[0].path, "wp_00012_a2_t1.json");
    const fs::path file = data / r.files[0].path;
    ASSERT_TRUE(fs::is_regular_file(file));
    EXPECT_EQ(r.files[0].sha256, sha256sum(file));
    EXPECT_EQ(r.files[0].sha256.size(), 64u);
    // Metadata passed through unchanged: the fake reading is the tool position in mm.
    ASSERT_TRUE(r.metadata.contains("reading")) << r.metadata.dump();
    const auto pos = r.metadata["reading"]["position_mm"];
    EXPECT_NEAR(pos[0].get<double>(), 100.0, 1e-9);
    EXPECT_NEAR(pos[1].get<double>(), 320.0, 1e-9);
    EXPECT_NEAR(pos[2].get<double>(), 300.0, 1e-9);
    EXPECT_EQ(r.metadata["device"], "probe-7");
    device_pid = r.metadata["pid"].get<int>();
    // The request on the wire: ids, pose row-major, joints, absolute data_dir.
    const auto content = nlohmann::json::parse(std::ifstream(file));
    const auto& req = content["request"];
    EXPECT_EQ(req["campaign_id"], "test-campaign");
    EXPECT_EQ(req["waypoint"], 12);
    EXPECT_EQ(req["attempt"], 2);
    EXPECT_EQ(req["try"], 1);
    EXPECT_NEAR(req["pose"]["T_base_tool"][1][3].get<double>(), 0.32, 1e-12);
    EXPECT_NEAR(req["pose"]["T_base_tool"][0][1].get<double>(), -std::sin(0.5), 1e-12);
    EXPECT_EQ(req["pose"]["T_base_tool"][3], nlohmann::json({0.0, 0.0, 0.0, 1.0}));
    ASSERT_EQ(req["joints"].size(), 7u);
    EXPECT_NEAR(req["joints"][0].get<double>(), -0.5, 1e-12);
    EXPECT_TRUE(fs::path(req["data_dir"].get<std::string>()).is_absolute());
    const auto hellos = read_log(log, "hello");
    ASSERT_EQ(hellos.size(), 1u);
    EXPECT_EQ(hellos[0]["protocol"], "metrobot-measure");
    EXPECT_EQ(hellos[0]["version"], 1);
    // No temporary file left beside the data.
    for (const auto& e : fs::directory_iterator(data))
      EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
    ASSERT_GT(device_pid, 0);
    EXPECT_EQ(::kill(device_pid, 0), 0);  // alive while the client lives
  }
  // The client's destructor stopped (and reaped) the launched device.
  EXPECT_EQ(::kill(device_pid, 0), -1);
  EXPECT_EQ(errno, ESRCH);
  EXPECT_EQ(read_log(log, "bye").size(), 1u);
}

// Many measurements over one connection; the latency is printed as information
// (speed targets live in bench/, not in unit tests).
TEST(ServiceDevice, HundredRoundTripsOnOneConnection) {
  TempDir tmp;
  auto dev = make_service_device(launched({}));
  const int n = 100;
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = dev->measure(request(tmp.path, i));
    ms.push_back(1000.0 * seconds_since(t0));
    ASSERT_EQ(r.status, MeasureStatus::Ok) << r.message;
  }
  std::sort(ms.begin(), ms.end());
  const double mean = std::accumulate(ms.begin(), ms.end(), 0.0) / n;
  std::printf(
      "[ measure ] %d round trips (file write + fsync + sha256 both sides): median %.2f ms, mean %.2f ms, "
      "max %.2f ms\n",
      n, ms[n / 2], mean, ms.back());
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path), fs::directory_iterator{}), n);
}

// ---------------------------------------------------------------- late answers

TEST(ServiceDevice, LateAnswerTimesOutAndTheRetryOnTimeSucceeds) {
  TempDir tmp;
  const fs::path log = tmp.path / "log.jsonl";
  auto opt = launched({"--delay", "0.8", "--delay-count", "1", "--log", log.string()});
  opt.reply_timeout_s = 0.3;
  opt.retries = 2;
  auto dev = make_service_device(opt);
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = dev->measure(request(tmp.path / "data", 5));
  const double elapsed = seconds_since(t0);
  ASSERT_EQ(r.status, MeasureStatus::Ok) << r.message;
  EXPECT_NE(r.message.find("try 1/3: no reply within 0.3 s"), std::string::npos) << r.message;
  ASSERT_EQ(r.files.size(), 1u);
  EXPECT_EQ(r.files[0].path, "wp_00005_a1_t2.json");  // the on-time second try's file
  EXPECT_EQ(r.files[0].sha256, sha256sum(tmp.path / "data" / r.files[0].path));
  const auto reqs = read_log(log);
  ASSERT_EQ(reqs.size(), 2u);  // one late, one on time: no third try
  EXPECT_EQ(reqs[0]["try"], 1);
  EXPECT_EQ(reqs[1]["try"], 2);
  EXPECT_NE(reqs[0]["id"], reqs[1]["id"]);
  EXPECT_GE(elapsed, 0.3);
  EXPECT_LT(elapsed, 3.0);
}

TEST(ServiceDevice, AlwaysLateDeviceTimesOutAfterExactlyRetriesPlusOneTries) {
  TempDir tmp;
  const fs::path log = tmp.path / "log.jsonl";
  auto opt = launched({"--delay", "0.6", "--log", log.string()});
  opt.reply_timeout_s = 0.2;
  opt.retries = 2;
  auto dev = make_service_device(opt);
  const auto r = dev->measure(request(tmp.path / "data", 9));
  EXPECT_EQ(r.status, MeasureStatus::Timeout) << status_name(r.status) << ": " << r.message;
  EXPECT_TRUE(r.files.empty());
  EXPECT_NE(r.message.find("try 3/3: no reply within 0.2 s"), std::string::npos) << r.message;
  EXPECT_EQ(r.message.find("try 4/"), std::string::npos) << r.message;
  EXPECT_EQ(read_log(log).size(), static_cast<std::size_t>(opt.retries + 1));
}

// ---------------------------------------------------------------- death

TEST(ServiceDevice, DeviceDyingMidCampaignIsReportedAndEarlierFilesStayValid) {
  TempDir tmp;
  const fs::path data = tmp.path / "data";
  auto opt = launched({"--die-after", "3"});
  opt.retries = 2;
  auto dev = make_service_device(opt);
  std::vector<metrobot::exec::DataFile> measured;
  for (int wp = 0; wp < 3; ++wp) {
    const auto r = dev->measure(request(data, wp));
    ASSERT_EQ(r.status, MeasureStatus::Ok) << r.message;
    ASSERT_EQ(r.files.size(), 1u);
    measured.push_back(r.files[0]);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto r3 = dev->measure(request(data, 3));
  EXPECT_EQ(r3.status, MeasureStatus::Failed) << r3.message;
  EXPECT_NE(r3.message.find("closed the connection"), std::string::npos) << r3.message;
  EXPECT_NE(r3.message.find("exited with status 3"), std::string::npos) << r3.message;
  EXPECT_LT(seconds_since(t0), 2.0);  // no point waiting for a dead program
  const auto r4 = dev->measure(request(data, 4));
  EXPECT_EQ(r4.status, MeasureStatus::Failed);
  EXPECT_NE(r4.message.find("the device program exited with status 3"), std::string::npos) << r4.message;
  // What was measured before the death is untouched.
  for (const auto& f : measured) {
    ASSERT_TRUE(fs::is_regular_file(data / f.path)) << f.path;
    EXPECT_EQ(sha256sum(data / f.path), f.sha256) << f.path;
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(data), fs::directory_iterator{}), 3);
}

TEST(ServiceDevice, ReconnectsToARestartedDeviceAndFailsWhileItIsDown) {
  TempDir tmp;
  const fs::path data = tmp.path / "data";
  auto first = std::make_unique<ManualDevice>(std::vector<std::string>{"--name", "first"});
  const int port = first->port();
  ServiceDeviceOptions opt;
  opt.port = port;
  opt.connect_timeout_s = 1.0;
  opt.reply_timeout_s = 2.0;
  opt.retries = 1;
  opt.retry_backoff_s = 0.05;
  auto dev = make_service_device(opt);
  EXPECT_EQ(dev->name(), "first");
  ASSERT_EQ(dev->measure(request(data, 0)).status, MeasureStatus::Ok);
  first->kill(SIGKILL);
  const auto down = dev->measure(request(data, 1));
  EXPECT_EQ(down.status, MeasureStatus::Failed);
  EXPECT_NE(down.message.find("refused"), std::string::npos) << down.message;
  EXPECT_NE(down.message.find("try 2/2"), std::string::npos) << down.message;
  ManualDevice second({"--port", std::to_string(port), "--name", "second"});
  ASSERT_EQ(second.port(), port);
  const auto up = dev->measure(request(data, 1, 2));
  ASSERT_EQ(up.status, MeasureStatus::Ok) << up.message;
  EXPECT_EQ(up.metadata["device"], "second");
  EXPECT_EQ(dev->name(), "second");
}

// ---------------------------------------------------------------- garbage and lies

TEST(ServiceDevice, GarbageRepliesAreFailedWithAMessageNamingTheProblem) {
  const std::vector<std::pair<std::string, std::string>> kinds = {
      {"text", "not JSON"}, {"wrong-id", "does not match request id"}, {"missing-status", "no string field 'status'"}};
  for (const auto& [kind, expected] : kinds) {
    SCOPED_TRACE(kind);
    TempDir tmp;
    const fs::path log = tmp.path / "log.jsonl";
    auto opt = launched({"--garbage-after", "1", "--garbage-kind", kind, "--log", log.string()});
    opt.retries = 1;
    auto dev = make_service_device(opt);
    const auto good = dev->measure(request(tmp.path / "data", 0));
    ASSERT_EQ(good.status, MeasureStatus::Ok) << good.message;
    const auto bad = dev->measure(request(tmp.path / "data", 1));
    EXPECT_EQ(bad.status, MeasureStatus::Failed);
    EXPECT_TRUE(bad.files.empty());
    EXPECT_NE(bad.message.find("garbage reply from the device"), std::string::npos) << bad.message;
    EXPECT_NE(bad.message.find(expected), std::string::npos) << bad.message;
    EXPECT_NE(bad.message.find("try 2/2"), std::string::npos) << bad.message;
    EXPECT_EQ(read_log(log).size(), 3u);           // 1 good + (retries + 1) garbage
    EXPECT_EQ(read_log(log, "hello").size(), 2u);  // the connection was dropped after the garbage
    EXPECT_EQ(sha256sum(tmp.path / "data" / good.files[0].path), good.files[0].sha256);
  }
}

TEST(ServiceDevice, HashMismatchIsFailed) {
  TempDir tmp;
  auto dev = make_service_device(launched({"--lie-hash"}));
  const auto r = dev->measure(request(tmp.path, 3));
  EXPECT_EQ(r.status, MeasureStatus::Failed);
  EXPECT_TRUE(r.files.empty());
  EXPECT_NE(r.message.find("file 'wp_00003_a1_t1.json': sha256 mismatch"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find(sha256sum(tmp.path / "wp_00003_a1_t1.json")), std::string::npos) << r.message;
}

TEST(ServiceDevice, DeviceReportedFailureIsRetried) {
  TempDir tmp;
  auto opt = launched({"--fail-every", "2"});
  opt.retries = 1;
  auto dev = make_service_device(opt);
  EXPECT_EQ(dev->measure(request(tmp.path, 0)).status, MeasureStatus::Ok);
  const auto r = dev->measure(request(tmp.path, 1));  // request 2 fails, request 3 (the retry) succeeds
  ASSERT_EQ(r.status, MeasureStatus::Ok) << r.message;
  EXPECT_NE(r.message.find("injected failure on request 2"), std::string::npos) << r.message;
  EXPECT_EQ(r.files.at(0).path, "wp_00001_a1_t2.json");
  opt.retries = 0;
  auto strict = make_service_device(opt);
  EXPECT_EQ(strict->measure(request(tmp.path, 0)).status, MeasureStatus::Ok);
  const auto f = strict->measure(request(tmp.path, 1));
  EXPECT_EQ(f.status, MeasureStatus::Failed);
  EXPECT_NE(f.message.find("the device reported failure: injected failure"), std::string::npos) << f.message;
}

// ---------------------------------------------------------------- handshake and launch

TEST(ServiceDevice, ProtocolVersionMismatchFailsClearlyWithoutRetrying) {
  TempDir tmp;
  const fs::path log = tmp.path / "log.jsonl";
  auto opt = launched({"--protocol-version", "2", "--log", log.string()});
  opt.retries = 3;
  auto dev = make_service_device(opt);  // does not throw: measure() reports it
  const auto r = dev->measure(request(tmp.path / "data", 0));
  EXPECT_EQ(r.status, MeasureStatus::Failed);
  EXPECT_NE(r.message.find("protocol version mismatch: the device speaks version 2, metrobot speaks version 1"),
            std::string::npos)
      << r.message;
  EXPECT_EQ(r.message.find("try 2/"), std::string::npos) << r.message;
  EXPECT_TRUE(read_log(log).empty());  // no measure request was ever sent
}

TEST(ServiceDevice, LaunchFailuresAreInputErrorsNamingTheCommand) {
  ServiceDeviceOptions o;
  o.connect_timeout_s = 1.0;
  o.launch_command = {"/nonexistent/metrobot-device"};
  try {
    make_service_device(o);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "device.launch_command");
    EXPECT_NE(std::string(e.what()).find("could not start"), std::string::npos) << e.what();
  }
  o.launch_command = {"/bin/sh", "-c", "echo hello; exit 0"};
  try {
    make_service_device(o);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "device.launch_command");
    EXPECT_NE(std::string(e.what()).find("did not announce its port"), std::string::npos) << e.what();
  }
  o.launch_command = {"/bin/sleep", "30"};  // never announces: killed after the timeout
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_THROW(make_service_device(o), InputError);
  EXPECT_LT(seconds_since(t0), 4.0);
}
