// The microphone device with `probe: pu`: its file carries the pressure (read
// by the pressure readers as before) and the particle velocity along the
// tool's z axis against the analytic field; a bad probe name is refused.
#include <filesystem>

#include <gtest/gtest.h>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/pu_probe.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/devices/microphone_device.hpp"
#include "metrobot/devices/registry.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;
namespace fs = std::filesystem;

TEST(PuDevice, WritesPressureAndAxialVelocity) {
  const fs::path dir = fs::temp_directory_path() / "metrobot_test_pu_device";
  fs::remove_all(dir);
  fs::create_directories(dir);
  dev::DeviceConfig cfg;
  cfg.section = {{"source", "monopole:0.5,0,0.4,1+pointdipole:0.52,0.01,0.4,0,0,1,0.02"},
                 {"frequencies", "500,2000"},
                 {"probe", "pu"},
                 {"settle_time_s", 0},
                 {"measure_time_s", 0}};
  auto d = dev::make_device(dev::DeviceType::Microphone, cfg);
  exec::MeasurementRequest req;
  req.waypoint_id = 3;
  req.data_dir = dir.string();
  const Vec3 x(0.6, 0.05, 0.45), inward = (Vec3(0.5, 0, 0.4) - x).normalized();
  req.T_base_tool = probe_pose(x, inward);
  const auto reply = d->measure(req);
  ASSERT_EQ(reply.status, exec::MeasureStatus::Ok) << reply.message;
  ASSERT_EQ(reply.files.size(), 1u);
  const std::string text = read_text_file((dir / reply.files[0].path).string());
  const auto rows = parse_pu_csv(text, "wp.csv");
  ASSERT_EQ(rows.size(), 2u);
  const auto src = parse_source_spec(cfg.section["source"].get<std::string>(), "test");
  for (const auto& r : rows) {
    EXPECT_LT((r.axis - inward).norm(), 1e-12);
    const cd u = inward.cast<cd>().dot(particle_velocity(src, x, r.frequency_hz, Medium{}));
    EXPECT_LT(std::abs(r.velocity_m_s - u), 1e-12 * std::abs(u));
    EXPECT_LT(std::abs(r.pressure_pa - pressure(src, x, r.frequency_hz, Medium{})), 1e-12);
  }
  EXPECT_EQ(parse_measurements_csv(text, "wp.csv").size(), 2u);  // pressure readers read it as before
  const auto j = dev::MicrophoneDeviceOptions::from_json(cfg.section, "c.yaml").to_json();
  EXPECT_EQ(j["probe"], "pu");
  cfg.section.erase("probe");
  // Absent, a pressure probe; the effective configuration names it (every key, as every device's does).
  EXPECT_EQ(dev::MicrophoneDeviceOptions::from_json(cfg.section, "c.yaml").to_json()["probe"], "pressure");
  cfg.section["probe"] = "velocity";
  try {
    dev::MicrophoneDeviceOptions::from_json(cfg.section, "c.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "device.probe");
    EXPECT_EQ(e.file(), "c.yaml");
  }
  fs::remove_all(dir);
}
