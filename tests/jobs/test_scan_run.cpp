// End to end: `scan run` of a 10-view ring around the 10 cm bunny (issue 5's
// done-when): D435, latitude pi/4, radius 0.2 m, hand-eye error before
// calibration 2 mm / 4.5 mrad, our hand-eye calibration, the Panda on the
// campaign runner, then reconstruction and metrics in the robot frame.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/execution/journal.hpp"
#include "metrobot/jobs/scan_jobs.hpp"

namespace fs = std::filesystem;
using namespace metrobot;

namespace {
/// Every number of two summaries equal to 1e-9 relative (the object-pose
/// ICP sums in threads, so its last digits may differ between runs).
void expect_same_summary(const nlohmann::json& a, const nlohmann::json& b) {
  ASSERT_EQ(a.size(), b.size());
  for (auto it = a.begin(); it != a.end(); ++it) {
    ASSERT_TRUE(b.contains(it.key())) << it.key();
    const double x = it.value().get<double>(), y = b[it.key()].get<double>();
    EXPECT_NEAR(x, y, 1e-9 * std::max(std::abs(x), std::abs(y)) + 1e-15) << it.key();
  }
}

/// examples/scan-bunny.yaml, the bunny ring.
jobs::ScanRunConfig example_config() {
  return jobs::ScanRunConfig::from_yaml(std::string(METROBOT_SOURCE_DIR) + "/examples/scan-bunny.yaml");
}

std::string temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / fmt::format("metrobot_scanrun_{}_{}", name, ::getpid());
  fs::remove_all(p);
  return p.string();
}
}  // namespace

TEST(ScanRun, BunnyRingAfterHandEyeCalibration) {
  const std::string dir = temp_dir("bunny");
  jobs::ScanRunConfig cfg = example_config();
  cfg.evaluation_samples = 50000;
  cfg.noise_floor = true;  // also the same frames with perfect camera poses
  const auto j = jobs::run_scan_campaign(cfg, dir);
  const auto& s = j["summary"];
  const double chamfer = s["chamfer_m"].get<double>(), f05 = s["fscore_0_5mm"].get<double>();
  const double floor = j["evaluation"]["noise_floor_mesh"]["absolute"]["chamfer_m"].get<double>();
  std::printf("noise floor (perfect poses): Chamfer %.4f mm; ours %.4f mm\n", 1e3 * floor, 1e3 * chamfer);
  // The "about 0.24 mm" floor, and ours close to it.
  EXPECT_GT(floor, 0.15e-3);
  EXPECT_LT(floor, 0.30e-3);
  EXPECT_LT(chamfer - floor, 0.06e-3);
  std::printf(
      "bunny ring: Chamfer %.4f mm, F@0.5mm %.3f, F@1mm %.3f, hand-eye used %.3f mm / %.3f mrad, "
      "camera RMS error kinematic %.3f mm -> registered %.3f mm, object pose error %.3f mm; %.1f s\n",
      chamfer * 1e3, f05, s["fscore_1mm"].get<double>(), s["handeye_error_used_translation_m"].get<double>() * 1e3,
      s["handeye_error_used_rotation_rad"].get<double>() * 1e3,
      j["camera_position_rms_error_m"]["kinematic"].get<double>() * 1e3,
      j["camera_position_rms_error_m"]["registered"].get<double>() * 1e3,
      j["object_pose"]["error_translation_m"].get<double>() * 1e3, j["time_s"].get<double>());
  std::printf("timing: %s\n", j["timing"].dump().c_str());
  EXPECT_EQ(j["campaign"]["measured"].get<int>(), 10);
  // Issue 10.3: the calibration target stands where the user believes it is
  // plus a placement error (3 mm per axis), not at the exact object centre;
  // the calibration finds where it really stood.
  const auto& cal = j["handeye"]["calibration"];
  std::printf("calibration target: %.2f mm from where it was believed, estimate %.3f mm from the truth\n",
              1e3 * cal["target_offset_from_believed_m"].get<double>(),
              1e3 * cal["target_error_vs_truth_m"].get<double>());
  EXPECT_GT(cal["target_offset_from_believed_m"].get<double>(), 1e-3);
  EXPECT_LT(cal["target_offset_from_believed_m"].get<double>(), 15e-3);
  EXPECT_LT(cal["target_error_vs_truth_m"].get<double>(), 1e-3);
  EXPECT_LE(chamfer, 0.3e-3);
  EXPECT_GE(f05, 0.85);
  EXPECT_EQ(j["seed"].get<unsigned long>(), 7ul);
  for (const char* f : {"mesh.ply", "cloud.ply", "poses.csv", "report.json", "report.html", "config.json"})
    EXPECT_TRUE(fs::exists(fs::path(dir) / f)) << f;
  EXPECT_TRUE(fs::exists(fs::path(dir) / "campaign" / "journal.jsonl"));
  if (std::getenv("METROBOT_KEEP_SCAN_RUN"))
    std::printf("kept %s\n", dir.c_str());
  else
    fs::remove_all(dir);
  // The same scan without the hand-eye calibration (2 mm / 4.5 mrad off):
  // registration keeps the shape but not the position, so the target is missed.
  const std::string dir2 = temp_dir("bunny_uncal");
  cfg.calibrate = false;
  cfg.noise_floor = false;
  const auto u = jobs::run_scan_campaign(cfg, dir2);
  const double chamfer_u = u["summary"]["chamfer_m"].get<double>(), f05_u = u["summary"]["fscore_0_5mm"].get<double>();
  std::printf("without hand-eye calibration: Chamfer %.4f mm, F@0.5mm %.3f\n", 1e3 * chamfer_u, f05_u);
  EXPECT_GT(chamfer_u, 0.3e-3);
  EXPECT_GT(chamfer_u, 2 * chamfer);
  EXPECT_LT(f05_u, 0.85);
  fs::remove_all(dir2);
}

