// The NatNet measurement device (natnet_device.hpp): markers matched to the
// tool's layout by their distances whatever order the tracker has them in,
// frames averaged, occlusions NaN; a rigid body that is not streamed or does
// not match the layout is refused when the device is made.
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "fake_natnet.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "metrobot/devices/hardware_check.hpp"
#include "metrobot/devices/natnet_device.hpp"
#include "metrobot/devices/registry.hpp"
#include "test_util.hpp"

using namespace metrobot;
namespace fs = std::filesystem;

namespace {

const std::string kMarkers = std::string(METROBOT_DATA_DIR) + "/tools/markers7.yaml";

std::vector<Vec3> layout() { return read_point_list_yaml(kMarkers, "markers"); }

/// The tool at a pose, its markers in the order `order` (tracker's index -> layout index).
testutil::NatNetScene tool_scene(const std::vector<int>& order, int id = 3) {
  const auto l = layout();
  testutil::NatNetSceneBody b{id,
                              "tool",
                              Eigen::Vector3d(0.4, -0.2, 1.1),
                              Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())),
                              {}};
  for (int i : order) b.markers.push_back(l[size_t(i)]);
  return {{b}, {}};
}

std::unique_ptr<exec::MeasurementDevice> device(const testutil::FakeNatNet& fake, nlohmann::json extra) {
  dev::DeviceConfig c;
  c.section = {{"type", "natnet"},         {"command_port", fake.command_port()},
               {"data_port", 0},           {"markers", kMarkers},
               {"connect_timeout_s", 1.0}, {"settle_time_s", 0}};
  for (auto it = extra.begin(); it != extra.end(); ++it) c.section[it.key()] = it.value();
  c.source = "campaign.yaml";
  return dev::make_device(dev::DeviceType::NatNet, c);
}

struct Row {
  Vec3 p;
  double spread;
  int frames;
};
std::vector<Row> rows_of(const std::string& path) {
  std::vector<Row> out;
  const auto lines = testutil::lines_of(testutil::slurp(path));
  EXPECT_EQ(lines.at(0), "marker,x,y,z,spread_m,frames");
  for (size_t i = 1; i < lines.size(); ++i) {
    double m, x, y, z, s;
    int n;
    EXPECT_EQ(std::sscanf(lines[i].c_str(), "%lf,%lf,%lf,%lf,%lf,%d", &m, &x, &y, &z, &s, &n), 6) << lines[i];
    out.push_back({Vec3(x, y, z), s, n});
  }
  return out;
}

}  // namespace

TEST(NatNetDevice, MatchingByDistancesFindsEachMarkerWithNoiseMissingAndExtraPoints) {
  const auto l = layout();
  std::mt19937_64 rng(2);
  std::normal_distribution<double> n(0, 2e-4);
  const Eigen::Isometry3d T = Eigen::Translation3d(1, 2, 0.5) * Eigen::AngleAxisd(2.0, Vec3(0.3, -1, 0.2).normalized());
  // The tracker's points: layout markers 5, 0, 3, 6, 1 (2 and 4 hidden), a stray reflection, shuffled.
  const std::vector<int> shown = {5, 0, 3, 6, 1};
  std::vector<Vec3> pts;
  for (int i : shown) pts.push_back(T * l[size_t(i)] + Vec3(n(rng), n(rng), n(rng)));
  pts.insert(pts.begin() + 2, Vec3(1.05, 2.02, 0.61));
  const std::vector<int> m = dev::match_markers_by_distance(l, pts, 0.002);
  ASSERT_EQ(m.size(), l.size());
  const std::vector<int> expected = {1, 5, -1, 3, -1, 0, 4};  // layout marker -> index in pts
  EXPECT_EQ(m, expected);
  EXPECT_TRUE(dev::match_markers_by_distance(l, {pts[0], pts[1]}, 0.002).empty());  // two points tell nothing
}

TEST(NatNetDevice, AveragesTheFramesInTheLayoutsOrder) {
  const std::vector<int> order = {4, 2, 6, 0, 1, 5, 3};  // Motive's marker k is layout marker order[k]
  const testutil::NatNetScene scene = tool_scene(order);
  testutil::FakeNatNet fake(scene, {"--rate", "500", "--noise", "0.0002", "--seed", "3"});
  auto d = device(fake, {{"rigid_body", 3}, {"frames", 50}});
  std::string why;
  EXPECT_TRUE(d->check_ready(&why)) << why;
  const std::string dir = testutil::temp_dir("natnet-device");
  fs::create_directories(dir);
  exec::MeasurementRequest req;
  req.data_dir = dir;
  req.waypoint_id = 7;
  const exec::MeasurementReply r = d->measure(req);
  ASSERT_EQ(r.status, exec::MeasureStatus::Ok) << r.message;
  ASSERT_EQ(r.files.size(), 1u);
  EXPECT_EQ(r.files[0].path, "wp_00007.csv");
  const auto rows = rows_of(dir + "/wp_00007.csv");
  ASSERT_EQ(rows.size(), 7u);
  for (size_t k = 0; k < order.size(); ++k) {
    const size_t i = size_t(order[k]);  // layout index
    // 50 frames of 0.2 mm per axis: the mean within 5 sigma / sqrt(50) per axis
    EXPECT_LT((rows[i].p - scene.bodies[0].marker(k)).norm(), 5 * 2e-4 * std::sqrt(3.0 / 50)) << "marker " << i + 1;
    EXPECT_NEAR(rows[i].spread, 2e-4 * std::sqrt(3.0), 0.6e-4);
    EXPECT_EQ(rows[i].frames, 50);
  }
  EXPECT_EQ(r.metadata["markers_seen"].get<int>(), 7);
  fs::remove_all(dir);
}

