// `scan reconstruct` on a frame directory: outputs, poses, bad input.
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/scan_jobs.hpp"
#include "metrobot/scan/frame_io.hpp"
#include "metrobot/scan/scan_campaign.hpp"

namespace fs = std::filesystem;
using namespace metrobot;
using namespace metrobot::scan;

namespace {

std::string temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / fmt::format("metrobot_recon_{}_{}", name, ::getpid());
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

/// Analytic frame of a sphere (centre c, radius r) from T_base_camera, 0.1 mm noise.
DepthFrame sphere_frame(const Vec3& c, double r, const Iso3& T_base_camera, Rng& rng) {
  DepthFrame f;
  f.intrinsics.width = 200;
  f.intrinsics.height = 160;
  f.intrinsics.fx = f.intrinsics.fy = 250;
  f.intrinsics.cx = 99.5;
  f.intrinsics.cy = 79.5;
  f.depth_m.assign(200 * 160, 0.0f);
  std::normal_distribution<double> N(0.0, 1e-4);
  const Vec3 cc = T_base_camera.inverse() * c;
  for (int v = 0; v < 160; ++v)
    for (int u = 0; u < 200; ++u) {
      const Vec3 d = Vec3((u - 99.5) / 250.0, (v - 79.5) / 250.0, 1.0).normalized();
      const double b = d.dot(cc), disc = b * b - (cc.squaredNorm() - r * r);
      if (disc <= 0) continue;
      const Vec3 hit = (b - std::sqrt(disc)) * d;
      if ((hit - cc).normalized().dot(-d) < 0.26) continue;
      f.depth_m[size_t(v) * 200 + u] = float(hit.z() + N(rng));
    }
  return f;
}

}  // namespace

