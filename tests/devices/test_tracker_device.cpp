// The simulated tracker (device type `tracker`): with no noise it reports
// exactly T_tracker_base * FK_true(q) * marker of the truth file (the true
// arm's own forward kinematics, not the believed pose); with noise its means
// scatter by noise / sqrt(frames) and its spread is the frames' rms distance
// to their mean; occlusions come at the configured rate, a configuration with
// fewer than three markers seen fails, a retried waypoint reads the same, and
// a bad truth file is an InputError naming the file and the field.
#include <cmath>
#include <filesystem>
#include <sstream>

#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/devices/registry.hpp"
#include "metrobot/devices/tracker_device.hpp"
#include "test_util.hpp"

using namespace metrobot;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

struct Row {
  Vec3 p;
  double spread;
  int frames;
};

std::vector<Row> read_rows(const std::string& path) {
  std::vector<Row> rows;
  const auto lines = testutil::lines_of(read_text_file(path));
  EXPECT_EQ(lines.at(0), "marker,x,y,z,spread_m,frames");
  for (size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    std::vector<double> v;
    std::istringstream in(lines[i]);
    for (std::string c; std::getline(in, c, ',');) v.push_back(std::strtod(c.c_str(), nullptr));
    EXPECT_EQ(v.size(), 6u);
    rows.push_back({Vec3(v[1], v[2], v[3]), v[4], static_cast<int>(v[5])});
  }
  return rows;
}

const Iso3 kTrackerBase = make_transform(Vec3(0.3, -1.2, 2.5), Vec3(0.4, -0.2, 1.9));
const std::vector<Vec3> kMarkers = {{0.05, 0, 0.02}, {-0.04, 0.03, 0.01}, {0, -0.06, 0.03}, {0.02, 0.02, 0.08}};

/// A truth file as calibrate simulate writes it (the keys the device reads).
std::string truth_json() {
  json j;
  j["T_tracker_base"] = to_rows(kTrackerBase);
  for (const auto& m : kMarkers) j["markers"].push_back({m.x(), m.y(), m.z()});
  return j.dump(2);
}

/// A made-up true arm: the flange depends on q in a way the believed pose does not know.
Iso3 true_flange(const Eigen::VectorXd& q) { return make_transform(Vec3(q[0], 0.1 * q[1], 0.2), Vec3(0.5, q[1], 0.3)); }

struct Fixture {
  std::string dir = testutil::temp_dir("tracker-device");
  dev::DeviceConfig config(json extra) const {
    testutil::spit(dir + "/truth.json", truth_json());
    dev::DeviceConfig c;
    c.section = {{"truth", "truth.json"}, {"settle_time_s", 0}, {"measure_time_s", 0}};
    for (auto& [k, v] : extra.items()) c.section[k] = v;
    c.source = dir + "/campaign.yaml";
    return c;
  }
  exec::MeasurementReply measure(exec::MeasurementDevice& d, int waypoint, const Eigen::VectorXd& q) const {
    exec::MeasurementRequest req;
    req.waypoint_id = waypoint;
    req.q = q;
    req.T_base_tool = make_transform(Vec3(9, 9, 9), Vec3(0, 0, 0));  // the believed pose: not what the tracker sees
    req.data_dir = dir;
    return d.measure(req);
  }
};

}  // namespace

TEST(TrackerDevice, NoiseFreeReadingIsTheTrueArmSeenFromTheTracker) {
  Fixture fx;
  auto d = dev::make_device(dev::DeviceType::Tracker, fx.config({{"noise_m", 0.0}}));
  dev::ArmTruth truth;
  truth.true_flange = true_flange;
  ASSERT_TRUE(dev::attach_arm_truth(*d, truth));
  const Eigen::VectorXd q = Eigen::Vector2d(0.3, -0.7);
  const auto r = fx.measure(*d, 4, q);
  ASSERT_EQ(r.status, exec::MeasureStatus::Ok) << r.message;
  ASSERT_EQ(r.files.size(), 1u);
  EXPECT_EQ(r.files[0].path, "wp_00004.csv");
  const auto rows = read_rows(fx.dir + "/wp_00004.csv");
  ASSERT_EQ(rows.size(), kMarkers.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_LT((rows[i].p - kTrackerBase * true_flange(q) * kMarkers[i]).norm(), 1e-8) << i;
    EXPECT_EQ(rows[i].spread, 0.0);
    EXPECT_EQ(rows[i].frames, 1);
  }
}

