// The turntable scan with the robot carrying the camera (placement runner):
// the shipped Panda in the characterize cell (data/cells/turntable.yaml,
// the object on a post at z 0.30 m), hand-eye calibrated on the robot, every
// view planned and driven through the campaign runner at each angle. The
// surface is scored against the true cabinet it was not given.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "metrobot/core/mesh.hpp"
#include "metrobot/pipelines/turntable_scan.hpp"
#include "metrobot/planning/collision_world.hpp"
#include "metrobot/planning/environment.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;

namespace metrobot::pipelines {
namespace {

TEST(TurntableRunner, TheArmScansTheCabinetOnThePostWithinAMillimetre) {
  const std::string data = METROBOT_DATA_DIR;
  const RobotModel robot = RobotModel::from_urdf_file(data + "/robots/panda.urdf");
  const KinematicChain chain = robot.chain("panda_link8");
  const plan::Environment cell = plan::Environment::from_yaml_file(data + "/cells/turntable.yaml");
  const plan::CollisionWorld world(robot, chain, cell);
  ScanArm arm;
  arm.believed = &chain;
  arm.world = &world;
  arm.believed_urdf = data + "/robots/panda.urdf";
  arm.home = testutil::home();

  TurntableScanConfig cfg = turntable_example_config(data + "/objects/cabinet.ply");
  cfg.turntable.axis_point_m = Vec3(0.55, 0.0, 0.30);  // the post's top
  cfg.scan.object_xyz = cfg.turntable.axis_point_m;
  cfg.scan.placement = ScanPlacement::Runner;
  const TurntableWorld w = make_turntable_world(cfg);
  const fs::path dir = fs::temp_directory_path() / ("metrobot_turntable_runner_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const TurntableScanResult r = run_turntable_scan(cfg, w, &arm, dir.string());
  const TurntableEvaluation e = evaluate_turntable_scan(cfg, w, r);
  fs::remove_all(dir);
  std::printf("runner: hand-eye %s, %zu sets, Chamfer %.3f mm (decimated %.3f), volume ratio %.4f, coverage %.3f\n",
              r.hand_eye.calibration ? r.hand_eye.calibration->brief_report.c_str() : "-", r.sets.size(),
              1e3 * e.chamfer_m, 1e3 * e.chamfer_decimated_m, e.volume_ratio, e.coverage);
  ASSERT_FALSE(r.paused);
  ASSERT_TRUE(r.hand_eye.calibration.has_value());
  EXPECT_TRUE(r.hand_eye.calibration->on_robot);
  ASSERT_EQ(r.sets.size(), 3u);
  for (const auto& s : r.sets) EXPECT_GE(s.frames, 6) << "set at " << s.commanded_rad << " rad";
  EXPECT_TRUE(is_closed_oriented(r.decimated.mesh));
  EXPECT_LE(e.chamfer_m, 1e-3);
  EXPECT_NEAR(e.volume_ratio, 1.0, 0.02);
  EXPECT_GE(e.coverage, 0.95);
}

}  // namespace
}  // namespace metrobot::pipelines