TEST(ScanReconstruct, WritesMeshCloudPosesAndReport) {
  const std::string frames = temp_dir("frames"), out = temp_dir("out") + "/result";
  Rng rng(9);
  const Vec3 c(0.5, 0.0, 0.1);
  const Iso3 X = make_transform(Vec3(0.03, 0.0, 0.05), Vec3(0, 0, M_PI / 2));  // T_flange_camera
  const auto stations = ring_camera_poses(c, M_PI / 4, 0.2, 6);
  for (size_t k = 0; k < stations.size(); ++k) {
    DepthFrame f = sphere_frame(c, 0.03, stations[k], rng);
    f.T_base_flange = stations[k] * X.inverse();
    f.index = int(k);
    f.q_rad = {0.1, 0.2};
    write_frame(frames, f);
  }
  nlohmann::json he = {{"T_flange_camera", to_rows(X)}};
  write_file_atomic(frames + "/he.json", he.dump());
  jobs::ScanReconstructJob job;
  job.frames = frames;
  job.output = out;
  job.handeye = frames + "/he.json";
  const auto j = jobs::run_scan_reconstruct(job);
  for (const char* f : {"mesh.ply", "cloud.ply", "poses.csv", "reconstruction.json"})
    EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
  std::ifstream csv(out + "/poses.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "x,y,z,qx,qy,qz,qw");
  int rows = 0;
  while (std::getline(csv, line)) {
    double x, y, z;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf", &x, &y, &z), 3);
    // The sphere is symmetric, so ICP may slide along it a little; the priors keep it within a millimetre.
    EXPECT_LT((Vec3(x, y, z) - stations[size_t(rows)].translation()).norm(), 1e-3);
    ++rows;
  }
  EXPECT_EQ(rows, 6);
  EXPECT_EQ(j["frames"].get<int>(), 6);
  EXPECT_GT(j["reconstruction"]["fusion"]["mesh_vertices"].get<int>(), 1000);
  // The object pose without a reference: the centroid of the seen cap is above the centre.
  const auto cen = j["reconstruction"]["object_pose"]["centroid_m"];
  EXPECT_LT(std::hypot(cen[0].get<double>() - c.x(), cen[1].get<double>() - c.y()), 2e-3);
}

TEST(ScanReconstruct, BadInputIsAnInputError) {
  jobs::ScanReconstructJob job;
  job.frames = temp_dir("empty");
  job.output = temp_dir("out2") + "/r";
  EXPECT_THROW(jobs::run_scan_reconstruct(job), InputError);  // no frames
  EXPECT_FALSE(fs::exists(job.output));
  // Frames without a single valid pixel: empty cloud.
  DepthFrame f;
  f.intrinsics.width = 8;
  f.intrinsics.height = 4;
  f.intrinsics.fx = f.intrinsics.fy = 8;
  f.intrinsics.cx = 3.5;
  f.intrinsics.cy = 1.5;
  f.depth_m.assign(32, 0.0f);
  write_frame(job.frames, f);
  EXPECT_THROW(jobs::run_scan_reconstruct(job), InputError);
  EXPECT_FALSE(fs::exists(job.output));
  // A hand-eye file without T_flange_camera.
  f.depth_m.assign(32, 0.2f);
  write_frame(job.frames, f);
  write_file_atomic(job.frames + "/bad.json", "{\"X\": 1}");
  job.handeye = job.frames + "/bad.json";
  EXPECT_THROW(jobs::run_scan_reconstruct(job), InputError);
  job.handeye.clear();
  job.method = "magic";
  EXPECT_THROW(jobs::run_scan_reconstruct(job), InputError);
}

// Issue 17.3: without --handeye, frames were placed with an identity hand-eye
// transform (exit 0, 0 of 20 ICP edges), and the documented default
// FRAMES/handeye.json never matched where `scan run` writes it (OUT/handeye.json
// for frames in OUT/campaign/data). Now that file is found, or InputError
// naming --handeye; `--handeye identity` is the explicit choice.
TEST(ScanReconstruct, FindsTheHandEyeFileScanRunWroteElseRefuses) {
  const std::string run_out = temp_dir("runout");
  const std::string frames = run_out + "/campaign/data";
  fs::create_directories(frames);
  Rng rng(4);
  const Vec3 c(0.5, 0.0, 0.1);
  const Iso3 X = make_transform(Vec3(0.03, 0.0, 0.05), Vec3(0, 0, M_PI / 2));
  const auto stations = ring_camera_poses(c, M_PI / 4, 0.2, 4);
  for (size_t k = 0; k < stations.size(); ++k) {
    DepthFrame f = sphere_frame(c, 0.03, stations[k], rng);
    f.T_base_flange = stations[k] * X.inverse();
    f.index = int(k);
    write_frame(frames, f);
  }
  nlohmann::json he = {
      {"T_flange_camera", to_rows(X)}, {"prior_sigma_translation_m", 0.0007}, {"prior_sigma_rotation_rad", 0.003}};
  write_file_atomic(run_out + "/handeye.json", he.dump());
  jobs::ScanReconstructJob job;
  job.frames = frames;
  job.output = temp_dir("found") + "/r";
  job.method = "none";
  const auto j = jobs::run_scan_reconstruct(job);
  EXPECT_EQ(j["handeye"].get<std::string>(), (fs::path(run_out) / "handeye.json").string());
  // Its priors are used as written.
  EXPECT_DOUBLE_EQ(j["options"]["registration"]["prior_sigma_translation_m"].get<double>(), 0.0007);
  const Iso3 used = from_rows(j["T_flange_camera"].get<std::vector<std::vector<double>>>());
  EXPECT_LT((used.matrix() - X.matrix()).norm(), 1e-12);
  // The same frames copied elsewhere, with no hand-eye file near them: refused, nothing written.
  const std::string copy = temp_dir("copy");
  for (const auto& e : fs::directory_iterator(frames)) fs::copy_file(e.path(), fs::path(copy) / e.path().filename());
  job.frames = copy;
  job.output = temp_dir("refused") + "/r";
  try {
    (void)jobs::run_scan_reconstruct(job);
    FAIL() << "frames placed without a hand-eye transform";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "--handeye");
    EXPECT_NE(std::string(e.what()).find("identity"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(job.output));
  // On purpose: --handeye identity.
  job.handeye = "identity";
  const auto k = jobs::run_scan_reconstruct(job);
  EXPECT_LT(
      (from_rows(k["T_flange_camera"].get<std::vector<std::vector<double>>>()).matrix() - Eigen::Matrix4d::Identity())
          .norm(),
      1e-15);
  fs::remove_all(run_out);
  fs::remove_all(copy);
}

// Issue 17.9: the reconstruction ignored Ctrl-C (26 s to act). Its steps now
// check the stop flag between units of work (frames, ICP edges, RANSAC
// rounds): a set flag ends `scan reconstruct` with StopRequested and nothing
// written.
TEST(ScanReconstruct, StopFlagEndsTheReconstructionWithNothingWritten) {
  const std::string frames = temp_dir("stopframes");
  Rng rng(5);
  const Vec3 c(0.5, 0.0, 0.1);
  const auto stations = ring_camera_poses(c, M_PI / 4, 0.2, 3);
  for (size_t k = 0; k < stations.size(); ++k) {
    DepthFrame f = sphere_frame(c, 0.03, stations[k], rng);
    f.T_base_flange = stations[k];
    f.index = int(k);
    write_frame(frames, f);
  }
  jobs::ScanReconstructJob job;
  job.frames = frames;
  job.handeye = "identity";
  job.output = temp_dir("stopout") + "/r";
  std::atomic<bool> stop{true};
  EXPECT_THROW((void)jobs::run_scan_reconstruct(job, &stop), StopRequested);
  EXPECT_FALSE(fs::exists(job.output));
  // The library steps alike.
  std::vector<Cloud> clouds = {Cloud{}};
  RegistrationOptions ro;
  ro.stop = &stop;
  EXPECT_THROW((void)register_frames(clouds, {Iso3::Identity()}, ro), StopRequested);
  // Not set: it runs.
  stop = false;
  EXPECT_NO_THROW((void)jobs::run_scan_reconstruct(job, &stop));
  EXPECT_TRUE(fs::exists(fs::path(job.output) / "mesh.ply"));
  fs::remove_all(frames);
}