TEST(TrackerDevice, NoiseAveragesOverFramesAndOcclusionsComeAtTheirRate) {
  Fixture fx;
  const double sigma = 3e-4;
  const int F = 4;
  auto d = dev::make_device(dev::DeviceType::Tracker,
                            fx.config({{"noise_m", sigma}, {"frames", F}, {"occlusion_probability", 0.1}}));
  dev::ArmTruth truth;
  truth.true_flange = true_flange;
  dev::attach_arm_truth(*d, truth);
  double sum_sq = 0, spread_sq = 0;
  int seen = 0, total = 0, failed = 0;
  for (int w = 0; w < 400; ++w) {
    const Eigen::VectorXd q = Eigen::Vector2d(0.001 * w, -0.002 * w);
    const auto r = fx.measure(*d, w, q);
    if (r.status != exec::MeasureStatus::Ok) {
      ++failed;  // two or more of the four occluded
      continue;
    }
    const auto rows = read_rows(fx.dir + "/" + r.files[0].path);
    for (size_t i = 0; i < rows.size(); ++i) {
      ++total;
      if (!std::isfinite(rows[i].p.x())) {
        EXPECT_EQ(rows[i].frames, 0);
        continue;
      }
      ++seen;
      sum_sq += (rows[i].p - kTrackerBase * true_flange(q) * kMarkers[i]).squaredNorm();
      spread_sq += rows[i].spread * rows[i].spread;
    }
  }
  // Per axis the mean of F frames scatters by sigma / sqrt(F); the spread is
  // the rms distance of F frames to their mean: E[spread^2] = 3 sigma^2 (F-1)/F.
  EXPECT_NEAR(std::sqrt(sum_sq / (3.0 * seen)), sigma / std::sqrt(double(F)), 0.05 * sigma / std::sqrt(double(F)));
  EXPECT_NEAR(std::sqrt(spread_sq / seen), sigma * std::sqrt(3.0 * (F - 1) / F), 0.05 * sigma);
  // P(>= 2 of 4 occluded) = 1 - 0.9^4 - 4 * 0.1 * 0.9^3 = 0.0523: about 21 of 400 configurations fail.
  EXPECT_GE(failed, 8);
  EXPECT_LE(failed, 36);
  // Among the configurations kept (at most one occluded), P(occluded) = 4 * 0.1 * 0.9^3 / 4 / 0.9477 = 0.0769.
  EXPECT_NEAR(1.0 - double(seen) / total, 0.0769, 0.02);
}

TEST(TrackerDevice, RetriedWaypointReadsTheSameAndWithoutTruthTheBelievedPose) {
  Fixture fx;
  auto d = dev::make_device(dev::DeviceType::Tracker, fx.config({{"noise_m", 2e-4}, {"seed", 9}}));
  const Eigen::VectorXd q = Eigen::Vector2d(0.1, 0.2);
  ASSERT_EQ(fx.measure(*d, 7, q).status, exec::MeasureStatus::Ok);
  const std::string first = read_text_file(fx.dir + "/wp_00007.csv");
  ASSERT_EQ(fx.measure(*d, 7, q).status, exec::MeasureStatus::Ok);
  EXPECT_EQ(read_text_file(fx.dir + "/wp_00007.csv"), first);
  // No ArmTruth: the believed pose (the request's), within the noise.
  const auto rows = read_rows(fx.dir + "/wp_00007.csv");
  const Iso3 believed = make_transform(Vec3(9, 9, 9), Vec3(0, 0, 0));
  for (size_t i = 0; i < rows.size(); ++i) EXPECT_LT((rows[i].p - kTrackerBase * believed * kMarkers[i]).norm(), 2e-3);
  // Another seed, other draws.
  auto d2 = dev::make_device(dev::DeviceType::Tracker, fx.config({{"noise_m", 2e-4}, {"seed", 10}}));
  ASSERT_EQ(fx.measure(*d2, 7, q).status, exec::MeasureStatus::Ok);
  EXPECT_NE(read_text_file(fx.dir + "/wp_00007.csv"), first);
}

