// `hardware check` per driver and device (devices/hardware_check.hpp):
// the UR driver against the fake UR controller (tests/support/
// fake_ur_controller.cpp) ready with the version it was started with and the
// RTDE rate it was asked for (measured, within 20 %), not ready in Local
// mode, with a refused protocol version, in a protective stop, powered off,
// with a stream that stops or nobody listening, each with the controller's
// words; never a program sent nor a dashboard command that is not a query
// (the fake logs every command it receives). The
// measurement service ready through the Python reference device and not
// ready with nobody listening or another protocol version; a JACK sound card
// with no JACK server not ready naming device.host_api; the simulated types
// ready; a section that does not parse an InputError naming its key.
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fake_ur.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/devices/hardware_check.hpp"
#include "metrobot/robot/robot_model.hpp"
#include "test_util.hpp"

using namespace metrobot;
using namespace metrobot::dev;
using nlohmann::json;

namespace {

KinematicChain ur10e() {
  static RobotModel m = RobotModel::from_urdf_file(std::string(METROBOT_DATA_DIR) + "/robots/ur10e.urdf");
  return m.chain("tool0");
}

DriverConfig ur_config(const testutil::FakeUr& fake, json extra = json::object()) {
  DriverConfig c;
  c.section = {{"host", "127.0.0.1"},
               {"rtde_port", fake.port("rtde")},
               {"script_port", fake.port("script")},
               {"dashboard_port", fake.port("dashboard")},
               {"connect_timeout_s", 2}};
  c.section.update(extra);
  c.source = "campaign.yaml";
  return c;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

/// The check only asked: no program and no stopj on the script port, and on
/// the dashboard nothing but queries (never power on, brake release, unlock
/// protective stop, close safety popup or stop).
void expect_only_queries(const testutil::FakeUr& fake) {
  for (const auto& c : fake.commands())
    EXPECT_TRUE(c == "dashboard: robotmode" || c == "dashboard: safetystatus" || c == "dashboard: is in remote control")
        << "the check sent: " << c;
  EXPECT_TRUE(fake.targets().empty()) << "the check sent a move program";
}

}  // namespace

// Ready: the version the fake reports, its modes by name, and the package
// rate measured over the window within 20 % of the configured frequency;
// the arm where the fake started it; no program received.
TEST(HardwareCheck, UrReadyReportsVersionModesAndTheMeasuredRate) {
  struct Case {
    std::string version, family;
    double hz;
  };
  for (const Case& k : {Case{"3.15.7.106", "CB3", 250}, Case{"5.11.1.108", "e-Series", 125}}) {
    testutil::FakeUr fake({"--version", k.version});
    const HardwareStatus s =
        check_driver_hardware(DriverType::Ur, ur_config(fake, {{"rtde_frequency_hz", k.hz}}), ur10e(), 0.5);
    EXPECT_TRUE(s.ready) << s.verdict;
    EXPECT_EQ(s.role, "driver");
    EXPECT_EQ(s.type, "ur");
    EXPECT_EQ(s.name, "127.0.0.1");
    EXPECT_EQ(s.details["controller_version"], k.version);
    EXPECT_EQ(s.details["controller"], k.family);
    EXPECT_EQ(s.details["robot_mode"], 7);
    EXPECT_EQ(s.details["robot_mode_name"], "RUNNING");
    EXPECT_EQ(s.details["safety_mode"], 1);
    EXPECT_EQ(s.details["safety_mode_name"], "NORMAL");
    EXPECT_EQ(s.details["runtime_state_name"], "STOPPED");
    EXPECT_EQ(s.details["rtde_port"], fake.port("rtde"));
    const double rate = s.details["rtde_rate_hz"].get<double>();
    EXPECT_NEAR(rate, k.hz, 0.2 * k.hz) << s.verdict;
    EXPECT_NEAR(s.details["rtde_mean_rate_hz"].get<double>(), k.hz, 0.2 * k.hz) << s.verdict;
    EXPECT_LT(s.details["rtde_last_package_age_s"].get<double>(), 0.05);
    EXPECT_GE(s.details["rate_window_s"].get<double>(), 0.5);
    const std::vector<double> q = s.details["q_rad"], start = {0, -1.57, 1.57, -1.57, -1.57, 0};
    ASSERT_EQ(q.size(), 6u);
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(q[size_t(j)], start[size_t(j)], 1e-12);
    EXPECT_TRUE(contains(s.verdict, "ready: " + k.family + " controller " + k.version)) << s.verdict;
    EXPECT_TRUE(contains(s.verdict, "robot running, safety normal")) << s.verdict;
    char hz[32];
    std::snprintf(hz, sizeof hz, "RTDE %.0f Hz", rate);
    EXPECT_TRUE(contains(s.verdict, hz)) << s.verdict;
    expect_only_queries(fake);
  }
}

// What the controller said, in the verdict; nothing thrown, nothing sent.
TEST(HardwareCheck, UrLocalModeAndRefusedVersionAreNotReadyWithTheControllersWords) {
  {
    testutil::FakeUr fake({"--local-mode"});
    const HardwareStatus s = check_driver_hardware(DriverType::Ur, ur_config(fake), ur10e());
    EXPECT_FALSE(s.ready);
    EXPECT_TRUE(contains(s.verdict, "not ready: ")) << s.verdict;
    EXPECT_TRUE(contains(s.verdict, "Local mode")) << s.verdict;
    EXPECT_TRUE(contains(s.verdict, "Remote Control")) << s.verdict;
    EXPECT_TRUE(contains(s.verdict, "127.0.0.1:" + std::to_string(fake.port("dashboard")))) << s.verdict;
    expect_only_queries(fake);
  }
  {
    testutil::FakeUr fake({"--refuse-version"});
    const HardwareStatus s = check_driver_hardware(DriverType::Ur, ur_config(fake), ur10e());
    EXPECT_FALSE(s.ready);
    EXPECT_TRUE(contains(s.verdict, "refused RTDE protocol version 2")) << s.verdict;
    EXPECT_TRUE(contains(s.verdict, "127.0.0.1:" + std::to_string(fake.port("rtde")))) << s.verdict;
    EXPECT_FALSE(s.details.contains("controller_version"));
    expect_only_queries(fake);
  }
}

// The modes RTDE reports, by name and number; the check does not unlock anything.
TEST(HardwareCheck, UrProtectiveStopOrPowerOffIsNotReadyNamingTheMode) {
  {
    testutil::FakeUr fake({"--safety-mode", "3"});
    const HardwareStatus s = check_driver_hardware(DriverType::Ur, ur_config(fake), ur10e());
    EXPECT_FALSE(s.ready);
    EXPECT_EQ(s.verdict, "not ready: protective stop (safety mode 3)");
    EXPECT_EQ(s.details["safety_mode_name"], "PROTECTIVE_STOP");
    EXPECT_EQ(s.details["controller_version"], "5.11.1.108");
    expect_only_queries(fake);
  }
  {
    testutil::FakeUr fake({"--robot-mode", "3", "--safety-mode", "2"});
    const HardwareStatus s = check_driver_hardware(DriverType::Ur, ur_config(fake), ur10e());
    EXPECT_FALSE(s.ready);
    EXPECT_TRUE(contains(s.verdict, "not ready: reduced (safety mode 2)")) << s.verdict;
    EXPECT_TRUE(contains(s.verdict, "robot power off (robot mode 3)")) << s.verdict;
    EXPECT_EQ(s.details["robot_mode_name"], "POWER_OFF");
    expect_only_queries(fake);
  }
}

// A stream that closes after 20 packages delivers far less than 125 Hz over
// the window; a controller nobody runs is named with its address.
TEST(HardwareCheck, UrStreamThatStopsOrNobodyListeningIsNotReady) {
  {
    testutil::FakeUr fake({"--close-after", "20"});
    const HardwareStatus s = check_driver_hardware(DriverType::Ur, ur_config(fake), ur10e(), 0.5);
    EXPECT_FALSE(s.ready);
    EXPECT_LE(s.details["rtde_packages"].get<long>(), 20);
    EXPECT_LT(s.details["rtde_mean_rate_hz"].get<double>(), 41.0);
    EXPECT_GT(s.details["rtde_last_package_age_s"].get<double>(), 0.3);
    EXPECT_TRUE(contains(s.verdict, "of the 125 Hz asked")) << s.verdict;
    EXPECT_TRUE(contains(s.verdict, "the stream stopped")) << s.verdict;
  }
  const int port = testutil::closed_port();
  DriverConfig c;
  c.section = {{"host", "127.0.0.1"}, {"rtde_port", port}, {"connect_timeout_s", 1}};
  c.source = "campaign.yaml";
  const HardwareStatus s = check_driver_hardware(DriverType::Ur, c, ur10e());
  EXPECT_FALSE(s.ready);
  EXPECT_TRUE(contains(s.verdict, "UR controller 127.0.0.1:" + std::to_string(port) + " (RTDE)")) << s.verdict;
  EXPECT_EQ(s.details["error"].get<std::string>(), s.verdict.substr(std::string("not ready: ").size()));
}

// A section that does not parse, or a robot that is not a UR arm, is the
// configuration's fault: InputError naming the key and the file.
TEST(HardwareCheck, BadDriverSectionOrChainIsAnInputError) {
  DriverConfig c;
  c.section = {{"rtde_prot", 30004}};
  c.source = "campaign.yaml";
  try {
    check_driver_hardware(DriverType::Ur, c, ur10e());
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "driver.rtde_prot");
    EXPECT_EQ(e.file(), "campaign.yaml");
  }
  testutil::FakeUr fake({});
  try {
    check_driver_hardware(DriverType::Ur, ur_config(fake), testutil::panda());
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "driver.type");
    EXPECT_EQ(e.file(), "campaign.yaml");
    EXPECT_TRUE(contains(e.message(), "has 7")) << e.what();
  }
  expect_only_queries(fake);
}

