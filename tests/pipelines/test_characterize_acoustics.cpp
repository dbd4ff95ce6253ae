// The acoustic stage of `characterize` on a closed, non-spherical object (a
// 25 cm box with rounded edges, three interior sources): measurement surface
// at 5 cm, 3 cm resolution, 1 % measurement and 0.2 mm position noise;
// holography on the believed mesh (true, then perturbed as a scan would),
// scored against the analytic sources; PU / Kirchhoff against holography on
// the same data.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "characterize_acoustics_object.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/pipelines/characterize_acoustics.hpp"
#include "turntable_measure.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;
using namespace metrobot::pipelines;

namespace {

const Vec3 kCenter(0.5, 0.0, 0.3);

CharacterizeAcousticsOptions options(ProbeKind probe) {
  CharacterizeAcousticsOptions o;
  o.frequencies_hz = {500, 1000, 2000};
  o.distance_m = 0.05;
  o.resolution_m = 0.03;
  o.sigma_measure = 0.01;
  o.sigma_velocity = 0.01;
  o.sigma_position_m = 0.0002;
  o.probe = probe;
  o.seed = 5;
  return o;
}

void print(const char* what, const CharacterizeAcousticsResult& r) {
  std::printf("%s: %zu points, %d unknowns\n", what, r.points.size(),
              r.frequencies.front().holography->model->problem.unknowns());
  for (const auto& f : r.frequencies)
    std::printf(
        "  %5.0f Hz lambda %.2e: holography far %.2e near %.2e velocity %.3f | band p90 far %.2e near %.2e velocity "
        "%.3f | ES far %.2e near %.2e | expansion far %.2e near %.2e | Kirchhoff far %.2e (vs holography %.2e) | "
        "%.1f s model, %.1f s band\n",
        f.frequency_hz, f.holography->fit.lambda, f.holography_error.far, f.holography_error.near,
        f.holography_error.velocity, f.far_band.pressure_rel_p90, f.near_band.pressure_rel_p90,
        f.far_band.velocity_rel_p90, f.equivalent_error.far, f.equivalent_error.near, f.expansion_error.far,
        f.expansion_error.near, f.kirchhoff_error.far, f.kirchhoff_vs_holography_far, f.model_s, f.band_s);
}

/// The bounds: far <= 1e-2 (500, 1000, 2000 Hz), near <= 6e-2,
/// velocity <= 0.4 at 1 and 2 kHz (here at 500 Hz as well). The combined
/// layer (the stage's default) meets them at 2 kHz, next to the box's
/// interior Dirichlet eigenfrequency (2,1,1) (1.98 kHz for the sharp
/// 25 x 20 x 15 cm box), where the single layer's velocity was 1.87 (true
/// mesh) and 1.91 (perturbed) whatever lambda (the single-layer test below
/// keeps that failure measured). Combined, eta = 4k, off-surface velocity
/// stencil: 0.13 / 0.09 / 0.13 at 500 / 1000 / 2000 Hz (perturbed, pressure).
void expect_done_when(const CharacterizeAcousticsResult& r, const char* what) {
  for (const auto& f : r.frequencies) {
    EXPECT_LT(f.holography_error.far, 1e-2) << what << " " << f.frequency_hz;
    EXPECT_LT(f.holography_error.near, 6e-2) << what << " " << f.frequency_hz;
    EXPECT_LT(f.holography_error.velocity, 0.4) << what << " " << f.frequency_hz;
  }
}

}  // namespace

