// The stages of `scan run`, each on its own (pipelines/scan_stages.hpp).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/files.hpp"
#include "metrobot/pipelines/scan_stages.hpp"
#include "metrobot/pipelines/scan_summary.hpp"
#include "metrobot/scan/frame_io.hpp"
#include "sphere_points.hpp"

namespace fs = std::filesystem;
using namespace metrobot;
using namespace metrobot::pipelines;

namespace {

ScanRunConfig sphere_config() {
  ScanRunConfig c;
  c.object = "sphere:0.05";
  c.object_size_m = 0;  // keep the radius
  c.object_xyz = Vec3(0.4, 0.1, 0.2);
  c.object_rpy = Vec3(0, 0, 0.5);
  c.count = 6;
  c.seed = 3;
  return c;
}

}  // namespace

TEST(ScanWorldStage, PlacesTheObjectWhereItsConfigSaysAndAimsEveryStationAtIt) {
  const ScanRunConfig cfg = sphere_config();
  const ScanWorld w = make_scan_world(cfg, "");
  EXPECT_LT((w.T_base_object.translation() - Vec3(0.4, 0.1, 0.2)).norm(), 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(w.T_base_object.linear()).angle(), 0.5, 1e-12);
  Vec3 mean = Vec3::Zero();
  for (const Vec3& v : w.object_base.vertices_m) mean += v;
  mean /= double(w.object_base.vertices_m.size());
  EXPECT_LT((mean - Vec3(0.4, 0.1, 0.2)).norm(), 1e-6);  // the sphere's centre, in the base frame
  EXPECT_LT((w.centre - Vec3(0.4, 0.1, 0.2)).norm(), 1e-6);
  for (const Vec3& v : w.object_base.vertices_m) EXPECT_NEAR((v - w.centre).norm(), 0.05, 1e-6);
  ASSERT_EQ(w.stations.size(), 6u);
  for (const Iso3& T : w.stations) {
    const Vec3 to_centre = w.centre - T.translation();
    EXPECT_NEAR(to_centre.norm(), cfg.radius_m, 1e-9);
    EXPECT_GT(T.linear().col(2).dot(to_centre.normalized()), 1 - 1e-9);  // optical axis on the object
  }
  // The initial hand-eye is the truth with exactly the configured error.
  const auto e = handeye::pose_error(w.X_initial, w.X_true);
  EXPECT_NEAR(e.translation_m, cfg.handeye_error_translation_m, 1e-12);
  EXPECT_NEAR(e.rotation_rad, cfg.handeye_error_rotation_rad, 1e-9);
  EXPECT_LT((w.X_true.translation() - cfg.handeye_xyz).norm(), 1e-15);
  EXPECT_EQ(w.camera.intrinsics.min_range_m, cfg.min_range_m);
}

TEST(ScanWorldStage, AHalfSphereTrajectoryHasARingPerLatitude) {
  ScanRunConfig cfg = sphere_config();
  cfg.trajectory = ScanTrajectory::HalfSphere;
  cfg.latitudes_rad = {0.5, 1.0};
  cfg.count = 5;
  const ScanWorld w = make_scan_world(cfg, "");
  ASSERT_EQ(w.stations.size(), 10u);
  for (size_t k = 0; k < w.stations.size(); ++k) {
    const Vec3 d = w.stations[k].translation() - w.centre;
    EXPECT_NEAR(std::asin(d.z() / d.norm()), k < 5 ? 0.5 : 1.0, 1e-9) << k;
  }
}

TEST(ScanHandEyeStage, DirectPosesRecoverTheTruthAndWithoutCalibrationTheInitialGuessIsUsed) {
  ScanRunConfig cfg = sphere_config();
  cfg.placement = ScanPlacement::Direct;
  const ScanWorld w = make_scan_world(cfg, "");
  const HandEyeStage s = calibrate_hand_eye(cfg, w, nullptr);
  ASSERT_TRUE(s.calibration.has_value());
  EXPECT_EQ(s.calibration->poses, 8 * 3 * 3);
  EXPECT_FALSE(s.calibration->on_robot);
  const auto e = handeye::pose_error(s.X_used, w.X_true);
  EXPECT_LT(e.translation_m, 0.5e-3);  // from 2 mm / 4.5 mrad
  EXPECT_LT(e.rotation_rad, 1e-3);
  EXPECT_NEAR(s.calibration->error.translation_m, e.translation_m, 1e-15);
  EXPECT_GT(s.std_translation_m, 0);
  EXPECT_LT(s.std_translation_m, 1e-3);
  cfg.calibrate = false;
  const HandEyeStage n = calibrate_hand_eye(cfg, w, nullptr);
  EXPECT_FALSE(n.calibration.has_value());
  EXPECT_TRUE(n.X_used.isApprox(w.X_initial, 1e-15));
  EXPECT_EQ(n.std_translation_m, cfg.handeye_error_translation_m);
  EXPECT_EQ(n.std_rotation_rad, cfg.handeye_error_rotation_rad);
}

TEST(ScanPriors, QuadratureOfHandEyeRobotNoiseAndModelErrorUnlessTheYamlGivesThem) {
  ScanRunConfig cfg;
  cfg.robot_sigma_translation_m = 3e-4;
  cfg.robot_sigma_rotation_rad = 1e-3;
  const RegistrationPriors p = registration_priors(cfg, 12e-4, 2e-3, "test", 4e-4, 2e-3);
  EXPECT_NEAR(p.translation_m, 13e-4, 1e-15);  // sqrt(4^2 + 3^2 + 12^2) = 13
  EXPECT_NEAR(p.rotation_rad, 3e-3, 1e-15);    // sqrt(2^2 + 1^2 + 2^2) = 3
  EXPECT_NE(p.source.find("(test)"), std::string::npos);
  cfg.priors_given = true;
  cfg.reconstruction.registration.prior_sigma_translation_m = 7e-3;
  EXPECT_EQ(registration_priors(cfg, 12e-4, 2e-3, "test", 4e-4, 2e-3).translation_m, 7e-3);
}

