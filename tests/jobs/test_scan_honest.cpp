// What the simulated scan must not know (issue 10 items 1-3) and what it must
// say (issue 17.15): the robot noise is on by default and visible in the
// recorded poses; the registration priors follow from the configuration (a
// nominal URDF gets wide priors); the object pose comes from a global
// registration without a start; a scan whose views are all unreachable says
// which and why.
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/calibrate_jobs.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/plan_jobs.hpp"
#include "metrobot/jobs/scan_jobs.hpp"
#include "metrobot/pipelines/run_scan_arm.hpp"
#include "metrobot/robot/kinematics.hpp"
#include "metrobot/robot/robot_model.hpp"
#include "metrobot/scan/frame_io.hpp"
#include "metrobot/scan/fusion.hpp"
#include "metrobot/scan/objects.hpp"

namespace fs = std::filesystem;
using namespace metrobot;

namespace {
std::string temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / fmt::format("metrobot_honest_{}_{}", name, ::getpid());
  fs::remove_all(p);
  return p.string();
}

jobs::ScanRunConfig example_config() {
  return jobs::ScanRunConfig::from_yaml(std::string(METROBOT_SOURCE_DIR) + "/examples/scan-bunny.yaml");
}
}  // namespace

// The priors come from the hand-eye uncertainty, the robot noise and the
// believed model's own error: a nominal URDF (no calibration.json beside it)
// gets the uncalibrated model's millimetres, a calibrated one its validation
// RMS, and explicit YAML priors win.
TEST(ScanPriors, FollowFromTheConfiguration) {
  jobs::ScanRunConfig cfg = example_config();
  EXPECT_DOUBLE_EQ(cfg.robot_sigma_translation_m, 1e-4);  // robot noise on by default
  EXPECT_DOUBLE_EQ(cfg.robot_sigma_rotation_rad, 5e-4);
  EXPECT_FALSE(cfg.priors_given);
  const std::string panda = jobs::resolve_robot("panda");
  const calib::ModelError nominal = pipelines::believed_model_error(cfg, panda, 0.5);
  EXPECT_DOUBLE_EQ(nominal.translation_m, calib::kUncalibratedModelError_m);
  EXPECT_DOUBLE_EQ(nominal.rotation_rad, calib::kUncalibratedModelError_m / 0.5);
  EXPECT_NE(nominal.source.find("nominal"), std::string::npos) << nominal.source;
  const pipelines::RegistrationPriors wide = pipelines::registration_priors(cfg, nominal, 0.2e-3, 0.4e-3);
  EXPECT_NEAR(wide.translation_m, std::sqrt(0.2e-3 * 0.2e-3 + 1e-4 * 1e-4 + 5e-3 * 5e-3), 1e-12);
  EXPECT_GT(wide.rotation_rad, 0.01);
  // A calibrated model: calibration.json next to the URDF.
  const fs::path d = temp_dir("cal");
  fs::create_directories(d);
  fs::copy_file(panda, d / "calibrated.urdf");
  write_file_atomic(
      (d / "calibration.json").string(),
      R"({"validation": {"after": {"rms_mm": 0.3}}, "identification": {"calibration_rms_after_mm": 0.2}})");
  const calib::ModelError cal = pipelines::believed_model_error(cfg, (d / "calibrated.urdf").string(), 0.5);
  EXPECT_DOUBLE_EQ(cal.translation_m, 0.3e-3);
  const pipelines::RegistrationPriors tight = pipelines::registration_priors(cfg, cal, 0.2e-3, 0.4e-3);
  EXPECT_NEAR(tight.translation_m, std::sqrt(0.2e-3 * 0.2e-3 + 1e-4 * 1e-4 + 0.3e-3 * 0.3e-3), 1e-12);
  EXPECT_LT(tight.translation_m, 0.1 * wide.translation_m);
  // Without a validation set: the calibration RMS.
  write_file_atomic((d / "calibration.json").string(), R"({"identification": {"calibration_rms_after_mm": 0.2}})");
  EXPECT_DOUBLE_EQ(pipelines::believed_model_error(cfg, (d / "calibrated.urdf").string(), 0.5).translation_m, 0.2e-3);
  // The user's figure wins, then explicit priors win over everything.
  cfg.model_error_m = 1e-3;
  EXPECT_DOUBLE_EQ(pipelines::believed_model_error(cfg, panda, 0.5).translation_m, 1e-3);
  cfg.priors_given = true;
  cfg.reconstruction.registration.prior_sigma_translation_m = 0.004;
  EXPECT_DOUBLE_EQ(pipelines::registration_priors(cfg, nominal, 0.2e-3, 0.4e-3).translation_m, 0.004);
  fs::remove_all(d);
}