// The true geometry as the believed mesh, PU probe: holography meets the
// issue's bounds; the Kirchhoff-Helmholtz integral of the same PU data gives
// the far field with no inverse problem, within 3e-2 of the truth and of
// the holography; the stated band is of the order of the errors; the
// comparisons run; the outputs have their documented shape.
TEST(CharacterizeAcoustics, TrueGeometryPuProbeMeetsTheBounds) {
  const TriMesh object = testutil::rounded_box(kCenter);
  const AcousticTruth truth{testutil::rounded_box_sources(kCenter)};
  const auto o = options(ProbeKind::Pu);
  const auto r = characterize_acoustics(object, o, simulated_acoustic_measure(truth.sources, o), &truth, "box.ply");
  print("true geometry, PU", r);
  expect_done_when(r, "true geometry");
  for (const auto& f : r.frequencies) {
    EXPECT_LT(f.kirchhoff_error.far, 3e-2) << f.frequency_hz;
    EXPECT_LT(f.kirchhoff_vs_holography_far, 3e-2) << f.frequency_hz;
    EXPECT_GT(f.far_band.pressure_rel_p90, 0.0);
    EXPECT_LT(f.far_band.pressure_rel_p90, 10 * f.holography_error.far + 1e-3) << f.frequency_hz;
    ASSERT_TRUE(f.equivalent_sources && f.expansion);
    EXPECT_TRUE(std::isfinite(f.equivalent_error.far) && std::isfinite(f.expansion_error.far));
  }
  // surface_velocity.csv: one row per collocation point and frequency, outward unit normals.
  const int n = r.frequencies.front().holography->model->problem.unknowns();
  ASSERT_EQ(r.surface_velocity.size(), size_t(3 * n));
  const CsvTable t = parse_csv(format_surface_velocity_csv(r.surface_velocity), "sv.csv");
  EXPECT_EQ(t.header, (std::vector<std::string>{"x", "y", "z", "nx", "ny", "nz", "frequency", "re", "im"}));
  for (const auto& s : r.surface_velocity) {
    EXPECT_NEAR(s.normal.norm(), 1.0, 1e-9);
    EXPECT_GT(s.normal.dot(s.x_m - kCenter), 0.0);
  }
  // Prediction anywhere outside; inside is refused.
  const std::vector<Vec3> targets = {kCenter + Vec3(0.3, 0.2, 0.1), kCenter + Vec3(0, 0, 0.1)};
  const auto pred = characterize_predict(r, targets);
  ASSERT_EQ(pred.size(), 6u);
  const cd want = pressure(truth.sources, targets[0], 1000, o.medium);
  EXPECT_LT(std::abs(pred[2].pressure_pa - want), 3e-2 * std::abs(want));
  EXPECT_THROW(characterize_predict(r, {kCenter}), InputError);
  const auto summary = characterize_acoustics_summary(r);
  EXPECT_EQ(summary["probe"], "pu");
  EXPECT_EQ(summary["frequencies"].size(), 3u);
  EXPECT_EQ(summary["frequencies"][1]["holography"]["regularisation"], "gcv");
}

// The believed mesh is the true one with every vertex moved by 0.25 mm per
// axis (0.43 mm RMS, a scan's error): the bounds still hold (the figures are
// printed beside the true geometry's).
TEST(CharacterizeAcoustics, PerturbedBelievedMeshPressureProbe) {
  const TriMesh object = testutil::rounded_box(kCenter);
  const TriMesh believed = testutil::perturbed(object, 0.00025, 3);
  const AcousticTruth truth{testutil::rounded_box_sources(kCenter)};
  auto o = options(ProbeKind::Pressure);
  o.compare = false;
  o.uncertainty_draws = 0;
  const auto r = characterize_acoustics(believed, o, simulated_acoustic_measure(truth.sources, o), &truth);
  print("perturbed believed mesh, pressure probe", r);
  expect_done_when(r, "perturbed mesh");
  EXPECT_TRUE(r.frequencies.front().kirchhoff_far_pa.empty());
}

// The peer run on the same data: at 2 kHz, next to an interior Dirichlet
// eigenfrequency of the box, the single layer fits the field but its
// velocity is wrong by an interior mode; the combined layer's is not.
TEST(CharacterizeAcoustics, CombinedLayerRemovesTheSingleLayersInteriorResonance) {
  const TriMesh object = testutil::rounded_box(kCenter);
  const AcousticTruth truth{testutil::rounded_box_sources(kCenter)};
  auto o = options(ProbeKind::Pressure);
  o.frequencies_hz = {2000};
  o.compare = false;
  o.uncertainty_draws = 0;
  const auto combined = characterize_acoustics(object, o, simulated_acoustic_measure(truth.sources, o), &truth);
  o.layer = acoustics::HolographyLayer::Single;
  const auto single = characterize_acoustics(object, o, simulated_acoustic_measure(truth.sources, o), &truth);
  const auto& c = combined.frequencies.front().holography_error;
  const auto& s = single.frequencies.front().holography_error;
  std::printf("2 kHz velocity: single %.3f, combined %.3f; far single %.2e, combined %.2e\n", s.velocity, c.velocity,
              s.far, c.far);
  EXPECT_GT(s.velocity, 1.0);
  EXPECT_LT(c.velocity, 0.4);
  EXPECT_LT(s.far, 1e-2);  // the field itself is right with both
  EXPECT_LT(c.far, 1e-2);
  // Above `compress_above` unknowns the velocity operator is an H-matrix: the same figures, less memory, and
  // the summary says which.
  o.layer = acoustics::HolographyLayer::Combined;
  o.compress_above = 100;
  const auto compressed = characterize_acoustics(object, o, simulated_acoustic_measure(truth.sources, o), &truth);
  const auto& h = compressed.frequencies.front().holography_error;
  const auto js = characterize_acoustics_summary(compressed)["frequencies"][0]["holography"]["velocity_operator"],
             jd = characterize_acoustics_summary(combined)["frequencies"][0]["holography"]["velocity_operator"];
  std::printf("compressed W: %.1f MB against %.1f MB; velocity %.4f (dense %.4f), far %.3e (%.3e)\n",
              js["mb"].get<double>(), jd["mb"].get<double>(), h.velocity, c.velocity, h.far, c.far);
  EXPECT_TRUE(js["compressed"].get<bool>());
  EXPECT_FALSE(jd["compressed"].get<bool>());
  EXPECT_NEAR(h.velocity, c.velocity, 1e-3 * c.velocity);
  EXPECT_NEAR(h.far, c.far, 1e-6);
  EXPECT_NEAR(h.near, c.near, 1e-5);
}

