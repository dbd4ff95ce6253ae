// The main job's stages on their own (issue 11.3): each takes the run's
// context and returns its result; figures checked against the simulated truth.
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "metrobot/jobs/run_stages.hpp"

namespace fs = std::filesystem;

namespace metrobot::jobs {
namespace {

RunConfig small_config() {
  RunConfig c;
  c.seed = 5;
  c.candidates = 80;
  c.select = 30;
  c.validation = 15;
  c.budgets = {15, 30};
  c.random_draws = 2;
  c.scan_enabled = false;
  c.acoustics_enabled = false;
  return c;
}

TEST(RunStages, CalibrationStageOnItsOwnRecoversTheTrueRobot) {
  const fs::path out = fs::path(::testing::TempDir()) / "stage-cal";
  fs::remove_all(out);
  RunContext ctx(small_config(), out.string());
  const pipelines::RunCalibrationSummary cal = run_calibration_stage(ctx);
  // The simulated true robot differs by ~mm; calibration from 30 configurations
  // with 0.2 mm tracker noise brings the error vs truth well under 0.2 mm.
  EXPECT_GT(cal.before_rms_mm(), 1.0);
  EXPECT_LT(cal.after_rms_mm(), 0.2);
  EXPECT_EQ(cal.n_parameters, 49);  // Panda, 7 markers: the README's figure
  ASSERT_EQ(cal.curve.to_json().size(), 2u);
  EXPECT_EQ(cal.curve.to_json()[1]["configurations"], 30);
  EXPECT_EQ(cal.curve.budgets.size(), 2u);
  EXPECT_GT(cal.selected_index.O1, 0);
  EXPECT_TRUE(fs::exists(cal.calibrated_urdf));
  EXPECT_TRUE(fs::exists(cal.true_urdf));
  EXPECT_TRUE(ctx.reliability_issues.empty());
  // The report section comes from the result, not from a re-run.
  report_calibration_stage(ctx, cal);
  EXPECT_NE(ctx.html.body().find("1. Kinematic calibration"), std::string::npos);
  EXPECT_NE(ctx.html.body().find(fmt::format("{:.4f} mm", cal.after_mean_mm())), std::string::npos);

  // Same seed, same stage: the same figures (one generator threads the stages).
  RunContext again(small_config(), (out / "again").string());
  const pipelines::RunCalibrationSummary cal2 = run_calibration_stage(again);
  EXPECT_EQ(cal2.after_rms_mm(), cal.after_rms_mm());
  EXPECT_EQ(cal2.curve.to_json(), cal.curve.to_json());
}

TEST(RunStages, CellStagePlansAndRunsACampaignWithTheCalibratedRobot) {
  const fs::path out = fs::path(::testing::TempDir()) / "stage-cell";
  fs::remove_all(out);
  RunConfig c = small_config();
  c.trajectory = std::string(METROBOT_SOURCE_DIR) + "/data/trajectories/rings.yaml";  // 24 poses: quick
  RunContext ctx(c, out.string());
  (void)run_calibration_stage(ctx);
  const CellStage cell = run_cell_stage(ctx);
  const int total = cell.plan["total"].get<int>();
  EXPECT_EQ(total, 24);
  EXPECT_GT(cell.plan["reachable"].get<int>(), total / 4);
  EXPECT_LE(cell.plan["reachable"].get<int>(), total);
  // The ring campaign: every waypoint accounted for, measured ones on disk.
  const int n = cell.campaign["total"].get<int>();
  EXPECT_EQ(n, 24);
  EXPECT_EQ(
      cell.campaign["measured"].get<int>() + cell.campaign["skipped"].get<int>() + cell.campaign["failed"].get<int>(),
      n);
  EXPECT_GT(cell.campaign["measured"].get<int>(), 0);
  EXPECT_TRUE(fs::exists(out / "campaign" / "journal"));
  EXPECT_TRUE(fs::exists(out / "cell" / "reachability.svg"));
  EXPECT_NE(ctx.html.body().find("Robot cell"), std::string::npos);
}

TEST(RunStages, DisabledStagesReturnNullAndSaySo) {
  const fs::path out = fs::path(::testing::TempDir()) / "stage-off";
  RunContext ctx(small_config(), out.string());
  EXPECT_TRUE(run_scan_stage(ctx).is_null());
  EXPECT_TRUE(run_acoustics_stage(ctx).is_null());
  EXPECT_NE(ctx.html.body().find("scan.enabled: false"), std::string::npos);
  EXPECT_NE(ctx.html.body().find("acoustics.enabled: false"), std::string::npos);
}

}  // namespace
}  // namespace metrobot::jobs