TEST(HardwareCheck, SimulatedTypesHaveNothingToConnect) {
  const HardwareStatus d = check_driver_hardware(DriverType::Simulated, DriverConfig{}, testutil::panda());
  EXPECT_TRUE(d.ready);
  EXPECT_EQ(d.type, "simulated");
  EXPECT_EQ(d.verdict, "simulated: nothing to connect");
  DeviceConfig mic;
  mic.section = {{"source", "monopole:0.5,0,0.4"}, {"frequencies", "500,1000"}};
  for (auto [type, cfg] : {std::pair{DeviceType::Simulated, DeviceConfig{}}, std::pair{DeviceType::Microphone, mic}}) {
    const HardwareStatus s = check_device_hardware(type, cfg);
    EXPECT_TRUE(s.ready);
    EXPECT_EQ(s.role, "device");
    EXPECT_EQ(s.type, to_string(type));
    EXPECT_EQ(s.verdict, "simulated: nothing to connect");
  }
  DeviceConfig bad;
  bad.section = {{"settle_time", 1}};
  bad.source = "campaign.yaml";
  try {
    check_device_hardware(DeviceType::Simulated, bad);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "device.settle_time");
  }
}

// The reference device answers its hello with the name and settle time it
// was started with; nobody listening, or another protocol version, is not
// ready naming the address and what the device said.
TEST(HardwareCheck, ServiceDeviceReadyThroughTheReferenceDeviceAndNotWithoutIt) {
  const std::string device = std::string(METROBOT_SOURCE_DIR) + "/examples/devices/reference_device.py";
  DeviceConfig c;
  c.section = {{"launch_command", {"/usr/bin/python3", device, "--name", "hw-sensor", "--settle", "0.25"}},
               {"connect_timeout_s", 5}};
  HardwareStatus s = check_device_hardware(DeviceType::Service, c);
  EXPECT_TRUE(s.ready) << s.verdict;
  EXPECT_EQ(s.details["device_name"], "hw-sensor");
  EXPECT_DOUBLE_EQ(s.details["settle_time_s"].get<double>(), 0.25);
  EXPECT_EQ(s.verdict, "ready: 'hw-sensor' answers, settle time 0.25 s");

  c.section["launch_command"] = {"/usr/bin/python3", device, "--protocol-version", "2"};
  s = check_device_hardware(DeviceType::Service, c);
  EXPECT_FALSE(s.ready);
  EXPECT_TRUE(contains(s.verdict, "the device speaks version 2, metrobot speaks version 1")) << s.verdict;

  const int port = testutil::closed_port();
  c.section = {{"port", port}, {"connect_timeout_s", 0.5}, {"retries", 0}};
  s = check_device_hardware(DeviceType::Service, c);
  EXPECT_FALSE(s.ready);
  EXPECT_EQ(s.name, "127.0.0.1:" + std::to_string(port));
  EXPECT_TRUE(contains(s.verdict, "not ready: ")) << s.verdict;
  EXPECT_TRUE(contains(s.verdict, "127.0.0.1:" + std::to_string(port))) << s.verdict;
  EXPECT_TRUE(contains(s.verdict, "not reachable")) << s.verdict;
}

// No JACK server of that name (and none started): the card is not there.
TEST(HardwareCheck, SoundCardOnJackWithoutAServerIsNotReadyNamingTheHostApi) {
  ::setenv("JACK_DEFAULT_SERVER", "metrobot-hwcheck-absent", 1);
  ::setenv("JACK_NO_START_SERVER", "1", 1);
  DeviceConfig c;
  c.section = {{"host_api", "jack"}, {"frequencies", "1000"}, {"jack_client_name", "mb-hwcheck"}};
  c.source = "campaign.yaml";
  const HardwareStatus s = check_device_hardware(DeviceType::SoundCard, c);
  EXPECT_FALSE(s.ready);
  EXPECT_EQ(s.type, "soundcard");
  EXPECT_EQ(s.name, "default (jack)");
  EXPECT_TRUE(contains(s.verdict, "not ready: device.host_api: ")) << s.verdict;
  EXPECT_TRUE(contains(s.verdict, "jack")) << s.verdict;
  ASSERT_TRUE(s.details["portaudio_devices"].is_array());
  for (const auto& d : s.details["portaudio_devices"]) EXPECT_FALSE(contains(d.get<std::string>(), "JACK")) << d;
}