TEST(TrackerDevice, BadTruthAndOptionsAreInputErrorsNamingFileAndField) {
  Fixture fx;
  const auto field_of = [&](const dev::DeviceConfig& c, std::string* file = nullptr) {
    try {
      dev::check_device_config(dev::DeviceType::Tracker, c);
    } catch (const InputError& e) {
      if (file) *file = e.file();
      return e.field();
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(field_of(fx.config({{"noise_m", 0.2}})), "device.noise_m");  // 20 cm: millimetres typed as metres
  EXPECT_EQ(field_of(fx.config({{"frames", 0}})), "device.frames");
  EXPECT_EQ(field_of(fx.config({{"occlusion_probability", 1.0}})), "device.occlusion_probability");
  EXPECT_EQ(field_of(fx.config({{"truth", "missing.json"}})), "device.truth");
  EXPECT_EQ(field_of(fx.config({{"nosie_m", 1e-4}})), "device.nosie_m");
  auto c = fx.config({});
  testutil::spit(fx.dir + "/truth.json", R"({"T_tracker_base": [[1,0,0,0],[0,1,0,0],[0,0,1,0]], "markers": []})");
  std::string file;
  EXPECT_EQ(field_of(c, &file), "T_tracker_base");
  EXPECT_EQ(file, fx.dir + "/truth.json");
  testutil::spit(fx.dir + "/truth.json",
                 json{{"T_tracker_base", to_rows(kTrackerBase)}, {"markers", {{0, 0, 0}, {0.1, 0, 0}}}}.dump());
  EXPECT_EQ(field_of(c), "markers");  // two markers cannot be told apart
  // A compliant truth (calibrate simulate --compliance) would be measured as if rigid: refused.
  json soft = json::parse(truth_json());
  soft["compliance"] = {{"stiffness_Nm_per_rad", {3e4, 3e4, 3e4, 3e4, 1e4, 1e4, 1e4}}};
  testutil::spit(fx.dir + "/truth.json", soft.dump());
  EXPECT_EQ(field_of(c), "compliance");
  testutil::spit(fx.dir + "/truth.json", "{not json");
  EXPECT_EQ(field_of(c, &file), "");
  EXPECT_EQ(file, fx.dir + "/truth.json");
  // The effective configuration lists every key; the truth file is an input of the campaign.
  const json eff = dev::effective_device_config(dev::DeviceType::Tracker, fx.config({}));
  for (const char* k : {"type", "truth", "noise_m", "frames", "occlusion_probability", "outlier_probability",
                        "outlier_magnitude_m", "settle_time_s", "measure_time_s", "seed"})
    EXPECT_TRUE(eff.contains(k)) << k;
  const auto files = dev::device_input_files(dev::DeviceType::Tracker, fx.config({}));
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0].path, fx.dir + "/truth.json");
}

TEST(TrackerDevice, FewerThanThreeMarkersSeenIsAFailedMeasurement) {
  Fixture fx;
  auto d = dev::make_device(dev::DeviceType::Tracker, fx.config({{"occlusion_probability", 0.9}}));
  int failed = 0;
  for (int w = 0; w < 20; ++w) failed += fx.measure(*d, w, Eigen::Vector2d(0, 0)).status == exec::MeasureStatus::Failed;
  EXPECT_GE(failed, 18);  // P(>= 3 of 4 seen at 10 % each) = 0.0037
}