// The same done-when across seeds: the seed draws the camera noise, the
// direction of the initial hand-eye error and the calibration noise, so the
// target must hold for every one of them, not for the example's seed only.
// Seeds 1-6, 8, 9 here. With the honest pipeline (issue 10: robot noise on
// by default, priors from the model, the hand-eye target placed with an
// error, the object pose found without the truth) the nine seeds 1-9 give
// Chamfer 0.200-0.244 mm (worst seed 2), F@0.5mm 0.966-0.967; before, with
// exact scan poses and the object ICP started at the truth, 21 of 21 seeds
// passed with a worst Chamfer of 0.284 mm. The 0.3 mm / 0.85 target stays.
class ScanRunSeeds : public ::testing::TestWithParam<unsigned long> {};

TEST_P(ScanRunSeeds, BunnyRingMeetsTheTargetForEverySeed) {
  const std::string dir = temp_dir(fmt::format("seed{}", GetParam()));
  jobs::ScanRunConfig cfg = example_config();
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
  fs::remove_all(dir);
}

// Seed 7 is the example's, run by BunnyRingAfterHandEyeCalibration.
INSTANTIATE_TEST_SUITE_P(Seeds, ScanRunSeeds, ::testing::Values(1ul, 2ul, 3ul, 4ul, 5ul, 6ul, 8ul, 9ul));