TEST(CharacterizeAcoustics, RefusesBadOptionsAndData) {
  auto o = options(ProbeKind::Pressure);
  o.near_distance_m = 0.06;
  try {
    o.validate();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "near_distance_m");
  }
  o = options(ProbeKind::Pu);
  o.frequencies_hz = {1000};
  o.resolution_m = 0.06;
  const TriMesh object = testutil::rounded_box(kCenter, 0.05);
  // A pressure-only callback for a PU probe.
  const AcousticMeasure no_velocity = [](const std::vector<MeasurementPoint>& pts, const std::vector<double>& f) {
    return std::vector<ProbeData>{{f[0], std::vector<cd>(pts.size(), 1.0), {}}};
  };
  try {
    characterize_acoustics(object, o, no_velocity);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "measure[0].velocity_m_s") << e.what();
  }
  TriMesh open = object;
  open.triangles.pop_back();
  EXPECT_THROW(characterize_acoustics(open, o, no_velocity), InputError);
}

// The band on the chain's kind of data, over 20 seeds (each its own scan
// error of the believed mesh, 0.1 mm per axis, its own turn errors and
// noise): how often the true errors fall below the stated median and 90 %
// quantile. 2 kHz, the example's hardest frequency; the combined layer; a
// hole at a lower edge (44 of 980 points, the chain's 3.5 % is 34 of 980);
// turn errors of 0.05 deg stated and drawn. Binomial(20, 0.9): P(X <= 14) =
// 1.1 %; Binomial(20, 0.5): P(X <= 4 or X >= 16) = 1.2 %.
// Measured (holography.hpp's posterior band, the hole's prior calibrated by
// leaving 16 patches out): far 20 / 5 of 20 below p90 / median, near 20 /
// 13, velocity 3 / 0. Without the hole's calibration: far 7 / 0, near 8 / 0;
// the former plug-in band was below the errors at every frequency of the
// shipped example. With 8 patches the counts moved with the random stream
// (near 10 or 4 below the median): the calibration rests on one data set's
// patches. The pressure's band holds (its p90 on the wide side). The
// velocity's error is mostly the stencil's own (0.105 with noise-free data,
// the same every seed): its estimate (holography.hpp, 0.116-0.118 here)
// joins the draws in quadrature. Before it: 3 / 0 of 20 below p90 /
// median (errors 0.13 against a 0.07 median). With it: 20 / 20, the band's
// median 1.16 times the errors' (0.129-0.144 against 0.146-0.169); with
// the draws' tail exponent integrated down to white (holography.hpp; the
// scanned cabinet's near-field band was 10 % short without it) 1.26, and
// far 20 / 6, near 20 / 13: on the safe side, and with errors this alike
// across seeds the median count swings from 0 to 20 on a few per cent, so
// the velocity is asserted by its p90's coverage and the ratio of the
// medians.
TEST(CharacterizeAcoustics, BandHoldsAsOftenAsItSaysOverTwentySeeds) {
  const TriMesh object = testutil::rounded_box(kCenter);
  const AcousticTruth truth{testutil::rounded_box_sources(kCenter)};
  auto o = options(ProbeKind::Pressure);
  o.frequencies_hz = {2000};
  o.compare = false;
  o.sigma_turn_rad = 0.05 * M_PI / 180;
  o.turn_axis_point_m = kCenter - Vec3(0, 0, 0.075);
  o.turn_axis = Vec3::UnitZ();
  int far90 = 0, near90 = 0, v90 = 0, far50 = 0, near50 = 0, unmeasured = 0;
  std::vector<double> v_error, v_median;
  const int seeds = 20;
  for (int seed = 0; seed < seeds; ++seed) {
    o.seed = 100 + seed;
    const TriMesh believed = testutil::perturbed(object, 0.0001, 700 + seed);
    const auto r = characterize_acoustics(
        believed, o,
        testutil::turntable_like_measure(truth.sources, o, kCenter + Vec3(0.1, 0.0, -0.12), 0.07, unmeasured), &truth);
    const auto& f = r.frequencies.front();
    const auto& e = f.holography_error;
    far90 += e.far <= f.far_band.pressure_rel_p90;
    far50 += e.far <= f.far_band.pressure_rel_median;
    near90 += e.near <= f.near_band.pressure_rel_p90;
    near50 += e.near <= f.near_band.pressure_rel_median;
    v90 += e.velocity <= f.far_band.velocity_rel_p90;
    v_error.push_back(e.velocity);
    v_median.push_back(f.far_band.velocity_rel_median);
    if (seed < 4)
      std::printf(
          "seed %d (%d of %zu unmeasured): far %.2e (band %.2e / %.2e) near %.2e (%.2e / %.2e) velocity "
          "%.3f (%.3f / %.3f, stencil %.3f), alpha %.1f, hole calibration %.2f\n",
          seed, unmeasured, r.planned_points.size(), e.far, f.far_band.pressure_rel_median, f.far_band.pressure_rel_p90,
          e.near, f.near_band.pressure_rel_median, f.near_band.pressure_rel_p90, e.velocity,
          f.far_band.velocity_rel_median, f.far_band.velocity_rel_p90, f.far_band.velocity_stencil_rel,
          f.far_band.prior_alpha, f.far_band.prior_calibration);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  const double v_ratio = median(v_median) / median(v_error);
  std::printf(
      "within p90 / median over %d seeds: far %d / %d, near %d / %d; velocity %d within p90, band median / error "
      "median %.2f\n",
      seeds, far90, far50, near90, near50, v90, v_ratio);
  EXPECT_GE(far90, 15);
  EXPECT_LE(far50, 15);
  EXPECT_GE(far50, 3);  // on the low side (5 observed)
  EXPECT_GE(near90, 15);
  EXPECT_GE(near50, 5);
  EXPECT_LE(near50, 15);
  EXPECT_GE(v90, 15);  // 20 observed; 3 without the stencil's term
  EXPECT_GT(v_ratio, 0.8);
  EXPECT_LT(v_ratio,
            1.3);  // 1.26 observed (1.16 with the head's exponent in the tail, 0.52 without the stencil's term)
}

// The PU probe with the chain's hole: the Kirchhoff-Helmholtz integral with
// the hole left out (no inverse problem: the aperture is truncated) and with
// the hole filled by the holography's pressure and velocity, against the
// truth and the holography on the same data.
TEST(CharacterizeAcoustics, PuProbeWithAHoleKirchhoffLeftOutAndFilled) {
  const TriMesh object = testutil::rounded_box(kCenter);
  const AcousticTruth truth{testutil::rounded_box_sources(kCenter)};
  auto o = options(ProbeKind::Pu);
  o.frequencies_hz = {1000, 2000};
  o.compare = false;
  o.uncertainty_draws = 0;
  o.turn_axis_point_m = kCenter - Vec3(0, 0, 0.075);
  int unmeasured = 0;
  const auto r = characterize_acoustics(
      testutil::perturbed(object, 0.0001, 9), o,
      testutil::turntable_like_measure(truth.sources, o, kCenter + Vec3(0.1, 0.0, -0.12), 0.07, unmeasured), &truth);
  EXPECT_EQ(r.unmeasured.size(), size_t(unmeasured));
  EXPECT_NE(r.kirchhoff_note.find("holography"), std::string::npos) << r.kirchhoff_note;
  for (const auto& f : r.frequencies) {
    std::printf("%4.0f Hz, %d of %zu unmeasured: holography far %.2e | Kirchhoff filled %.2e, hole left out %.2e\n",
                f.frequency_hz, unmeasured, r.planned_points.size(), f.holography_error.far, f.kirchhoff_error.far,
                f.kirchhoff_holed_error_far);
    EXPECT_LT(f.kirchhoff_error.far, 3e-2) << f.frequency_hz;
    EXPECT_LT(f.kirchhoff_vs_holography_far, 3e-2) << f.frequency_hz;
    EXPECT_LT(f.kirchhoff_error.far, f.kirchhoff_holed_error_far) << f.frequency_hz;
  }
  const auto j = characterize_acoustics_summary(r);
  EXPECT_TRUE(j["frequencies"][0]["errors"].contains("kirchhoff_holed"));
}