TEST(NatNetDevice, AToolHiddenInMostFramesIsAFailedMeasurementAndAMissingBodyIsRefused) {
  const testutil::NatNetScene scene = tool_scene({0, 1, 2, 3, 4, 5, 6});
  testutil::FakeNatNet fake(scene, {"--rate", "500", "--drop-fraction", "0.7", "--seed", "9"});
  auto d = device(fake, {{"rigid_body", 3}, {"frames", 100}, {"min_visible_fraction", 0.5}});
  const std::string dir = testutil::temp_dir("natnet-occluded");
  fs::create_directories(dir);
  exec::MeasurementRequest req;
  req.data_dir = dir;
  req.waypoint_id = 0;
  // Each frame hides each marker with probability 0.7: seen in about 30 of 100 frames, under half, so
  // no marker counts as seen and the measurement fails (never a row of NaN recorded as measured).
  const exec::MeasurementReply r = d->measure(req);
  EXPECT_EQ(r.status, exec::MeasureStatus::Failed);
  EXPECT_NE(r.message.find("the tool is not seen: 0 of its 7 markers"), std::string::npos) << r.message;
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
  try {
    device(fake, {{"rigid_body", 4}});
    FAIL() << "a rigid body that is not streamed was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "campaign.yaml");
    EXPECT_EQ(e.field(), "device.rigid_body");
    EXPECT_NE(std::string(e.what()).find("it has: 3 (tool)"), std::string::npos) << e.what();
  }
}

// Before the arm moves: a tracker that answers but streams nothing, or a tool
// out of view, would fail every configuration.
TEST(NatNetDevice, NoFramesOrAToolOutOfViewIsNotReady) {
  testutil::FakeNatNet silent(tool_scene({0, 1, 2, 3, 4, 5, 6}), {"--no-frames"});
  std::string why;
  EXPECT_FALSE(device(silent, {{"rigid_body", 3}, {"frame_timeout_s", 0.3}})->check_ready(&why));
  EXPECT_NE(why.find("no NatNet frames"), std::string::npos) << why;
  testutil::FakeNatNet hidden(tool_scene({0, 1, 2, 3, 4, 5, 6}), {"--rate", "200", "--drop-fraction", "0.999"});
  EXPECT_FALSE(device(hidden, {{"rigid_body", 3}})->check_ready(&why));
  EXPECT_NE(why.find("only 0 of the tool's 7 markers are seen (rigid body 3)"), std::string::npos) << why;
}

TEST(NatNetDevice, ABodyWhoseMarkersAreNotTheLayoutsIsRefused) {
  testutil::NatNetScene scene = tool_scene({0, 1, 2, 3, 4, 5, 6});
  scene.bodies[0].markers[2] += Vec3(0.01, 0, 0);  // one marker moved by 10 mm
  testutil::FakeNatNet fake(scene, {"--rate", "200"});
  try {
    device(fake, {{"rigid_body", 3}});
    FAIL() << "a rigid body that does not match the layout was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "device.markers");
    EXPECT_NE(std::string(e.what()).find("6 of which match the 7 of the layout"), std::string::npos) << e.what();
  }
}

// `metrobot hardware check`'s look at the tracker: the server's versions, the
// measured frame rate, and whether the configured rigid body is the tool's.
TEST(NatNetDevice, HardwareCheckReportsTheServerTheRateAndTheRigidBody) {
  testutil::FakeNatNet fake(tool_scene({3, 1, 0, 2, 6, 5, 4}), {"--rate", "100", "--version", "3.1"});
  auto check = [&](nlohmann::json extra) {
    dev::DeviceConfig c;
    c.section = {{"type", "natnet"}, {"command_port", fake.command_port()}, {"data_port", 0}, {"markers", kMarkers}};
    for (auto it = extra.begin(); it != extra.end(); ++it) c.section[it.key()] = it.value();
    c.source = "campaign.yaml";
    return dev::check_device_hardware(dev::DeviceType::NatNet, c);
  };
  dev::HardwareStatus s = check({{"rigid_body", 3}});
  EXPECT_TRUE(s.ready) << s.verdict;
  EXPECT_NE(s.verdict.find("NatNet 3.1"), std::string::npos) << s.verdict;
  EXPECT_NE(s.verdict.find("rigid body 3 matches the layout"), std::string::npos) << s.verdict;
  EXPECT_NEAR(s.details["frame_rate_hz"].get<double>(), 100, 20);
  s = check({{"rigid_body", 5}});
  EXPECT_FALSE(s.ready);
  EXPECT_NE(s.verdict.find("device.rigid_body: tracker (NatNet at 127.0.0.1:"), std::string::npos) << s.verdict;
  testutil::FakeNatNet silent(tool_scene({0, 1, 2, 3, 4, 5, 6}), {"--no-frames"});
  dev::DeviceConfig c;
  c.section = {{"type", "natnet"}, {"command_port", silent.command_port()}, {"data_port", 0}, {"markers", kMarkers}};
  c.source = "campaign.yaml";
  s = dev::check_device_hardware(dev::DeviceType::NatNet, c);
  EXPECT_FALSE(s.ready);
  EXPECT_NE(s.verdict.find("no frames"), std::string::npos) << s.verdict;
}