// A scan campaign killed half-way resumes: the same command on the same
// folder keeps the frames already measured (byte for byte), measures the rest,
// and ends with exactly the result of an uninterrupted run (every draw depends
// on the seed and the waypoint only). A torn journal line and a partial frame
// file, as a kill leaves them, are cleaned up; another configuration is refused.
TEST(ScanRun, ResumeAfterAKillGivesTheUninterruptedResult) {
  const std::string dir = temp_dir("resume");
  jobs::ScanRunConfig cfg = example_config();
  cfg.evaluation_samples = 20000;
  const auto full = jobs::run_scan_campaign(cfg, dir);
  const fs::path cdir = fs::path(dir) / "campaign";
  std::map<std::string, std::string> hashes;
  for (const auto& f : fs::directory_iterator(cdir / "data"))
    hashes[f.path().filename().string()] = sha256_file(f.path().string());
  ASSERT_EQ(hashes.size(), 20u);
  // The kill: the journal up to the 4th "measured" event, then a torn line;
  // the frames of later waypoints gone, one partial temp file left.
  std::ifstream in(cdir / "journal.jsonl");
  std::string line, kept;
  int measured = 0;
  std::set<int> done;
  while (measured < 4 && std::getline(in, line)) {
    kept += line + "\n";
    const auto j = nlohmann::json::parse(line);
    if (j["type"] == "measured") {
      ++measured;
      done.insert(j["waypoint"].get<int>());
    }
  }
  in.close();
  ASSERT_EQ(done.size(), 4u);
  {
    std::ofstream out(cdir / "journal.jsonl", std::ios::trunc);
    out << kept << "{\"payload\":{\"attempts\":1},\"seq\":";  // torn
  }
  for (const auto& [name, h] : hashes) {
    const int w = std::stoi(name.substr(6, 6));
    if (!done.count(w)) fs::remove(cdir / "data" / name);
  }
  { std::ofstream(cdir / "data" / ".frame_000009.json.tmp.1234.abc") << "{\"half"; }
  std::map<std::string, fs::file_time_type> kept_mtime;  // frames that must not be rendered again
  for (const auto& f : fs::directory_iterator(cdir / "data"))
    if (f.path().filename().string()[0] != '.')
      kept_mtime[f.path().filename().string()] = fs::last_write_time(f.path());
  ASSERT_EQ(kept_mtime.size(), 8u);

  const auto resumed = jobs::run_scan_campaign(cfg, dir);
  EXPECT_EQ(resumed["campaign"]["measured"].get<int>(), 10);
  EXPECT_EQ(resumed["campaign"]["resumed_with_measured"].get<int>(), 4);
  EXPECT_EQ(resumed["campaign"]["measured_this_run"].get<int>(), 6);
  int files = 0;
  for (const auto& f : fs::directory_iterator(cdir / "data")) {
    ++files;
    const std::string name = f.path().filename().string();
    ASSERT_TRUE(hashes.count(name)) << name;  // no leftovers, nothing new
    EXPECT_EQ(sha256_file(f.path().string()), hashes[name]) << name;
  }
  EXPECT_EQ(files, 20);
  for (const auto& [name, t] : kept_mtime)
    EXPECT_EQ(fs::last_write_time(cdir / "data" / name), t) << name << " re-rendered";
  expect_same_summary(resumed["summary"], full["summary"]);
  // One measured event per waypoint in the whole journal.
  std::map<int, int> per_waypoint;
  for (const auto& e : exec::Journal::read(cdir.string()))
    if (e.type == "measured") ++per_waypoint[e.waypoint];
  EXPECT_EQ(per_waypoint.size(), 10u);
  for (const auto& [w, n] : per_waypoint) EXPECT_EQ(n, 1) << "waypoint " << w;

  jobs::ScanRunConfig other = cfg;
  other.seed = 8;
  try {
    (void)jobs::run_scan_campaign(other, dir);
    FAIL() << "another configuration resumed";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "config_hash");
  }
  fs::remove_all(dir);
}

// The other trajectory and camera: a half-sphere (two latitudes) around the
// non-symmetric composite object with the close-range D405, direct flange
// placement; the extra latitude sees more of the object than the ring.
TEST(ScanRun, HalfSphereWithD405OnTheComposite) {
  const std::string dir = temp_dir("d405");
  jobs::ScanRunConfig cfg = example_config();
  cfg.object = "composite";
  cfg.object_size_m = 0.08;
  cfg.camera = "d405";
  cfg.min_range_m = 0.07;
  cfg.trajectory = pipelines::ScanTrajectory::HalfSphere;
  cfg.latitudes_rad = {M_PI / 3, M_PI / 6};
  cfg.radius_m = 0.15;
  cfg.count = 6;  // per latitude
  cfg.placement = pipelines::ScanPlacement::Direct;
  cfg.evaluation_samples = 20000;
  const auto j = jobs::run_scan_campaign(cfg, dir);
  const auto& s = j["summary"];
  const auto& ev = j["evaluation"]["mesh"];
  std::printf("half-sphere D405 composite: %d views, Chamfer %.4f mm, F@0.5mm %.3f, observed %ld of %ld samples\n",
              j["campaign"]["measured"].get<int>(), 1e3 * s["chamfer_m"].get<double>(), s["fscore_0_5mm"].get<double>(),
              ev["observed_samples"].get<long>(), ev["reference_samples"].get<long>());
  EXPECT_EQ(j["campaign"]["measured"].get<int>(), 12);
  EXPECT_LE(s["chamfer_m"].get<double>(), 0.3e-3);
  EXPECT_GE(s["fscore_0_5mm"].get<double>(), 0.85);
  // Most of the object is seen (not its underside, which sits on the table side).
  EXPECT_GT(ev["observed_samples"].get<double>() / ev["reference_samples"].get<double>(), 0.6);
  fs::remove_all(dir);
}

