// The acoustic campaign's stages, each alone, against analytic truth.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/pipelines/acoustic_campaign.hpp"
#include "metrobot/pipelines/acoustic_noise_study.hpp"
#include "metrobot/pipelines/acoustic_report.hpp"

namespace metrobot::pipelines {
namespace {

using namespace metrobot::acoustics;

TriMesh sphere(const Vec3& c, double diameter, double edge) {
  GeodesicSphereOptions o;
  o.center_m = c;
  o.diameter_m = diameter;
  o.target_edge_m = edge;
  return geodesic_sphere(o);
}

/// e^{-ikr} / (4 pi r), written out here (independent of acoustics::green).
std::complex<double> monopole(const Vec3& s, const Vec3& x, double f) {
  const double k = 2 * M_PI * f / 343.0, r = (x - s).norm();
  return std::exp(std::complex<double>(0, -k * r)) / (4 * M_PI * r);
}

TEST(AcousticSetupStage, CentreRadiusSourceRegionAndCircleFromTheMesh) {
  const Vec3 c(0.5, 0.1, 0.3);
  const TriMesh mesh = sphere(c, 0.5, 0.1);
  AcousticSetupOptions o;
  o.circle_radius_m = 0.8;
  o.circle_points = 12;
  AcousticSetup s = acoustic_setup(mesh, ElementKind::P1, o);
  EXPECT_LT((s.center_m - c).norm(), 1e-9);
  EXPECT_NEAR(s.radius_m, 0.25, 1e-9);
  EXPECT_EQ(s.points.size(), mesh.vertices_m.size());
  EXPECT_NEAR(s.reconstruction.source_radius_m, 0.1, 1e-9);  // 0.4 x the mesh radius
  EXPECT_LT((s.reconstruction.center_m - c).norm(), 1e-9);
  ASSERT_EQ(s.circle_m.size(), 12u);
  for (size_t i = 0; i < 12; ++i) {
    EXPECT_NEAR((s.circle_m[i] - c).norm(), 0.8, 1e-12);
    EXPECT_NEAR(s.circle_m[i].z(), c.z(), 1e-12);
  }
  EXPECT_NEAR(s.circle_m[3].y() - c.y(), 0.8, 1e-12);  // a quarter turn from +x
  o.studied_size_m = Vec3(0.3, 0.4, 0.0);
  EXPECT_NEAR(acoustic_setup(mesh, ElementKind::P1, o).reconstruction.source_radius_m, 0.25, 1e-12);
  o.source_radius_m = 0.07;  // given wins
  EXPECT_NEAR(acoustic_setup(mesh, ElementKind::P1, o).reconstruction.source_radius_m, 0.07, 1e-12);
}

TEST(AcousticSetupStage, ErrorsNameTheField) {
  const TriMesh mesh = sphere(Vec3::Zero(), 0.5, 0.1);
  AcousticSetupOptions o;
  o.circle_points = 4;
  try {
    (void)acoustic_setup(mesh, ElementKind::P0, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "circle_points");
  }
  o.circle_points = 100;
  o.method = ReconstructionMethod::BemCombined;
  try {
    (void)acoustic_setup(mesh, ElementKind::P0, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "method");
  }
}

/// Noise-free samples of a monopole at `s` on the P1 points of a sphere, two frequencies.
std::vector<PressureSample> monopole_samples(const TriMesh& mesh, const Vec3& s) {
  std::vector<PressureSample> out;
  for (const auto& p : measurement_points(mesh, ElementKind::P1))
    for (double f : {1000.0, 500.0}) out.push_back({p.position_m, f, monopole(s, p.position_m, f)});
  return out;
}

TEST(AcousticReconstructionStage, FitsEachFrequencyAndPredictsTheMonopole) {
  const Vec3 c(0.5, 0.1, 0.3);
  const TriMesh mesh = sphere(c, 0.5, 0.07);
  AcousticSetupOptions so;
  so.source_radius_m = 0.05;
  const AcousticSetup setup = acoustic_setup(mesh, ElementKind::P1, so);
  FieldReconstructorOptions fo;
  fo.reconstruction = setup.reconstruction;
  const auto samples = monopole_samples(mesh, c);
  const auto fits = reconstruct_per_frequency(samples, fo, setup.circle_m);
  ASSERT_EQ(fits.size(), 2u);
  EXPECT_EQ(fits[0].frequency_hz, 500.0);  // ascending
  EXPECT_EQ(fits[1].frequency_hz, 1000.0);
  for (const auto& ff : fits) {
    EXPECT_EQ(ff.points, mesh.vertices_m.size());
    EXPECT_EQ(ff.invalid_targets, 0u);
    ASSERT_EQ(ff.predicted.size(), setup.circle_m.size());
    for (size_t i = 0; i < ff.predicted.size(); ++i)
      EXPECT_LT(std::abs(ff.predicted[i] - monopole(c, setup.circle_m[i], ff.frequency_hz)),
                1e-6 * std::abs(monopole(c, setup.circle_m[i], ff.frequency_hz)));
  }
  // Targets inside the source region are counted, not hidden.
  const auto inner = reconstruct_per_frequency(samples, fo, circle_points(c, 0.01, 10));
  EXPECT_EQ(inner[0].invalid_targets, 10u);
}

TEST(AcousticScoreStage, RelativeErrorAgainstTheAnalyticSource) {
  const Vec3 c(0, 0, 0), s(0.01, 0.0, 0.0);
  const std::vector<Vec3> targets = circle_points(c, 1.0, 16);
  FrequencyFit ff;
  ff.frequency_hz = 700;
  for (const auto& x : targets) ff.predicted.push_back(1.02 * monopole(s, x, 700));  // 2 % too loud
  std::vector<Source> src(1);
  src[0].position_m = s;
  const auto scores = score_against_sources({ff}, src, Medium{}, targets);
  ASSERT_EQ(scores.size(), 1u);
  EXPECT_NEAR(scores[0].relative_l2_error, 0.02, 1e-12);
  for (size_t i = 0; i < targets.size(); ++i)
    EXPECT_LT(std::abs(scores[0].reference[i] - monopole(s, targets[i], 700)), 1e-15);
}

TEST(AcousticReportStage, SectionHasEveryPictureAndARowPerFrequency) {
  const Vec3 c(0, 0, 0);
  const TriMesh mesh = sphere(c, 0.5, 0.1);
  AcousticSetupOptions so;
  so.source_radius_m = 0.05;
  so.circle_points = 24;
  const AcousticSetup setup = acoustic_setup(mesh, ElementKind::P1, so);
  FieldReconstructorOptions fo;
  fo.reconstruction = setup.reconstruction;
  const auto samples = monopole_samples(mesh, c);
  const auto fits = reconstruct_per_frequency(samples, fo, setup.circle_m);
  std::vector<Source> src(1);
  src[0].position_m = c;
  const auto scores = score_against_sources(fits, src, Medium{}, setup.circle_m);
  AcousticCampaignFacts facts;
  facts.measured = setup.points.size();
  facts.source = "monopole:0,0,0";
  const std::string html = acoustic_campaign_section(mesh, ElementKind::P1, setup, samples, fits, scores, facts);
  size_t svgs = 0;
  for (size_t p = html.find("<svg"); p != std::string::npos; p = html.find("<svg", p + 1)) ++svgs;
  EXPECT_EQ(svgs, 6u);  // amplitude, phase, level and phase on the circle, error, balloon
  EXPECT_NE(html.find("Measured amplitude at 1000 Hz"), std::string::npos);  // middle of {500, 1000}
  EXPECT_NE(html.find("<td>500</td>"), std::string::npos);
  EXPECT_EQ(html.find("could not be reached"), std::string::npos);  // nothing skipped
  EXPECT_NE(acoustic_campaign_page(html, {"a reason"}).find("Not to be trusted as it stands: a reason"),
            std::string::npos);
}

TEST(AcousticNoiseStudy, BiasedNoiseShrinksTheAmplitudeByTheExpectedFactor) {
  NoiseStudyOptions o;
  o.edges_m = {0.1, 0.05};
  o.trials = 4;
  const NoiseStudyResult r = run_noise_study(o);
  const double sphi = 2 * M_PI * o.sigma;
  EXPECT_NEAR(r.expected_biased_gain, std::exp(-sphi * sphi / 2), 1e-12);
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_LT(r.points[0], r.points[1]);
  EXPECT_LT(r.error_unbiased[1], r.error_unbiased[0]);  // more points, less error
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(r.gain_unbiased[i], 1.0, 0.02) << i;
    EXPECT_NEAR(r.gain_biased[i], r.expected_biased_gain, 0.02) << i;
  }
  EXPECT_GT(r.error_biased[1], r.error_unbiased[1]);  // the bias stays
  EXPECT_NE(r.html.find("<svg"), std::string::npos);
}

}  // namespace
}  // namespace metrobot::pipelines
