// `metrobot campaign run` with the scan and acoustics sensors as campaign
// devices (registry.hpp), through the real binary on the simulated driver:
// the shipped examples examples/campaign-depth-camera.yaml and
// examples/campaign-microphone.yaml, checked against independent truth
// (the camera-to-object geometry; the analytic monopole field).
#include <cmath>
#include <complex>
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/scan/frame_io.hpp"
#include "test_util.hpp"

using nlohmann::json;
namespace fs = std::filesystem;
using testutil::run_cli;

namespace {

std::string example(const std::string& name) { return std::string(METROBOT_SOURCE_DIR) + "/examples/" + name; }

/// Waypoint id -> planned sensor pose (4x4 row-major), from campaign.json's stored plan.
std::map<int, Eigen::Isometry3d> planned_poses(const std::string& dir) {
  const json c = json::parse(testutil::slurp(dir + "/campaign.json"));
  std::map<int, Eigen::Isometry3d> out;
  for (const auto& w : c["plan"]["waypoints"]) {
    if (!w["reachable"].get<bool>()) continue;
    const auto t = w["T_base_tool"].get<std::vector<double>>();
    Eigen::Matrix4d T;
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) T(r, k) = t[4 * r + k];
    out[w["id"].get<int>()].matrix() = T;
  }
  return out;
}

}  // namespace

TEST(CampaignDevicesCli, DepthCameraCampaignWritesOneSaneFramePerReachableView) {
  const std::string base = testutil::temp_dir("depthcam"), dir = base + "/j";
  const auto r = run_cli({"campaign", "run", example("campaign-depth-camera.yaml"), "--journal", dir});
  ASSERT_EQ(r.status, 0) << r.err;
  const json status = json::parse(run_cli({"campaign", "status", "--journal", dir, "--json"}).out);
  const auto planned = planned_poses(dir);
  const int measured = int(status["measured"].size());
  EXPECT_EQ(measured, int(planned.size()));                // every reachable view measured, once
  EXPECT_GE(measured, 6) << "of the 8 views of the ring";  // the ring is within the Panda's reach
  EXPECT_TRUE(status["failed"].empty());

  const auto frames = metrobot::scan::read_frames(dir + "/data");
  ASSERT_EQ(int(frames.size()), measured);
  // The bunny (largest extent 0.1 m, bounding box centred at its pose) at
  // 0.25 m from every view: every valid depth lies within the object's
  // bounding sphere seen from the camera, and it fills a fair part of the image.
  const Eigen::Vector3d object(0.45, 0.0, 0.1);
  const double half_diagonal = 0.5 * 0.1 * std::sqrt(3.0);
  for (const auto& f : frames) {
    ASSERT_TRUE(planned.count(f.index)) << f.index;
    const Eigen::Isometry3d& T = planned.at(f.index);  // camera = tool link (T_tool_camera identity)
    EXPECT_LT((f.T_base_flange.matrix() - T.matrix()).cwiseAbs().maxCoeff(), 1e-9)
        << "recorded pose, frame " << f.index;
    const double along_axis = (object - T.translation()).dot(T.linear().col(2));
    EXPECT_NEAR(along_axis, 0.25, 1e-3) << "the view looks at the object from the ring's radius";
    long valid = 0;
    double zmin = 1e9, zmax = 0;
    for (float z : f.depth_m)
      if (z > 0) ++valid, zmin = std::min<double>(zmin, z), zmax = std::max<double>(zmax, z);
    EXPECT_GT(valid, 2000) << "frame " << f.index;
    EXPECT_GE(zmin, along_axis - half_diagonal - 0.01) << "frame " << f.index;  // noise: ~0.2 mm at 0.25 m
    EXPECT_LE(zmax, along_axis + half_diagonal + 0.01) << "frame " << f.index;
    EXPECT_LT(zmax - zmin, 2 * half_diagonal + 0.02);
  }
  fs::remove_all(base);
}

