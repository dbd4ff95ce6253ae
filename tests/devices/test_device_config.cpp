// The devices' and drivers' option sections on the config archive (issue
// 11.6, core/config_json.hpp): every type's effective configuration reads
// back to itself and is accepted by the strict reader, the shipped examples'
// device and driver sections round-trip, an unknown key is named by its key
// path with the type's keys, and the campaign records keep their keys.
#include <algorithm>
#include <filesystem>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/devices/depth_camera_device.hpp"
#include "metrobot/devices/registry.hpp"
#include "test_util.hpp"

using namespace metrobot;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

const std::string kSrc = METROBOT_SOURCE_DIR;

/// The smallest section each type accepts.
json minimal_section(dev::DeviceType t) {
  switch (t) {
    case dev::DeviceType::Service:
      return {{"port", 5555}};
    case dev::DeviceType::Microphone:
      return {{"source", "monopole:0.5,0,0.4"}, {"frequencies", "500,1000"}};
    case dev::DeviceType::SoundCard:
      return {{"frequencies", "500,1000"}};
    case dev::DeviceType::NatNet:
      return {{"markers", std::string(METROBOT_DATA_DIR) + "/tools/markers7.yaml"}};
    case dev::DeviceType::Tracker: {  // a truth file as calibrate simulate writes it
      static const std::string truth = [] {
        const std::string p = testutil::temp_dir("device-config") + "/truth.json";
        testutil::spit(p, R"({"T_tracker_base": [[1,0,0,0],[0,1,0,0],[0,0,1,2],[0,0,0,1]],
                              "markers": [[0.05,0,0],[0,0.05,0],[0,0,0.05]]})");
        return p;
      }();
      return {{"truth", truth}};
    }
    default:
      return json::object();
  }
}

dev::DeviceConfig device_config(const json& section) {
  dev::DeviceConfig c;
  c.section = section;
  c.source = "campaign.yaml";
  c.bunny_path = kSrc + "/data/objects/bunny.ply";
  return c;
}

InputError device_error(dev::DeviceType t, const json& section) {
  try {
    dev::check_device_config(t, device_config(section));
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError for " << section.dump();
  return InputError("", 0, "", "");
}

/// The value of `key`, null when absent.
json at(const json& j, const std::string& key) { return j.contains(key) ? j.at(key) : json(); }

std::vector<std::string> keys_of(const json& j) {
  std::vector<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.push_back(it.key());
  std::sort(k.begin(), k.end());
  return k;
}

/// The effective configuration reads back to itself, and every key given is in it with its value.
void expect_device_round_trip(dev::DeviceType t, const json& section, const std::string& what) {
  SCOPED_TRACE(what + ": " + section.dump());
  const json eff = dev::effective_device_config(t, device_config(section));
  EXPECT_EQ(at(eff, "type"), dev::to_string(t));
  EXPECT_NO_THROW(dev::check_device_config(t, device_config(eff)));
  EXPECT_EQ(dev::effective_device_config(t, device_config(eff)), eff);
  for (auto it = section.begin(); it != section.end(); ++it)
    if (it.key() != "kind") {
      EXPECT_EQ(at(eff, it.key()), it.value()) << it.key();
    }
}

}  // namespace

