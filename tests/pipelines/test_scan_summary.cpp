// ScanRunSummary: report.json's layout and the CLI's text from typed fields.
#include <cmath>

#include <gtest/gtest.h>

#include "metrobot/pipelines/scan_summary.hpp"

using namespace metrobot;
using namespace metrobot::pipelines;

namespace {

scan::QualityMetrics metrics(double chamfer_m) {
  scan::QualityMetrics q;
  q.chamfer_m = chamfer_m;
  q.hausdorff95_m = 2 * chamfer_m;
  q.fscores = {{0.5e-3, 0.9, 0.8, 0.85}, {1e-3, 1, 0.9, 0.95}};
  return q;
}

}  // namespace

TEST(ScanRunSummary, APausedRunSaysHowFarItGotAndNothingElse) {
  ScanRunSummary s;
  s.paused = true;
  s.seed = 9;
  s.campaign.dir = "out/campaign";
  s.campaign.measured = 4;
  s.campaign.remaining = 6;
  const auto j = s.to_json();
  EXPECT_EQ(j.size(), 3u);
  EXPECT_EQ(j["paused"], true);
  EXPECT_EQ(j["seed"], 9);
  EXPECT_EQ(j["campaign"], (nlohmann::json{{"dir", "out/campaign"}, {"measured", 4}, {"remaining", 6}}));
  EXPECT_EQ(s.brief_report(), "paused after 4 of the frames (6 remaining); run the same command again to resume\n");
}

TEST(ScanRunSummary, TheSummaryAndTheTextComeFromTheSameFields) {
  ScanRunSummary s;
  s.seed = 7;
  s.registration_brief = "registration (pose-graph): 10 frames";
  s.used_error = {0.2e-3, 0.15e-3};  // rotation, translation
  s.evaluation.mesh.absolute = metrics(0.2e-3);
  s.evaluation.camera_rms_kinematic_m = 0.3e-3;
  s.evaluation.object_pose.ok = false;
  s.campaign.placement = ScanPlacement::Direct;
  const auto j = s.to_json();
  const auto& su = j["summary"];
  EXPECT_DOUBLE_EQ(su["chamfer_m"].get<double>(), 0.2e-3);
  EXPECT_DOUBLE_EQ(su["fscore_0_5mm"].get<double>(), 0.85);
  EXPECT_DOUBLE_EQ(su["fscore_1mm"].get<double>(), 0.95);
  EXPECT_DOUBLE_EQ(su["hausdorff95_m"].get<double>(), 0.4e-3);
  EXPECT_DOUBLE_EQ(su["handeye_error_used_translation_m"].get<double>(), 0.15e-3);
  EXPECT_DOUBLE_EQ(su["handeye_error_used_rotation_rad"].get<double>(), 0.2e-3);
  EXPECT_TRUE(su["object_pose_error_m"].is_null());  // no estimate: no error
  EXPECT_FALSE(su.contains("kinematic_model_error_rms_m"));
  EXPECT_FALSE(su.contains("handeye_error_model_equivalent_translation_m"));
  EXPECT_FALSE(j.contains("kinematics"));
  EXPECT_EQ(j["campaign"]["placement"], "direct");
  EXPECT_TRUE(j["reliable"].get<bool>());
  EXPECT_EQ(s.brief_report(),
            "registration (pose-graph): 10 frames\n"
            "hand-eye used: 0.150 mm / 0.200 mrad from the truth; seed 7\n"
            "robot frame, observed part: Chamfer 0.200 mm, F@0.5mm 0.850, F@1mm 0.950, Hausdorff95 0.400 mm\n");
  // A true robot under the model: the errors against E X and the model's own error.
  s.has_model_equivalent = true;
  s.used_error_vs_model_equivalent = {0.5e-3, 0.25e-3};
  s.kinematics = ScanKinematics{};
  s.kinematics->has_view_error = true;
  s.kinematics->view_error_rms_m = 0.4e-3;
  const auto k = s.to_json();
  EXPECT_DOUBLE_EQ(k["summary"]["kinematic_model_error_rms_m"].get<double>(), 0.4e-3);
  EXPECT_DOUBLE_EQ(k["summary"]["handeye_error_model_equivalent_rotation_rad"].get<double>(), 0.5e-3);
  EXPECT_DOUBLE_EQ(k["kinematics"]["model_error_at_views_m"]["rms"].get<double>(), 0.4e-3);
  EXPECT_NE(s.brief_report().find("  (0.250 mm / 0.500 mrad from the truth the believed model can hold; its own error "
                                  "at the views 0.400 mm RMS)\n"),
            std::string::npos);
}
