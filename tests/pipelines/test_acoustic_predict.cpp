// `acoustic predict` as a stage, and the summaries' JSON and text.
#include <gtest/gtest.h>

#include <cmath>

#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/pipelines/acoustic_predict.hpp"
#include "metrobot/pipelines/acoustic_summaries.hpp"

namespace metrobot::pipelines {
namespace {

using namespace metrobot::acoustics;

TEST(AcousticPredictStage, TargetMajorRowsOfTheMonopoleAndTheInvalidTargets) {
  GeodesicSphereOptions go;
  go.target_edge_m = 0.1;
  const TriMesh mesh = geodesic_sphere(go);
  std::vector<Source> src(1);
  std::vector<PressureSample> rows;
  for (const auto& p : measurement_points(mesh, ElementKind::P1))
    for (double f : {400.0, 800.0}) rows.push_back({p.position_m, f, pressure(src, p.position_m, f, Medium{})});
  FieldReconstructorOptions fo;
  fo.reconstruction.source_radius_m = 0.05;
  const auto rec = make_field_reconstructor(fo);
  const std::vector<Vec3> targets = {{1, 0, 0}, {0, -2, 0.5}, {0.01, 0, 0}};  // the last inside the source region
  const FieldPrediction fp = predict_field(*rec, rows, targets);
  ASSERT_EQ(fp.frequencies_hz, (std::vector<double>{400, 800}));
  ASSERT_EQ(fp.rows.size(), 6u);
  for (size_t i = 0; i < 4; ++i) {  // the two valid targets
    EXPECT_EQ(fp.rows[i].x_m, targets[i / 2]);
    EXPECT_EQ(fp.rows[i].frequency_hz, fp.frequencies_hz[i % 2]);
    const cd q = pressure(src, targets[i / 2], fp.rows[i].frequency_hz, Medium{});
    EXPECT_LT(std::abs(fp.rows[i].pressure_pa - q), 1e-6 * std::abs(q));
  }
  EXPECT_EQ(fp.valid, (std::vector<char>{1, 1, 0}));
  ASSERT_EQ(fp.fit_records.size(), 2u);
  EXPECT_EQ(fp.fit_records[1]["frequency_hz"].get<double>(), 800);
  const ValidityVerdict v = validity_verdict(targets, {2, 3, 4}, "t.csv", fp.valid, "outside r", {"a fit issue"});
  ASSERT_EQ(v.invalid_targets.size(), 1u);
  EXPECT_EQ(v.invalid_targets[0].index, 2u);
  EXPECT_EQ(v.invalid_targets[0].line, 4);
  ASSERT_EQ(v.reliability_issues.size(), 2u);
  EXPECT_NE(v.reliability_issues[0].find("1 of 3 targets"), std::string::npos) << v.reliability_issues[0];
  EXPECT_NE(v.reliability_issues[0].find("t.csv:4"), std::string::npos);
  EXPECT_EQ(v.reliability_issues[1], "a fit issue");
  EXPECT_FALSE(v.reliable());
}

TEST(AcousticSummaries, JsonAndTextCarryTheFields) {
  EvaluateSummary e;
  e.predicted = "p.csv";
  e.error.frequencies = {{500, 12, 0.01, 0.002, 0.02}};
  e.error.relative_l2_error = 0.01;
  const auto j = e.to_json();
  EXPECT_EQ(j["frequencies"][0]["points"].get<size_t>(), 12u);
  EXPECT_EQ(j["relative_l2_error"].get<double>(), 0.01);
  EXPECT_NE(e.brief_report().find("     500.000       12   1.000000e-02"), std::string::npos) << e.brief_report();
  AcousticCampaignSummary c;
  c.exit_status = 3;
  c.config = "c.yaml";
  c.output = "out";
  c.journal = "out/journal";
  EXPECT_EQ(c.to_json().size(), 3u);  // paused: exit_status, journal, status
  EXPECT_EQ(c.brief_report(), "paused: resume with `metrobot acoustic campaign c.yaml --output out`\n");
  c.finished = true;
  c.points = 10;
  c.measured = 7;
  c.frequencies = {{250, 7, 0.0123, 1e-3, 5, 0.01, 4}};
  EXPECT_EQ(c.to_json()["frequencies"][0]["order"].get<int>(), 4);
  EXPECT_TRUE(c.to_json()["reliable"].get<bool>());
  EXPECT_NE(c.brief_report().find("     250.0 Hz: relative L2 error on the circle 1.230e-02 (lambda 1.00e-03)"),
            std::string::npos)
      << c.brief_report();
}

}  // namespace
}  // namespace metrobot::pipelines
