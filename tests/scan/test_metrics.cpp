// Reconstruction quality metrics against analytic truth.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "metrobot/core/error.hpp"
#include "metrobot/scan/camera.hpp"
#include "metrobot/scan/metrics.hpp"
#include "metrobot/scan/objects.hpp"
#include "sphere_points.hpp"

using namespace metrobot;
using namespace metrobot::scan;

namespace {

void expect_input_error(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no InputError (expected one mentioning '" << needle << "')";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Metrics, SphereWithKnownRadialOffsetGivesThatAccuracyAndChamfer) {
  const double R = 0.05, d = 1e-3;
  const TriMesh ref = make_sphere(R, 5);
  // Samples of the reference surface pushed out by d along their facet normal:
  // on a convex mesh their exact distance to the surface is d.
  Rng rng(5);
  const SurfaceSamples s = sample_surface(ref, 300000, rng);
  std::vector<Vec3> pts;
  for (size_t i = 0; i < s.points_m.size(); ++i) pts.push_back(s.points_m[i] + d * s.normals[i]);
  MetricsOptions o;
  o.thresholds_m = {0.5 * d, 0.9 * d, 1.1 * d, 2 * d};
  o.reference_samples = 100000;
  o.align = false;
  const EvaluationResult r = evaluate_reconstruction(pts, ref, o);
  const QualityMetrics& q = r.absolute;
  std::printf(
      "offset %.3f mm: accuracy mean %.5f median %.5f p95 %.5f mm; completeness mean %.5f p95 %.5f mm; "
      "Chamfer %.5f mm; Hausdorff95 %.5f mm\n",
      1e3 * d, 1e3 * q.accuracy.mean_m, 1e3 * q.accuracy.median_m, 1e3 * q.accuracy.p95_m, 1e3 * q.completeness.mean_m,
      1e3 * q.completeness.p95_m, 1e3 * q.chamfer_m, 1e3 * q.hausdorff95_m);
  EXPECT_NEAR(q.accuracy.mean_m, d, 1e-12);
  EXPECT_NEAR(q.accuracy.median_m, d, 1e-12);
  EXPECT_NEAR(q.accuracy.p95_m, d, 1e-12);
  EXPECT_NEAR(q.accuracy.max_m, d, 1e-12);
  // Completeness: sqrt(d^2 + lateral^2) with a mean lateral gap ~0.16 mm (random samples).
  EXPECT_GE(q.completeness.mean_m, d - 1e-12);
  EXPECT_LT(q.completeness.mean_m, 1.02 * d);
  EXPECT_NEAR(q.chamfer_m, d, 0.01 * d);
  EXPECT_NEAR(q.hausdorff95_m, d, 0.06 * d);
  // F-scores around d.
  EXPECT_EQ(q.fscores[0].precision, 0.0);
  EXPECT_EQ(q.fscores[0].recall, 0.0);
  EXPECT_EQ(q.fscores[0].fscore, 0.0);
  EXPECT_EQ(q.fscores[1].precision, 0.0);
  EXPECT_EQ(q.fscores[2].precision, 1.0);
  EXPECT_GT(q.fscores[2].recall, 0.99);
  EXPECT_EQ(q.fscores[3].fscore, 1.0);
}

TEST(Metrics, TranslatedCopyShowsTheTranslationAbsolutelyAndNothingAfterAlignment) {
  const TriMesh ref = make_composite(0.1);
  Rng rng(77);
  const SurfaceSamples s = sample_surface(ref, 60000, rng);
  const Vec3 t(1.0e-3, -0.5e-3, 0.7e-3);
  std::vector<Vec3> moved;
  double expected = 0;  // mean |t . n|: distance of a shifted flat patch to its original plane
  for (size_t i = 0; i < s.points_m.size(); ++i) {
    moved.push_back(s.points_m[i] + t);
    expected += std::abs(t.dot(s.normals[i]));
  }
  expected /= s.points_m.size();
  MetricsOptions o;
  o.reference_samples = 60000;
  const EvaluationResult r = evaluate_reconstruction(moved, ref, o);
  const EvaluationResult r0 = evaluate_reconstruction(s.points_m, ref, o);
  std::printf(
      "translated by %.3f mm: absolute accuracy %.4f mm (expected mean |t.n| %.4f), Chamfer %.4f mm; aligned "
      "accuracy %.2e mm, Chamfer %.4f mm (untranslated %.4f); recovered t = (%.5f, %.5f, %.5f) mm\n",
      1e3 * t.norm(), 1e3 * r.absolute.accuracy.mean_m, 1e3 * expected, 1e3 * r.absolute.chamfer_m,
      1e3 * r.aligned.accuracy.mean_m, 1e3 * r.aligned.chamfer_m, 1e3 * r0.absolute.chamfer_m,
      -1e3 * r.T_reference_reconstruction.translation().x(), -1e3 * r.T_reference_reconstruction.translation().y(),
      -1e3 * r.T_reference_reconstruction.translation().z());
  ASSERT_TRUE(r.has_aligned);
  EXPECT_NEAR(r.absolute.accuracy.mean_m, expected, 0.05 * expected);
  EXPECT_GT(r.absolute.accuracy.p95_m, 0.9e-3);
  EXPECT_LT(r.absolute.accuracy.max_m, t.norm() + 1e-9);
  EXPECT_LT((r.T_reference_reconstruction.translation() + t).norm(), 1e-6);
  EXPECT_LT(Eigen::AngleAxisd(r.T_reference_reconstruction.linear()).angle(), 1e-5);
  EXPECT_LT(r.aligned.accuracy.mean_m, 1e-6);
  EXPECT_NEAR(r.aligned.completeness.mean_m, r0.absolute.completeness.mean_m, 1e-6);
  EXPECT_GT(r.absolute.chamfer_m, r.aligned.chamfer_m + 0.2e-3);
  EXPECT_LT(r0.absolute.accuracy.max_m, 1e-12);
}

TEST(Metrics, HalfVisibleObjectIsCompleteOnlyOverTheObservedPart) {
  const double R = 0.05;
  const TriMesh ref = make_sphere(R, 5);
  // The reconstruction covers the upper half (z > 0) of the sphere, as one view from above would.
  const auto all = testutil::fibonacci_sphere(200000, R);
  std::vector<Vec3> upper;
  for (const auto& p : all)
    if (p.z() > 0) upper.push_back(p);
  ViewSet views;
  views.intrinsics = DepthCameraModel::d435().intrinsics;
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(0, 0, 0.5);
  T.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();  // optical axis -z
  views.T_base_camera = {T};
  MetricsOptions o;
  o.align = false;
  o.reference_samples = 50000;
  const EvaluationResult masked = evaluate_reconstruction(upper, ref, o, &views);
  const EvaluationResult full = evaluate_reconstruction(upper, ref, o);
  // Visible from (0, 0, D) with incidence below 85 deg: polar angle phi with
  // (D cos phi - R) / |c - p| > cos 85 deg; the area fraction is (1 - cos phi_max) / 2.
  const double D = 0.5, c85 = std::cos(o.max_incidence_rad);
  double lo = 0, hi = M_PI / 2;
  for (int i = 0; i < 100; ++i) {
    const double phi = 0.5 * (lo + hi);
    const double cosi = (D * std::cos(phi) - R) / std::sqrt(D * D - 2 * D * R * std::cos(phi) + R * R);
    (cosi > c85 ? lo : hi) = phi;
  }
  const double frac = (1 - std::cos(lo)) / 2;
  const double seen = double(masked.observed_samples) / masked.reference_samples;
  std::printf(
      "half-visible sphere: observed fraction %.4f (analytic %.4f); recall@1mm masked %.4f, unmasked %.4f; "
      "completeness mean masked %.4f mm, unmasked %.4f mm\n",
      seen, frac, masked.absolute.fscores[1].recall, full.absolute.fscores[1].recall,
      1e3 * masked.absolute.completeness.mean_m, 1e3 * full.absolute.completeness.mean_m);
  EXPECT_TRUE(masked.masked);
  EXPECT_NEAR(seen, frac, 0.01);
  EXPECT_GT(masked.absolute.fscores[1].recall, 0.999);
  EXPECT_NEAR(full.absolute.fscores[1].recall, 0.5, 0.02);
  EXPECT_LT(masked.absolute.completeness.p95_m, 0.5e-3);
  EXPECT_GT(full.absolute.completeness.p95_m, 0.03);
  // Accuracy does not depend on the mask.
  EXPECT_DOUBLE_EQ(masked.absolute.accuracy.mean_m, full.absolute.accuracy.mean_m);
}

TEST(Metrics, RenderedViewAgreesWithTheMask) {
  // Points seen in a rendered frame lie on the observable part.
  const TriMesh ref = make_composite(0.1);
  const MeshBvh bvh(ref);
  DepthCameraModel cam = DepthCameraModel::d435();
  cam.noise = false;
  const Iso3 T = make_transform(Vec3(0.12, -0.1, 0.2), Vec3(-2.3, 0.4, 0.7));
  Iso3 look = Iso3::Identity();  // optical axis towards the origin
  {
    const Vec3 z = (-T.translation()).normalized();
    const Vec3 x = z.cross(Vec3::UnitZ()).normalized();
    look.linear().col(0) = x;
    look.linear().col(1) = z.cross(x);
    look.linear().col(2) = z;
    look.translation() = T.translation();
  }
  Rng rng(1);
  const DepthFrame f = render(cam, bvh, look, rng);
  std::vector<Vec3> pts;
  for (const auto& p : back_project(f).points_m) pts.push_back(look * p);
  ASSERT_GT(pts.size(), 10000u);
  ViewSet views{cam.intrinsics, {look}};
  MetricsOptions o;
  o.align = false;
  o.reference_samples = 40000;
  const EvaluationResult r = evaluate_reconstruction(pts, ref, o, &views);
  std::printf(
      "one rendered view of the composite: %zu points, observed %zu of %zu samples, accuracy max %.2e mm, "
      "recall@1mm %.4f, precision@0.5mm %.4f\n",
      pts.size(), r.observed_samples, r.reference_samples, 1e3 * r.absolute.accuracy.max_m,
      r.absolute.fscores[1].recall, r.absolute.fscores[0].precision);
  EXPECT_LT(r.absolute.accuracy.max_m, 1e-6);
  EXPECT_GT(r.absolute.fscores[1].recall, 0.98);
  EXPECT_LT(r.observed_samples, r.reference_samples * 6 / 10);
}

TEST(Metrics, BadInputIsAnInputError) {
  const TriMesh ref = make_sphere(0.05, 3);
  expect_input_error([&] { evaluate_reconstruction({}, ref); }, "no points");
  expect_input_error([&] { evaluate_reconstruction({Vec3(0, 0, 0), Vec3(NAN, 0, 0)}, ref); }, "point 1 is not finite");
  TriMesh flat;
  flat.vertices_m = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.triangles = {{0, 1, 2}};
  expect_input_error([&] { evaluate_reconstruction({Vec3(0, 0, 0)}, flat); }, "zero area");
  MetricsOptions o;
  o.thresholds_m = {-1};
  expect_input_error([&] { evaluate_reconstruction({Vec3(0, 0, 0)}, ref, o); }, "thresholds");
}