// A reconstruction 1 mm outside a sphere of 5 cm: every point is 1 mm from
// the reference (accuracy) and every reference sample about 1 mm from the
// points (completeness): Chamfer about 1 mm, no F-score at 0.5 mm, all at 2 mm.
TEST(ScanEvaluationStage, AnOffsetSphereHasTheKnownChamfer) {
  ScanRunConfig cfg = sphere_config();
  cfg.evaluation_samples = 20000;
  const ScanWorld w = make_scan_world(cfg, "");
  ScanReconstruction r;
  r.rec.fusion.mesh.vertices_m = testutil::fibonacci_sphere(60000, 0.051, w.centre);
  r.rec.object.ok = true;
  r.rec.object.T_base_object = Eigen::Translation3d(0.003, 0, 0) * w.T_base_object;
  const ScanEvaluation e = evaluate_scan(cfg, w, nullptr, r);
  std::printf("offset sphere: accuracy %.4f mm, completeness %.4f mm, Chamfer %.4f mm, H95 %.4f mm\n",
              1e3 * e.mesh.absolute.accuracy.mean_m, 1e3 * e.mesh.absolute.completeness.mean_m,
              1e3 * e.mesh.absolute.chamfer_m, 1e3 * e.mesh.absolute.hausdorff95_m);
  // Accuracy: 1 mm plus the tessellation's sagitta (< 0.02 mm); completeness:
  // 1 mm in quadrature with the distance to the nearest point of the lattice
  // (spacing ~0.7 mm for 60000 points): above 1 mm, below 1.08 mm.
  EXPECT_NEAR(e.mesh.absolute.accuracy.mean_m, 1e-3, 0.02e-3);
  EXPECT_GT(e.mesh.absolute.completeness.mean_m, 1e-3);
  EXPECT_LT(e.mesh.absolute.completeness.mean_m, 1.08e-3);
  EXPECT_NEAR(e.mesh.absolute.chamfer_m, 0.5 * (e.mesh.absolute.accuracy.mean_m + e.mesh.absolute.completeness.mean_m),
              1e-15);
  EXPECT_NEAR(e.mesh.absolute.chamfer_m, 1.02e-3, 0.03e-3);
  EXPECT_EQ(fscore_at(e.mesh.absolute, 0.5e-3), 0.0);
  EXPECT_NEAR(fscore_at(e.mesh.absolute, 2e-3), 1.0, 1e-9);
  EXPECT_NEAR(e.object_pose.error.translation_m, 3e-3, 1e-12);  // the object pose scored against the truth
  EXPECT_FALSE(e.has_view_error);
  EXPECT_FALSE(e.noise_floor.has_value());
  // The same points on the surface: the distance is the tessellation's alone.
  r.rec.fusion.mesh.vertices_m = testutil::fibonacci_sphere(60000, 0.05, w.centre);
  EXPECT_LT(evaluate_scan(cfg, w, nullptr, r).mesh.absolute.chamfer_m, 0.15e-3);
}

// Direct placement end to end (campaign, reconstruction, evaluation with the
// noise floor): the registration kept for a resume is the one of the real
// frames, not the noise floor's (which fuses the same frames at the true poses).
TEST(ScanPipeline, DirectPlacementKeepsTheRegistrationOfTheRealFrames) {
  ScanRunConfig cfg = sphere_config();
  cfg.placement = ScanPlacement::Direct;
  cfg.calibrate = false;
  cfg.count = 4;
  cfg.noise_floor = true;
  cfg.evaluation_samples = 5000;
  const fs::path dir = fs::temp_directory_path() / ("metrobot_scan_stages_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const ScanWorld w = make_scan_world(cfg, "");
  const ScanCampaign c = run_scan_campaign_stage(cfg, w, nullptr, w.X_initial, {{}, dir.string(), "output", nullptr});
  EXPECT_EQ(c.measured, 4);
  EXPECT_EQ(scan::read_frames((dir / "campaign" / "data").string()).size(), 4u);
  RegistrationPriors priors{2e-3, 4.5e-3, "test"};
  const ScanReconstruction r = reconstruct_scan(cfg, w, nullptr, w.X_initial, priors, c.dir, nullptr);
  ASSERT_FALSE(r.paused);
  EXPECT_EQ(r.frames.size(), 4u);
  EXPECT_EQ(r.options.registration.prior_sigma_translation_m, 2e-3);
  const ScanEvaluation e = evaluate_scan(cfg, w, nullptr, r);
  ASSERT_TRUE(e.noise_floor.has_value());
  const auto kept = nlohmann::json::parse(read_text_file((dir / "campaign" / "registration.json").string()));
  ASSERT_EQ(kept["T_base_camera"].size(), 4u);
  for (size_t k = 0; k < 4; ++k)
    EXPECT_TRUE(from_rows(kept["T_base_camera"][k].get<std::vector<std::vector<double>>>())
                    .isApprox(r.rec.registration.T_base_camera[k], 1e-12))
        << k;
  // The kinematic camera poses of direct placement are the stations with the initial hand-eye's error.
  EXPECT_NEAR(e.camera_rms_kinematic_m, (w.X_initial.inverse() * w.X_true).translation().norm(), 1e-3);
  fs::remove_all(dir);
}
