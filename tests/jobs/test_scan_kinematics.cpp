// The seed's open question, issue 5: what does the kinematic calibration
// change downstream? A simulated Panda whose true kinematics differ from its
// URDF (the calibration's simulated truth: 1 mm / 2 mrad on every joint
// origin, 2 mrad encoder offsets) is calibrated from simulated tracker data
// (0.2 mm noise); then the same bunny ring scan (same seed, same true robot)
// runs believing the nominal URDF, the calibrated URDF, and the truth itself.
// The hand-eye calibration always runs with the believed model, on the
// robot, near the object.
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include "metrobot/jobs/calibrate_jobs.hpp"
#include "metrobot/jobs/scan_jobs.hpp"

namespace fs = std::filesystem;
using namespace metrobot;

namespace {
const std::string kData = std::string(METROBOT_SOURCE_DIR) + "/data";

struct Outcome {
  double model_error_m, handeye_m, camera_m, object_m, chamfer_m, f05;
  int edges_used, edges;
  double prior_m;
};

Outcome scan_with(const std::string& believed, const std::string& truth, const fs::path& dir) {
  jobs::ScanRunConfig cfg =
      jobs::ScanRunConfig::from_yaml(std::string(METROBOT_SOURCE_DIR) + "/examples/scan-bunny.yaml");
  cfg.robot = believed;
  cfg.true_robot = truth;
  cfg.evaluation_samples = 30000;
  const auto j = jobs::run_scan_campaign(cfg, dir.string());
  const auto& s = j["summary"];
  EXPECT_EQ(j["campaign"]["measured"].get<int>(), 10) << believed;
  EXPECT_TRUE(j["kinematics"].contains("base_registration"));
  int used = 0, edges = 0;
  for (const auto& e : j["reconstruction"]["registration"]["edges"]) {
    ++edges;
    used += e["used"].get<bool>();
  }
  EXPECT_TRUE(j["object_pose"]["ok"].get<bool>()) << believed;
  return {s["kinematic_model_error_rms_m"].get<double>(),
          s["handeye_error_model_equivalent_translation_m"].get<double>(),
          s["camera_position_rms_error_kinematic_m"].get<double>(),
          s["object_pose_error_m"].get<double>(),
          s["chamfer_m"].get<double>(),
          s["fscore_0_5mm"].get<double>(),
          used,
          edges,
          j["registration_priors"]["translation_m"].get<double>()};
}
}  // namespace

TEST(ScanKinematics, CalibratedModelRemovesTheKinematicErrorFromTheScan) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("metrobot_scankin_{}", ::getpid());
  fs::remove_all(dir);
  // 1. Calibration on simulated hardware: the true robot and its URDF, tracker data, identification.
  jobs::SimulateJob sj;
  sj.robot = kData + "/robots/panda.urdf";
  sj.tool_link = "panda_link8";
  sj.markers = kData + "/tools/markers7.yaml";
  sj.configs = 80;
  sj.validation_configs = 20;
  sj.seed = 11;
  sj.output = (dir / "sim").string();
  jobs::run_simulate(sj);
  ASSERT_TRUE(fs::exists(dir / "sim" / "true.urdf"));
  jobs::IdentifyJob ij;
  ij.robot = sj.robot;
  ij.tool_link = sj.tool_link;
  ij.markers = sj.markers;
  ij.measurements = (dir / "sim" / "calibration.csv").string();
  ij.output = (dir / "cal").string();
  jobs::run_identify(ij);
  const std::string truth = (dir / "sim" / "true.urdf").string();

  // 2. The same scan believing three models of the same true robot.
  const Outcome nom = scan_with(sj.robot, truth, dir / "nominal");
  const Outcome cal = scan_with((dir / "cal" / "calibrated.urdf").string(), truth, dir / "calibrated");
  const Outcome ideal = scan_with(truth, truth, dir / "ideal");
  for (auto [name, o] : {std::pair{"nominal", nom}, std::pair{"calibrated", cal}, std::pair{"truth", ideal}})
    std::printf(
        "%-10s model error %.3f mm RMS, hand-eye %.3f mm, camera (kinematic) %.3f mm RMS, object %.3f mm, "
        "Chamfer %.3f mm, F@0.5mm %.3f, prior %.3f mm, ICP edges %d of %d\n",
        name, 1e3 * o.model_error_m, 1e3 * o.handeye_m, 1e3 * o.camera_m, 1e3 * o.object_m, 1e3 * o.chamfer_m, o.f05,
        1e3 * o.prior_m, o.edges_used, o.edges);
  // The nominal model is millimetres off at the views; the calibrated one is
  // at the level of the cell survey that places the base (tracker noise
  // 0.2 mm per marker, 16 configurations): believing the truth itself leaves
  // that survey error (the base is measured, not fitted from exact FK).
  EXPECT_GT(nom.model_error_m, 1e-3);
  EXPECT_LT(cal.model_error_m, 0.3e-3);
  EXPECT_GT(ideal.model_error_m, 1e-6);
  EXPECT_LT(ideal.model_error_m, 0.3e-3);
  // Issue 10.1: a nominal URDF gets wide priors (its millimetres of model
  // error), so ICP keeps most edges (before: 2 of 20 used, the rest dropped as
  // "beyond 6 prior sigmas" of a 0.15 mm prior).
  EXPECT_GT(nom.prior_m, 3e-3);
  EXPECT_GE(4 * nom.edges_used, 3 * nom.edges);
  EXPECT_LT(cal.prior_m, 1e-3);
  // Downstream: the calibrated model scans as well as the truth would
  // (same seed, so the same camera noise), the nominal one does not.
  // (Measured, honest pipeline: nominal 3.35 mm model error, Chamfer 1.86 mm,
  // F 0.11; calibrated 0.11 mm, Chamfer 0.202 mm, F 0.966; truth 0.18 mm
  // (survey), Chamfer 0.232 mm. Before, with the exact base fit, exact scan
  // poses and the object ICP started at the truth: nominal 2.9 mm, Chamfer
  // 1.98 mm; calibrated 0.044 mm, Chamfer 0.212 mm; truth Chamfer 0.219 mm.)
  EXPECT_LT(cal.camera_m, 0.2 * nom.camera_m);
  EXPECT_LT(3 * cal.chamfer_m, nom.chamfer_m);
  EXPECT_LT(cal.chamfer_m, ideal.chamfer_m + 0.05e-3);
  EXPECT_LE(cal.chamfer_m, 0.3e-3);  // issue 5's target holds on the calibrated arm too
  EXPECT_GE(cal.f05, 0.85);
  EXPECT_LT(nom.f05, 0.5);
  fs::remove_all(dir);
}