TEST(DeviceConfig, EveryTypesEffectiveConfigurationReadsBackToItselfWithEveryKey) {
  const std::map<std::string, std::vector<std::string>> expected = {
      {"simulated", {"failure_probability", "measure_time_s", "seed", "settle_time_s", "type"}},
      {"service",
       {"connect_timeout_s", "host", "launch_command", "port", "reply_timeout_s", "retries", "retry_backoff_s",
        "settle_time_s", "type"}},
      {"microphone",
       {"biased", "density", "frequencies", "measure_time_s", "probe", "seed", "settle_time_s", "sigma_measure",
        "sigma_position", "sigma_velocity", "sound_speed", "source", "type"}},
      {"depth_camera",
       {"T_tool_camera", "camera", "max_range_m", "measure_time_s", "min_range_m", "noise", "object", "object_pose",
        "object_size_m", "seed", "settle_time_s", "sigma_rotation_rad", "sigma_translation_m", "type"}},
      {"soundcard",
       {"calibration", "device", "farina", "frequencies", "host_api", "jack_client_name", "microphone_channel",
        "output_channel", "preroll_s", "reference_calibration", "reference_channel", "sample_rate", "save_recordings",
        "settle_time_s", "stream_timeout_s", "sweep", "tail_s", "type"}},
      {"natnet",
       {"command_port", "connect_timeout_s", "data_port", "frame_timeout_s", "frames", "local_address", "markers",
        "match_tolerance_m", "min_visible_fraction", "multicast", "multicast_group", "rigid_body", "server_address",
        "settle_time_s", "type"}},
      {"tracker",
       {"frames", "measure_time_s", "noise_m", "occlusion_probability", "outlier_magnitude_m", "outlier_probability",
        "seed", "settle_time_s", "truth", "type"}}};
  for (const auto& name : dev::device_type_names()) {
    const dev::DeviceType t = dev::device_type_from_string(name);
    expect_device_round_trip(t, minimal_section(t), name);
    EXPECT_EQ(keys_of(dev::effective_device_config(t, device_config(minimal_section(t)))), expected.at(name));
  }
  // The documented defaults, as the effective configuration shows them.
  const json sim = dev::effective_device_config(dev::DeviceType::Simulated, device_config(json::object()));
  EXPECT_EQ(at(sim, "settle_time_s"), 0.2);
  EXPECT_EQ(at(sim, "measure_time_s"), 0.3);
  const json cam = dev::effective_device_config(dev::DeviceType::DepthCamera, device_config(json::object()));
  EXPECT_EQ(at(cam, "camera"), "d435");
  EXPECT_EQ(at(cam, "object_pose"), json({0.45, 0.0, 0.1, 0.0, 0.0, 0.0}));
  const json card = dev::effective_device_config(dev::DeviceType::SoundCard, device_config({{"frequencies", "1000"}}));
  EXPECT_EQ(at(card, "sweep"), json({{"amplitude", 0.5},
                                     {"duration", 2.0},
                                     {"f1", 50.0},
                                     {"f2", 20000.0},
                                     {"fade_in", 0.05},
                                     {"fade_out", 0.01},
                                     {"synchronized", true}}));
  EXPECT_EQ(at(card, "tail_s"), 1.0);
  EXPECT_EQ(at(card, "reference_channel"), 2);
  const json svc = dev::effective_device_config(dev::DeviceType::Service, device_config({{"port", 1}}));
  EXPECT_EQ(at(svc, "host"), "127.0.0.1");
  EXPECT_EQ(at(svc, "retries"), 2);
  // Values away from the defaults.
  expect_device_round_trip(dev::DeviceType::Service,
                           {{"kind", "service"},
                            {"host", "::1"},
                            {"port", 0},
                            {"launch_command", json::array({"python3", "dev.py", "--port", "0"})},
                            {"reply_timeout_s", 0.1 + 0.2},
                            {"retries", 5}},
                           "service");
  expect_device_round_trip(dev::DeviceType::Microphone,
                           {{"source", "monopole:0.5,0,0.4"},
                            {"frequencies", "250,1000.5"},
                            {"sigma_position", 1e-3},
                            {"biased", true},
                            {"sound_speed", 340.0},
                            {"seed", 9}},
                           "microphone");
  expect_device_round_trip(dev::DeviceType::DepthCamera,
                           {{"camera", "d405"},
                            {"noise", false},
                            {"object", "sphere:0.05"},
                            {"object_pose", {0.5, -0.25, 0.125, 0.0, 0.0, 0.0}},
                            {"sigma_rotation_rad", 0.002},
                            {"seed", 11}},
                           "depth camera");
  // A rotated camera mount reads back to the same transform.
  dev::DeviceConfig c = device_config({{"T_tool_camera", {0.01, 0.02, 0.03, 0.5, -0.25, 1.0}}});
  const json eff = dev::effective_device_config(dev::DeviceType::DepthCamera, c);
  const auto a = dev::DepthCameraDeviceOptions::from_json(c.section, c.source);
  const auto b = dev::DepthCameraDeviceOptions::from_json(eff, c.source);
  EXPECT_LT((a.T_tool_camera.matrix() - b.T_tool_camera.matrix()).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(DeviceConfig, TheDriversEffectiveConfigurationReadsBackAndTheRecordsKeepTheirKeys) {
  for (const auto& name : dev::driver_type_names()) {
    const dev::DriverType t = dev::driver_type_from_string(name);
    dev::DriverConfig c;
    const bool ur = t == dev::DriverType::Ur;
    c.section = ur ? json{{"host", "10.1.2.3"}, {"rtde_frequency_hz", 500.0}}
                   : json{{"time_scale", 0.01}, {"timeout_probability", 0.1 + 0.2}};
    const json eff = dev::effective_driver_config(t, c);
    EXPECT_EQ(at(eff, "type"), name);
    for (const auto& [k, v] : c.section.items()) EXPECT_EQ(at(eff, k), v) << name << " " << k;
    EXPECT_EQ(at(eff, "acceleration_limit_rad_s2"), 10.0);  // the default
    dev::DriverConfig back = c;
    back.section = eff;
    EXPECT_NO_THROW(dev::check_driver_config(t, back));
    EXPECT_EQ(dev::effective_driver_config(t, back), eff);
  }
  // The campaign definition records (their hash identifies a campaign): unchanged keys.
  dev::DriverConfig d;
  EXPECT_EQ(
      keys_of(dev::driver_record(dev::DriverType::Simulated, d)),
      (std::vector<std::string>{"acceleration_limit_rad_s2", "default_velocity_limit_rad_s",
                                "protective_stop_probability", "seed", "time_scale", "timeout_probability", "type"}));
  dev::DeviceConfig s = device_config({{"seed", 3}});
  s.time_scale = 0.5;
  const json rec = dev::device_record(dev::DeviceType::Simulated, s);
  EXPECT_EQ(keys_of(rec), (std::vector<std::string>{"failure_probability", "measure_time_s", "seed", "settle_time_s",
                                                    "time_scale", "type"}));
  EXPECT_EQ(at(rec, "time_scale"), 0.5);
  EXPECT_EQ(at(rec, "seed"), 3);
}

TEST(DeviceConfig, EveryExampleDeviceAndDriverSectionRoundTrips) {
  int devices = 0, drivers = 0;
  for (const auto& e : fs::directory_iterator(kSrc + "/examples")) {
    if (e.path().extension() != ".yaml") continue;
    const std::string path = e.path().string();
    const YAML::Node root = load_yaml_file(path);
    if (const YAML::Node d = root["device"]) {
      const json section = config::yaml_to_json(d);
      expect_device_round_trip(dev::device_type_from_string(section.value("type", "simulated")), section, path);
      ++devices;
    }
    if (const YAML::Node d = root["driver"]) {
      dev::DriverConfig c;
      c.section = config::yaml_to_json(d);
      c.source = path;
      const dev::DriverType t = dev::driver_type_from_string(c.section.value("type", "simulated"));
      const json eff = dev::effective_driver_config(t, c);
      for (auto it = c.section.begin(); it != c.section.end(); ++it) EXPECT_EQ(at(eff, it.key()), it.value()) << path;
      dev::DriverConfig back = c;
      back.section = eff;
      EXPECT_EQ(dev::effective_driver_config(t, back), eff) << path;
      ++drivers;
    }
  }
  EXPECT_GE(devices, 5);  // campaign-{acoustic,depth-camera,joints,microphone,sphere}.yaml
  EXPECT_GE(drivers, 5);
}

TEST(DeviceConfig, AnUnknownKeyIsNamedByItsKeyPathWithTheTypesKeys) {
  const std::map<std::string, std::string> what = {
      {"simulated", "the simulated device"}, {"service", "the measurement service"}, {"microphone", "a microphone"},
      {"depth_camera", "a depth camera"},    {"soundcard", "a sound card"},          {"natnet", "the NatNet tracker"},
      {"tracker", "the simulated tracker"}};
  for (const auto& name : dev::device_type_names()) {
    const dev::DeviceType t = dev::device_type_from_string(name);
    json section = minimal_section(t);
    section["seettle_time_s"] = 0.1;
    const InputError e = device_error(t, section);
    EXPECT_EQ(e.field(), "device.seettle_time_s") << name;
    EXPECT_EQ(e.file(), "campaign.yaml") << name;
    EXPECT_EQ(e.message().rfind("unknown key for " + what.at(name) + " (", 0), 0u) << e.message();
    EXPECT_NE(e.message().find("settle_time_s"), std::string::npos) << e.message();
    EXPECT_NE(e.message().find("did you mean 'settle_time_s'"), std::string::npos) << e.message();
  }
  dev::DriverConfig d;
  d.section = {{"time_scael", 1}};
  try {
    dev::check_driver_config(dev::DriverType::Simulated, d);
    ADD_FAILURE() << "accepted driver.time_scael";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "driver.time_scael");
    EXPECT_EQ(e.message(),
              "unknown key for the simulated driver (time_scale, acceleration_limit_rad_s2, "
              "default_velocity_limit_rad_s, protective_stop_probability, timeout_probability, seed) "
              "(did you mean 'time_scale'?)");
  }
  // The checks after the reader keep their messages.
  EXPECT_EQ(device_error(dev::DeviceType::Microphone, {{"frequencies", "1000"}}).message(),
            "a microphone campaign needs a source spec");
  EXPECT_EQ(device_error(dev::DeviceType::Microphone, {{"source", "monopole:0.5,0,0.4"}}).field(),
            "device.frequencies");
  EXPECT_EQ(device_error(dev::DeviceType::Service, {{"port", 1}, {"host", "10.0.0.1"}}).field(), "device.host");
  EXPECT_EQ(device_error(dev::DeviceType::DepthCamera, {{"object_size_m", -1}}).field(), "device.object_size_m");
}