// Issue 10.1: the scan frames recorded the believed FK exactly (robot sigmas
// 0 by default). Now the reported flange pose carries the arm's repeatability
// (0.1 mm / 0.5 mrad per axis by default), drawn per frame; and the priors of
// this uncalibrated example (a nominal URDF, hand-eye 2 mm off) are wide, so
// most ICP edges are kept.
TEST(ScanRun, RobotNoiseIsOnByDefaultInTheRecordedPoses) {
  const std::string dir = temp_dir("noise");
  jobs::ScanRunConfig cfg = example_config();
  cfg.calibrate = false;
  cfg.count = 6;
  cfg.evaluation_samples = 5000;
  const auto j = jobs::run_scan_campaign(cfg, dir);
  const auto frames = scan::read_frames(dir + "/campaign/data");
  ASSERT_EQ(frames.size(), 6u);
  const RobotModel model = RobotModel::from_urdf_file(jobs::resolve_robot("panda"));
  const KinematicChain chain = model.chain(pipelines::default_tool_link(model), "", "panda");
  double s2 = 0, r2 = 0;
  for (const auto& f : frames) {
    const Iso3 fk =
        forward_kinematics(chain, Eigen::Map<const Eigen::VectorXd>(f.q_rad.data(), Eigen::Index(f.q_rad.size())));
    s2 += (f.T_base_flange.translation() - fk.translation()).squaredNorm();
    r2 += rotation_log(f.T_base_flange.linear() * fk.linear().transpose()).squaredNorm();
  }
  const double rms_t = std::sqrt(s2 / (3 * frames.size())), rms_r = std::sqrt(r2 / (3 * frames.size()));
  std::printf("recorded flange pose vs believed FK: %.4f mm / %.4f mrad RMS per axis\n", 1e3 * rms_t, 1e3 * rms_r);
  EXPECT_GT(rms_t, 0.03e-3);
  EXPECT_LT(rms_t, 0.3e-3);
  EXPECT_GT(rms_r, 0.15e-3);
  EXPECT_LT(rms_r, 1.5e-3);
  // Priors from the model: hand-eye 2 mm (uncalibrated), robot noise, a nominal model's 5 mm.
  EXPECT_GT(j["registration_priors"]["translation_m"].get<double>(), 5e-3);
  int used = 0, edges = 0;
  for (const auto& e : j["reconstruction"]["registration"]["edges"]) {
    ++edges;
    used += e["used"].get<bool>();
  }
  std::printf("ICP edges used: %d of %d\n", used, edges);
  EXPECT_GE(4 * used, 3 * edges);
  fs::remove_all(dir);
}

// Issue 17.15: every view unreachable said "no frame_*.json files" about a
// --frames nobody gave. Now: which views, why, exit 2, nothing left behind.
TEST(ScanRun, AllViewsUnreachableSaysWhichAndWhy) {
  const std::string dir = temp_dir("unreachable");
  jobs::ScanRunConfig cfg = example_config();
  cfg.calibrate = false;
  cfg.object_xyz = Vec3(2.5, 0.0, 0.1);  // far beyond the Panda's reach
  cfg.count = 3;
  try {
    (void)jobs::run_scan_campaign(cfg, dir);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_EQ(e.field(), "trajectory");
    EXPECT_NE(w.find("none of the 3 views"), std::string::npos) << w;
    EXPECT_NE(w.find("view 0"), std::string::npos) << w;
    EXPECT_NE(w.find("view 2"), std::string::npos) << w;
    EXPECT_EQ(w.find("frame_"), std::string::npos) << w;
  }
  EXPECT_FALSE(fs::exists(dir));
}

