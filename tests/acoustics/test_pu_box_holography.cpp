// Holography on a closed, non-spherical object (the rounded box of
// characterize_acoustics_object.hpp) with the measurement surface the
// characterisation uses (5 cm offset, 3 cm elements): the stated
// uncertainty band against the true errors over 20 noise draws.
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "characterize_acoustics_object.hpp"
#include "metrobot/acoustics/holography.hpp"
#include "metrobot/acoustics/offset_mesh.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "sphere_points.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

// 20 data sets with 1 % pressure noise and 0.2 mm position errors, the model
// built once at the commanded positions; the far field (0.8 m), the near
// field (2.5 cm off the object) and the normal surface velocity. One
// frequency (1 kHz) to keep the test's time to about two minutes. The far
// field's true error falls below the stated 90 % quantile in 14 to 20 of
// the 20 (Binomial(20, 0.9): P(X <= 13) = 2.4 %; 17 observed). The near
// field's band is about right (15 of 20 observed, errors 6e-3 against p90
// 6.1-6.9e-3). This test runs the single layer (HolographyOptions'
// default), whose velocity reads the piecewise density itself through the
// jump sigma / 2: its error (0.09) is the P0 density's own at the box's
// edges, in the modes the solve damps, which the stencil's check does not
// see (0.003 estimated). With the head's smoothness carried into those
// modes the band was optimistic (2 of 20 below p90, p90 0.07-0.09); with
// the tail's exponent integrated down to white (holography.hpp) 20 of 20
// below p90 (0.15-0.18) and 10 below the median (0.08-0.10).
TEST(PuBoxHolography, UncertaintyBandHoldsOnABox) {
  const Medium med;
  const TriMesh object = testutil::rounded_box(Vec3::Zero());
  const auto src = testutil::rounded_box_sources(Vec3::Zero());
  OffsetMeshOptions so;
  so.distance_m = 0.05;
  so.target_edge_m = 0.03;
  std::vector<Vec3> pts;
  for (const auto& m : measurement_points(offset_mesh(object, so).mesh, ElementKind::P0)) pts.push_back(m.position_m);
  so.distance_m = 0.025;
  const std::vector<Vec3> near = offset_mesh(object, so).mesh.vertices_m, far = testutil::fibonacci_sphere(40, 0.8);
  const double f = 1000;
  HolographyOptions o;
  const auto model = std::make_shared<const HolographyModel>(holography_model(object, pts, f, o));
  std::vector<cd> want_far, want_near, want_v;
  for (const Vec3& x : far) want_far.push_back(pressure(src, x, f, med));
  for (const Vec3& x : near) want_near.push_back(pressure(src, x, f, med));
  const BemProblem& P = model->problem;
  for (size_t i = 0; i < P.collocation_m.size(); ++i)
    want_v.push_back(P.collocation_normal[i].cast<cd>().dot(particle_velocity(src, P.collocation_m[i], f, med)));
  const MeasurementNoise noise{0.01, 0.0002};
  int far90 = 0, near90 = 0, v90 = 0, v50 = 0;
  const int seeds = 20;
  for (int seed = 0; seed < seeds; ++seed) {
    Rng rng(500 + seed);
    std::normal_distribution<double> N(0.0, 1.0);
    std::vector<cd> p;
    for (const Vec3& x : pts) {
      const Vec3 truly = x + noise.position_m * Vec3(N(rng), N(rng), N(rng));
      p.push_back(pressure(src, truly, f, med) * (1.0 + noise.relative / std::sqrt(2.0) * cd(N(rng), N(rng))));
    }
    const HolographyResult r = holography_solve(model, p, o);
    const auto bands = holography_uncertainty_sets(r, {far, near}, noise, o, 200, rng);
    const double ef = relative_l2_error(holography_predict(r, far, o), want_far),
                 en = relative_l2_error(holography_predict(r, near, o), want_near),
                 ev = relative_l2_error(r.normal_velocity, want_v);
    far90 += ef <= bands[0].pressure_rel_p90;
    near90 += en <= bands[1].pressure_rel_p90;
    v90 += ev <= bands[0].velocity_rel_p90;
    v50 += ev <= bands[0].velocity_rel_median;
    if (seed < 4)
      std::printf(
          "box seed %d: far %.2e (p90 %.2e) near %.2e (p90 %.2e) velocity %.3f (p90 %.3f, median %.3f, stencil "
          "%.3f)\n",
          seed, ef, bands[0].pressure_rel_p90, en, bands[1].pressure_rel_p90, ev, bands[0].velocity_rel_p90,
          bands[0].velocity_rel_median, bands[0].velocity_stencil_rel);
  }
  std::printf("box, within p90 over %d seeds: far %d, near %d, velocity %d (%d within the median)\n", seeds, far90,
              near90, v90, v50);
  EXPECT_GE(far90, 14);
  EXPECT_GE(near90, 9);
  // Binomial(20, 0.9): P(X <= 14) = 1.1 %; Binomial(20, 0.5): P(X <= 4 or X >= 16) = 1.2 %.
  EXPECT_GE(v90, 15);
  EXPECT_GE(v50, 5);
  EXPECT_LE(v50, 15);
}
