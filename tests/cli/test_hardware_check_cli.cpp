// `metrobot hardware check CONFIG [--json]` as a user runs it, against the
// fake UR controller (tests/support/fake_ur_controller.cpp): exit 0 with the
// table when the arm and the device are ready, 6 with the controller's words
// when the pendant is in Local mode or the device is not listening, 2 naming
// the file, line and key for a section that does not parse; --json one entry
// per role. No program reaches the controller and nothing is written.
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fake_ur.hpp"
#include "test_util.hpp"

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::string yaml(const testutil::FakeUr& fake, const std::string& device = "{type: simulated}",
                 const std::string& driver_extra = "") {
  std::ostringstream y;
  y << "campaign: {id: hwcheck}\n"
       "robot: {urdf: ur10e, tool_link: tool0, home: [0, -1.57, 1.57, -1.57, -1.57, 0]}\n"
       "trajectory:\n  type: joints\n  waypoints:\n    - [0.1, -1.5, 1.57, -1.57, -1.57, 0]\n"
    << "driver: {type: ur, host: 127.0.0.1, rtde_port: " << fake.port("rtde")
    << ", script_port: " << fake.port("script") << ", dashboard_port: " << fake.port("dashboard")
    << ", connect_timeout_s: 2" << driver_extra << "}\n"
    << "device: " << device << "\n";
  return y.str();
}