// Ctrl-C (the stop flag the signal handlers set), pressed while the first
// frame is being measured: the runner finishes that frame and pauses, with no
// reconstruction written; the same call then resumes and ends with the result
// of an uninterrupted run.
TEST(ScanRun, StopFlagPausesAfterTheCurrentFrameAndTheSameCallResumes) {
  jobs::ScanRunConfig cfg = example_config();
  cfg.count = 4;
  cfg.evaluation_samples = 5000;
  const std::string ref_dir = temp_dir("stop_ref"), dir = temp_dir("stop");
  const auto reference = jobs::run_scan_campaign(cfg, ref_dir);
  std::atomic<bool> stop{false};
  std::thread presser([&] {  // presses as soon as the first frame file appears
    const fs::path first = fs::path(dir) / "campaign" / "data" / "frame_000000.json";
    for (int i = 0; i < 60000 && !fs::exists(first); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    stop = true;
  });
  const auto paused = jobs::run_scan_campaign(cfg, dir, &stop);
  presser.join();
  ASSERT_TRUE(paused.value("paused", false));
  const int measured = paused["campaign"]["measured"].get<int>();
  EXPECT_GE(measured, 1);
  EXPECT_LT(measured, 4);
  EXPECT_EQ(paused["campaign"]["remaining"].get<int>(), 4 - measured);
  EXPECT_FALSE(fs::exists(fs::path(dir) / "mesh.ply"));
  EXPECT_FALSE(fs::exists(fs::path(dir) / "report.json"));
  const auto done = jobs::run_scan_campaign(cfg, dir);
  EXPECT_FALSE(done.value("paused", false));
  EXPECT_EQ(done["campaign"]["measured"].get<int>(), 4);
  EXPECT_EQ(done["campaign"]["resumed_with_measured"].get<int>(), measured);
  expect_same_summary(done["summary"], reference["summary"]);
  EXPECT_TRUE(fs::exists(fs::path(dir) / "mesh.ply"));
  fs::remove_all(dir);
  fs::remove_all(ref_dir);
}

// Ctrl-C once the registration is done (during fusion): the resume keeps the
// registration (issue 17.9: it used to redo it) and ends with the result of an
// uninterrupted run.
TEST(ScanRun, ResumeKeepsTheRegistrationFinishedBeforeThePause) {
  jobs::ScanRunConfig cfg = example_config();
  cfg.count = 4;
  cfg.evaluation_samples = 5000;
  const std::string ref_dir = temp_dir("reg_ref"), dir = temp_dir("reg");
  const auto reference = jobs::run_scan_campaign(cfg, ref_dir);
  EXPECT_FALSE(reference["reconstruction"]["registration"].contains("kept_from_before_the_pause"));
  std::atomic<bool> stop{false};
  std::thread presser([&] {  // presses as soon as the registration is stored
    const fs::path reg = fs::path(dir) / "campaign" / "registration.json";
    for (int i = 0; i < 120000 && !fs::exists(reg); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    stop = true;
  });
  const auto paused = jobs::run_scan_campaign(cfg, dir, &stop);
  presser.join();
  ASSERT_TRUE(paused.value("paused", false)) << "the stop came too late to test the resume";
  EXPECT_FALSE(fs::exists(fs::path(dir) / "mesh.ply"));
  const auto done = jobs::run_scan_campaign(cfg, dir);
  EXPECT_FALSE(done.value("paused", false));
  const auto& reg = done["reconstruction"]["registration"];
  EXPECT_TRUE(reg.value("kept_from_before_the_pause", false)) << reg.dump();
  // The kept registration is the one an uninterrupted run computes.
  EXPECT_EQ(reg["edges"], reference["reconstruction"]["registration"]["edges"]);
  expect_same_summary(done["summary"], reference["summary"]);
  fs::remove_all(dir);
  fs::remove_all(ref_dir);
}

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
  // Processing options are named by the YAML key typed (not registration.preprocess.voxel_m).
  write_file_atomic(dir + "/bad3.yaml", "scan:\n  seed: 3\nreconstruction:\n  voxel_m: -1\n");
  try {
    (void)jobs::ScanRunConfig::from_yaml(dir + "/bad3.yaml");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "reconstruction.voxel_m");
    EXPECT_EQ(e.line(), 4);
  }
  write_file_atomic(dir + "/bad4.yaml", "robot:\n  sigma_translation_m: -0.1\n");
  try {
    (void)jobs::ScanRunConfig::from_yaml(dir + "/bad4.yaml");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "robot.sigma_translation_m");
  }
  write_file_atomic(dir + "/bad2.yaml", "camera:\n  modle: d435\n");
  EXPECT_THROW((void)jobs::ScanRunConfig::from_yaml(dir + "/bad2.yaml"), InputError);
  fs::remove_all(dir);
}