TEST(CampaignDevicesCli, MicrophoneCampaignPressuresMatchTheMonopoleWithinTheNoiseModel) {
  const std::string base = testutil::temp_dir("miccampaign"), dir = base + "/j";
  const auto r = run_cli({"campaign", "run", example("campaign-microphone.yaml"), "--journal", dir});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto planned = planned_poses(dir);
  ASSERT_GE(planned.size(), 10u);
  // Independent truth: p = e^{-ikr} / (4 pi r) for a unit monopole at s
  // (p(t) = Re{P e^{+iwt}}), c = 343 m/s.
  const Eigen::Vector3d s(0.5, 0.0, 0.45);
  const double c = 343.0, sigma = 0.02;
  double sum_sq = 0;
  int n = 0;
  for (const auto& [id, T] : planned) {
    const std::string file = dir + "/data/" + fmt::format("wp_{:05d}.csv", id);
    const auto rows = metrobot::acoustics::parse_measurements_csv(metrobot::read_text_file(file), file);
    ASSERT_EQ(rows.size(), 3u) << file;
    for (const auto& row : rows) {
      EXPECT_LT((row.x_m - T.translation()).norm(), 1e-12) << "recorded at the commanded point";
      const double rr = (row.x_m - s).norm(), k = 2 * M_PI * row.frequency_hz / c;
      const std::complex<double> p = std::exp(std::complex<double>(0, -k * rr)) / (4 * M_PI * rr);
      const double rel = std::abs(row.pressure_pa - p) / std::abs(p);
      EXPECT_LT(rel, 4 * sigma) << file << " at " << row.frequency_hz << " Hz";  // P(|e| > 4 sigma) = e^-16
      sum_sq += rel * rel;
      ++n;
    }
  }
  // E|e|^2 = sigma^2 |P|^2 for the circular model: the RMS relative error is sigma.
  const double rms = std::sqrt(sum_sq / n);
  EXPECT_GT(rms, 0.75 * sigma) << n << " samples";
  EXPECT_LT(rms, 1.25 * sigma) << n << " samples";
  fs::remove_all(base);
}

TEST(CampaignDevicesCli, UnknownDeviceTypeNamesTheRegisteredOnes) {
  const std::string base = testutil::temp_dir("devtype"), cfg = base + "/c.yaml", dir = base + "/j";
  std::string y = testutil::campaign_yaml(2, 0.01);
  y.replace(y.find("type: simulated, settle"), 22, "type: depth_camra, settle");
  testutil::spit(cfg, y);
  const auto r = run_cli({"campaign", "run", cfg, "--journal", dir});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("'device.type'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("simulated, service, microphone, depth_camera"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("did you mean 'depth_camera'"), std::string::npos) << r.err;
  fs::remove_all(base);
}

// Issue 11.1: the depth camera's object mesh is one of the campaign's inputs.
// An edited mesh is refused by `resume` and by `run` into the same journal,
// naming the mesh file; restored, the campaign resumes (nothing left to do).
TEST(CampaignDevicesCli, AChangedObjectMeshIsRefusedNamingTheFile) {
  const std::string base = testutil::temp_dir("depthmesh"), dir = base + "/j", cfg = base + "/c.yaml";
  const std::string mesh = base + "/object.ply";
  const std::string bunny = testutil::slurp(std::string(METROBOT_DATA_DIR) + "/objects/bunny.ply");
  testutil::spit(mesh, bunny);
  std::string yaml = testutil::slurp(example("campaign-depth-camera.yaml"));
  yaml.replace(yaml.find("count: 8"), 8, "count: 2");
  yaml.replace(yaml.find("object: bunny"), 13, "object: object.ply");
  testutil::spit(cfg, yaml);
  auto r = run_cli({"campaign", "run", cfg, "--journal", dir});
  ASSERT_EQ(r.status, 0) << r.err;
  const json stored = json::parse(testutil::slurp(dir + "/campaign.json"));
  bool recorded = false;
  for (const auto& f : stored["inputs"])
    recorded |= f["role"] == "object" && f["path"] == fs::absolute(mesh).lexically_normal().string() &&
                f["sha256"] == testutil::sha256sum(mesh);
  EXPECT_TRUE(recorded) << stored["inputs"].dump();
  testutil::spit(mesh, bunny + "\n");  // one byte more
  for (const auto& args : {std::vector<std::string>{"campaign", "resume", "--journal", dir},
                           std::vector<std::string>{"campaign", "run", cfg, "--journal", dir}}) {
    r = run_cli(args);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("object file " + fs::absolute(mesh).lexically_normal().string() + " changed"),
              std::string::npos)
        << r.err;
  }
  testutil::spit(mesh, bunny);
  r = run_cli({"campaign", "resume", "--journal", dir});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("(this run: 0 measured, 0 skipped, 0 failed"), std::string::npos) << r.out;  // nothing twice
  fs::remove_all(base);
}
