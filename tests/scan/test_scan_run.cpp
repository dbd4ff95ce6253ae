// End to end: `scan run` of a 10-view ring around the 10 cm bunny (issue 5's
// done-when): D435, latitude pi/4, radius 0.2 m, hand-eye error before
// calibration 2 mm / 4.5 mrad, our hand-eye calibration, the Panda on the
// campaign runner, then reconstruction and metrics in the robot frame.
#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/scan_jobs.hpp"

namespace fs = std::filesystem;
using namespace metrobot;

namespace {
std::string temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / fmt::format("metrobot_scanrun_{}_{}", name, ::getpid());
  fs::remove_all(p);
  return p.string();
}
}  // namespace

TEST(ScanRun, BunnyRingAfterHandEyeCalibration) {
  const std::string dir = temp_dir("bunny");
  jobs::ScanRunConfig cfg = jobs::ScanRunConfig::from_yaml(std::string(METROBOT_SOURCE_DIR) + "/examples/scan-bunny.yaml");
  cfg.evaluation_samples = 50000;
  const auto j = jobs::run_scan_campaign(cfg, dir);
  const auto& s = j["summary"];
  const double chamfer = s["chamfer_m"].get<double>(), f05 = s["fscore_0_5mm"].get<double>();
  std::printf("bunny ring: Chamfer %.4f mm, F@0.5mm %.3f, F@1mm %.3f, hand-eye used %.3f mm / %.3f mrad, "
              "camera RMS error kinematic %.3f mm -> registered %.3f mm, object pose error %.3f mm; %.1f s\n",
              chamfer * 1e3, f05, s["fscore_1mm"].get<double>(), s["handeye_error_used_translation_m"].get<double>() * 1e3,
              s["handeye_error_used_rotation_rad"].get<double>() * 1e3,
              j["camera_position_rms_error_m"]["kinematic"].get<double>() * 1e3,
              j["camera_position_rms_error_m"]["registered"].get<double>() * 1e3,
              j["object_pose"]["error_translation_m"].get<double>() * 1e3, j["time_s"].get<double>());
  std::printf("timing: %s\n", j["timing"].dump().c_str());
  EXPECT_EQ(j["campaign"]["measured"].get<int>(), 10);
  EXPECT_LE(chamfer, 0.3e-3);
  EXPECT_GE(f05, 0.85);
  EXPECT_EQ(j["seed"].get<unsigned long>(), 7ul);
  for (const char* f : {"mesh.ply", "cloud.ply", "poses.csv", "report.json", "report.html", "config.json"})
    EXPECT_TRUE(fs::exists(fs::path(dir) / f)) << f;
  EXPECT_TRUE(fs::exists(fs::path(dir) / "campaign" / "journal.jsonl"));
  if (std::getenv("METROBOT_KEEP_SCAN_RUN")) std::printf("kept %s\n", dir.c_str());
  else fs::remove_all(dir);
}

// The same done-when across seeds: the seed draws the camera noise, the
// direction of the initial hand-eye error and the calibration noise, so the
// target must hold for every one of them, not for the example's seed only.
// Seeds 1-6, 8, 9 here (21 of 21 seeds checked by hand pass, worst Chamfer 0.284 mm:
// examples/scan-bunny.yaml with the seed edited; see issue 5's note).
class ScanRunSeeds : public ::testing::TestWithParam<unsigned long> {};

TEST_P(ScanRunSeeds, BunnyRingMeetsTheTargetForEverySeed) {
  const std::string dir = temp_dir(fmt::format("seed{}", GetParam()));
  jobs::ScanRunConfig cfg = jobs::ScanRunConfig::from_yaml(std::string(METROBOT_SOURCE_DIR) + "/examples/scan-bunny.yaml");
  cfg.seed = GetParam();
  cfg.reconstruction.seed = cfg.seed;
  cfg.evaluation_samples = 50000;
  const auto j = jobs::run_scan_campaign(cfg, dir);
  const auto& s = j["summary"];
  const double chamfer = s["chamfer_m"].get<double>(), f05 = s["fscore_0_5mm"].get<double>();
  std::printf("seed %lu: %d calibration poses, hand-eye %.3f mm / %.3f mrad, Chamfer %.4f mm, F@0.5mm %.3f\n",
              GetParam(), j["handeye"]["calibration"]["poses"].get<int>(),
              1e3 * s["handeye_error_used_translation_m"].get<double>(),
              1e3 * s["handeye_error_used_rotation_rad"].get<double>(), 1e3 * chamfer, f05);
  EXPECT_EQ(j["seed"].get<unsigned long>(), GetParam());
  EXPECT_EQ(j["campaign"]["measured"].get<int>(), 10);
  EXPECT_GE(j["handeye"]["calibration"]["poses"].get<int>(), 70);
  EXPECT_LE(chamfer, 0.3e-3);
  EXPECT_GE(f05, 0.85);
  // Before calibration (2 mm / 4.5 mrad) the same scan is far off the target.
  EXPECT_GT(j["handeye"]["initial_error"]["translation_m"].get<double>(), 1.99e-3);
  fs::remove_all(dir);
}

// Seed 7 is the example's, run by BunnyRingAfterHandEyeCalibration.
INSTANTIATE_TEST_SUITE_P(Seeds, ScanRunSeeds, ::testing::Values(1ul, 2ul, 3ul, 4ul, 5ul, 6ul, 8ul, 9ul));

TEST(ScanRun, BadConfigNamesTheField) {
  const std::string dir = temp_dir("cfg");
  fs::create_directories(dir);
  write_file_atomic(dir + "/bad.yaml", "scan:\n  seed: 3\ntrajectory:\n  count: 1\n");
  try {
    (void)jobs::ScanRunConfig::from_yaml(dir + "/bad.yaml");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "trajectory.count");
    EXPECT_EQ(e.line(), 4);
  }
  write_file_atomic(dir + "/bad2.yaml", "camera:\n  modle: d435\n");
  EXPECT_THROW((void)jobs::ScanRunConfig::from_yaml(dir + "/bad2.yaml"), InputError);
  fs::remove_all(dir);
}