// Issue 10.2: the object pose started from the truth. The global registration
// finds a partial, displaced view of the bunny without a start; a cloud of
// another object is reported as a failure, not as a pose.
TEST(ScanObjectPose, GlobalRegistrationWithoutAStart) {
  const scan::TriMesh bunny = scan::scaled_to_size(
      scan::reference_object("bunny", "object.mesh", jobs::find_data_file("objects/bunny.ply")), 0.1);
  Rng rng(3);
  const scan::Cloud ref = scan::sample_surface_points(bunny, 20000, rng);
  const Iso3 T_true = make_transform(Vec3(0.45, -0.05, 0.12), Vec3(0.1, -0.2, 1.9));
  // The seen part: what faces up and to one side (as a ring of views from above sees it), 0.2 mm noise.
  const scan::Cloud all = scan::sample_surface_points(bunny, 60000, rng);
  scan::Cloud seen;
  for (size_t i = 0; i < all.points_m.size(); ++i)
    if (all.normals[i].dot(Vec3(0.3, 0.2, 1).normalized()) > -0.1) {
      seen.points_m.push_back(T_true * all.points_m[i] + random_normal3(rng, 0.2e-3));
      seen.normals.push_back(T_true.linear() * all.normals[i]);
    }
  scan::GlobalPoseOptions o;
  const scan::ObjectPose p = scan::object_pose_global(ref, seen, o);
  const Iso3 D = T_true.inverse() * p.T_base_object;
  std::printf("global registration: ok %d, error %.3f mm / %.3f mrad, fitness %.3f\n", int(p.ok),
              1e3 * D.translation().norm(), 1e3 * rotation_log(D.linear()).norm(), p.fitness);
  EXPECT_TRUE(p.ok) << p.failure;
  EXPECT_LT(D.translation().norm(), 0.5e-3);
  EXPECT_LT(rotation_log(D.linear()).norm(), 10e-3);
  // Another object: a box. The bunny does not fit it.
  const scan::TriMesh box = scan::reference_object("box:0.08,0.05,0.04", "object.mesh", "");
  const scan::Cloud other = scan::sample_surface_points(scan::transformed(box, T_true), 20000, rng);
  const scan::ObjectPose q = scan::object_pose_global(ref, other, o);
  std::printf("bunny on a box: ok %d, fitness %.3f, RMSE %.3f mm: %s\n", int(q.ok), q.fitness, 1e3 * q.inlier_rmse_m,
              q.failure.c_str());
  EXPECT_FALSE(q.ok);
  EXPECT_FALSE(q.failure.empty());
}

// Issue 10.3: the true robot's base was placed by a noise-free fit of the
// exact chains over 300 configurations. Now a simulated tracker survey (16
// configurations, 0.2 mm per marker) solved as AX = ZB places it, and its
// residuals are checked against what the believed model claims: a nominal URDF
// declared as accurate to 0.05 mm under a true robot millimetres away is
// refused (exit 2) before anything moves; declared honestly (or by default,
// as a nominal model) the survey fits.
TEST(ScanRun, CellSurveyRefusesAModelWorseThanStated) {
  const fs::path dir = temp_dir("survey");
  jobs::SimulateJob sj;
  sj.robot = std::string(METROBOT_SOURCE_DIR) + "/data/robots/panda.urdf";
  sj.tool_link = "panda_link8";
  sj.markers = std::string(METROBOT_SOURCE_DIR) + "/data/tools/markers7.yaml";
  sj.configs = 10;
  sj.validation_configs = 0;
  sj.seed = 11;
  sj.output = (dir / "sim").string();
  jobs::run_simulate(sj);
  jobs::ScanRunConfig cfg = example_config();
  cfg.robot = sj.robot;
  cfg.true_robot = (dir / "sim" / "true.urdf").string();
  cfg.model_error_m = 0.05e-3;  // claims a calibrated arm
  try {
    (void)jobs::run_scan_campaign(cfg, (dir / "scan").string());
    FAIL() << "a survey millimetres off a model declared at 0.05 mm was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "robot.urdf");
    EXPECT_NE(std::string(e.what()).find("cell survey"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "scan" / "report.json"));
  // As a nominal model (the default without calibration.json): it fits; the
  // survey's figures are in the report.
  cfg.model_error_m = -1;
  cfg.count = 3;
  cfg.calibrate = false;
  cfg.evaluation_samples = 2000;
  const auto j = jobs::run_scan_campaign(cfg, (dir / "scan2").string());
  const auto& b = j["kinematics"]["base_registration"];
  std::printf("survey: %d configurations, residual %.3f mm RMS, sigma0 %.2f\n", b["configurations"].get<int>(),
              1e3 * b["rms_residual_m"].get<double>(), b["sigma0"].get<double>());
  EXPECT_EQ(b["configurations"].get<int>(), 16);
  EXPECT_GT(b["rms_residual_m"].get<double>(), 0.5e-3);  // the nominal model's error shows in the fit
  EXPECT_LT(b["sigma0"].get<double>(), 5.0);
  fs::remove_all(dir);
}