/// The files in `dir`, by name.
std::vector<std::string> files_in(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  return out;
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

// Ready: exit 0, a header and one row per role with their verdicts starting
// in the same column, and the summary line; the directory holds only the YAML.
TEST(HardwareCheckCli, ReadyArmAndDeviceExitZeroWithTheTable) {
  testutil::FakeUr fake({"--version", "5.12.2.1101"});
  const auto base = testutil::temp_dir("hwcheck-cli");
  const std::string cfg = base + "/campaign.yaml";
  testutil::spit(cfg, yaml(fake));
  const auto r = testutil::run_cli({"-q", "hardware", "check", cfg});
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const auto lines = testutil::lines_of(r.out);
  ASSERT_EQ(lines.size(), 5u) << r.out;
  EXPECT_EQ(lines[0], "hardware check " + cfg);
  EXPECT_TRUE(has(lines[1], "role") && has(lines[1], "type") && has(lines[1], "address/name")) << r.out;
  EXPECT_EQ(lines[2].rfind("  driver  ur ", 0), 0u) << r.out;
  EXPECT_TRUE(has(lines[2], "127.0.0.1")) << r.out;
  EXPECT_TRUE(has(lines[2], "ready: e-Series controller 5.12.2.1101, robot running, safety normal, RTDE 1")) << r.out;
  EXPECT_EQ(lines[3].rfind("  device  simulated ", 0), 0u) << r.out;
  EXPECT_TRUE(has(lines[3], "simulated: nothing to connect")) << r.out;
  const size_t col = lines[1].find("verdict");
  EXPECT_EQ(lines[2].find("ready: e-Series"), col) << r.out;
  EXPECT_EQ(lines[3].find("simulated: nothing"), col) << r.out;
  EXPECT_EQ(lines[4], "all 2 ready; nothing was moved");
  EXPECT_TRUE(fake.targets().empty()) << "hardware check sent a move program";
  EXPECT_EQ(files_in(base), std::vector<std::string>{"campaign.yaml"});
  fs::remove_all(base);
}

// Local mode: exit 6 (not ready), the controller's reason in the driver's
// row, the summary naming what is not ready; the device still checked.
TEST(HardwareCheckCli, LocalModeOrAnAbsentDeviceIsExitSix) {
  const auto base = testutil::temp_dir("hwcheck-cli-local");
  const std::string cfg = base + "/campaign.yaml";
  {
    testutil::FakeUr fake({"--local-mode"});
    testutil::spit(cfg, yaml(fake));
    const auto r = testutil::run_cli({"-q", "hardware", "check", cfg});
    EXPECT_EQ(r.status, 6) << r.out << r.err;
    EXPECT_TRUE(has(r.out, "not ready: UR controller 127.0.0.1:" + std::to_string(fake.port("dashboard")))) << r.out;
    EXPECT_TRUE(has(r.out, "the robot is in Local mode")) << r.out;
    EXPECT_TRUE(has(r.out, "simulated: nothing to connect")) << r.out;
    EXPECT_TRUE(has(r.out, "NOT READY: driver ur; nothing was moved (exit 6)")) << r.out;
    EXPECT_TRUE(fake.targets().empty());
  }
  {
    testutil::FakeUr fake({});
    const int port = testutil::closed_port();
    testutil::spit(cfg, yaml(fake, "{type: service, port: " + std::to_string(port) + ", connect_timeout_s: 0.5}"));
    const auto r = testutil::run_cli({"-q", "hardware", "check", cfg, "--json"});
    EXPECT_EQ(r.status, 6) << r.out << r.err;
    const json j = json::parse(r.out);
    EXPECT_FALSE(j["ready"].get<bool>());
    EXPECT_EQ(j["exit_status"], 6);
    ASSERT_EQ(j["hardware"].size(), 2u);
    EXPECT_TRUE(j["hardware"][0]["ready"].get<bool>()) << j.dump(1);
    EXPECT_FALSE(j["hardware"][1]["ready"].get<bool>());
    EXPECT_EQ(j["hardware"][1]["name"], "127.0.0.1:" + std::to_string(port));
    EXPECT_TRUE(has(j["hardware"][1]["verdict"], "not reachable")) << j.dump(1);
    EXPECT_TRUE(fake.targets().empty());
  }
  EXPECT_EQ(files_in(base), std::vector<std::string>{"campaign.yaml"});
  fs::remove_all(base);
}

// A key the driver does not know, a YAML that does not parse, a robot link
// that does not exist: exit 2 naming file:line and the key; nothing connected.
TEST(HardwareCheckCli, MalformedConfigIsExitTwoNamingTheFileLineAndKey) {
  testutil::FakeUr fake({});
  const auto base = testutil::temp_dir("hwcheck-cli-bad");
  const std::string cfg = base + "/campaign.yaml";
  testutil::spit(cfg, yaml(fake, "{type: simulated}", ", rtde_prot: 1"));
  auto r = testutil::run_cli({"-q", "hardware", "check", cfg});
  EXPECT_EQ(r.status, 2) << r.out << r.err;
  EXPECT_TRUE(has(r.err, cfg + ":7")) << r.err;  // the driver's line
  EXPECT_TRUE(has(r.err, "driver.rtde_prot")) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;

  std::string text = yaml(fake);
  text.replace(text.find("tool_link: tool0"), 16, "tool_link: tool9");
  testutil::spit(cfg, text);
  r = testutil::run_cli({"-q", "hardware", "check", cfg});
  EXPECT_EQ(r.status, 2) << r.out << r.err;
  EXPECT_TRUE(has(r.err, cfg + ":2")) << r.err;
  EXPECT_TRUE(has(r.err, "robot.tool_link")) << r.err;

  testutil::spit(cfg, "campaign: {id: x\nrobot: [\n");
  r = testutil::run_cli({"-q", "hardware", "check", cfg});
  EXPECT_EQ(r.status, 2) << r.out << r.err;
  EXPECT_TRUE(has(r.err, cfg)) << r.err;
  EXPECT_TRUE(fake.targets().empty());
  fs::remove_all(base);
}

// --json: one entry per role with what the controller reported.
TEST(HardwareCheckCli, JsonHasOneEntryPerRole) {
  testutil::FakeUr fake({"--version", "3.15.8.106"});
  const auto base = testutil::temp_dir("hwcheck-cli-json");
  const std::string cfg = base + "/campaign.yaml";
  testutil::spit(cfg, yaml(fake, "{type: simulated}", ", rtde_frequency_hz: 125"));
  const auto r = testutil::run_cli({"-q", "hardware", "check", cfg, "--json"});
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["config"], cfg);
  EXPECT_TRUE(j["ready"].get<bool>());
  EXPECT_EQ(j["exit_status"], 0);
  ASSERT_EQ(j["hardware"].size(), 2u);
  const json& d = j["hardware"][0];
  EXPECT_EQ(d["role"], "driver");
  EXPECT_EQ(d["type"], "ur");
  EXPECT_EQ(d["details"]["controller_version"], "3.15.8.106");
  EXPECT_EQ(d["details"]["controller"], "CB3");
  EXPECT_EQ(d["details"]["dashboard_port"], fake.port("dashboard"));
  EXPECT_NEAR(d["details"]["rtde_rate_hz"].get<double>(), 125, 25);
  EXPECT_EQ(j["hardware"][1]["role"], "device");
  EXPECT_EQ(j["hardware"][1]["type"], "simulated");
  EXPECT_TRUE(j["hardware"][1]["ready"].get<bool>());
  EXPECT_TRUE(fake.targets().empty());
  fs::remove_all(base);
}
