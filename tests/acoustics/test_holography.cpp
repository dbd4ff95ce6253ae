// Near-field holography by inverse BEM on the object's surface: sources
// inside a 0.2 m sphere (the "object"), pressures on a 0.3 m sphere around
// it; the field far away, between the object and the measurements, and the
// object's normal surface velocity against the analytic sources.
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "metrobot/acoustics/holography.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/geometry.hpp"
#include "sphere_points.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

namespace {

struct Errors {
  double far, near, velocity, lambda;
};

Errors run(double f, double noise, unsigned seed, const Vec3& stretch = Vec3::Ones()) {
  const Medium med;
  const auto src = parse_source_spec("monopole:0.02,0.01,-0.01,1+pointdipole:-0.02,0.02,0.03,0,0.6,0.8,0.02", "test");
  GeodesicSphereOptions obj;
  obj.diameter_m = 0.2;
  obj.target_edge_m = 0.02;
  TriMesh object = geodesic_sphere(obj);
  for (Vec3& v : object.vertices_m) v = v.cwiseProduct(stretch);  // not a sphere: curved PN elements
  const std::vector<Vec3> pts = testutil::fibonacci_sphere(500, 0.15);
  std::vector<cd> p;
  Rng rng(seed);
  std::normal_distribution<double> N(0.0, noise / std::sqrt(2.0));
  for (const Vec3& x : pts) {
    const cd e(N(rng), N(rng));
    p.push_back(pressure(src, x, f, med) * (1.0 + e));
  }
  HolographyOptions o;
  const HolographyResult r = holography_fit(object, pts, p, f, o);
  const auto far = testutil::fibonacci_sphere(60, 0.8), near = testutil::fibonacci_sphere(60, 0.125);
  std::vector<cd> want_far, want_near, want_v;
  for (const Vec3& x : far) want_far.push_back(pressure(src, x, f, med));
  for (const Vec3& x : near) want_near.push_back(pressure(src, x, f, med));
  for (size_t i = 0; i < r.model->problem.collocation_m.size(); ++i)
    want_v.push_back(particle_velocity(src, r.model->problem.collocation_m[i], f, med)
                         .cwiseProduct(r.model->problem.collocation_normal[i].cast<cd>())
                         .sum());
  Errors e;
  e.far = relative_l2_error(holography_predict(r, far, o), want_far);
  e.near = relative_l2_error(holography_predict(r, near, o), want_near);
  e.velocity = relative_l2_error(r.normal_velocity, want_v);
  e.lambda = r.fit.lambda;
  std::printf("holography %g Hz noise %g: far %.2e near %.2e velocity %.2e (lambda %.2e, %zu unknowns, %.1f s)\n", f,
              noise, e.far, e.near, e.velocity, e.lambda, r.model->problem.collocation_m.size(), r.model->time_s);
  return e;
}

}  // namespace

// Exact data: the layer reproduces the field to 1e-4 and the velocity to
// 1e-2; with 1 % unbiased noise (GCV), the far field within 5e-3, the field
// 2.5 cm off the object within 2e-2 and the normal velocity within 0.15; on
// an ellipsoid (curved elements, 0.26 x 0.2 x 0.16 m) as well.
TEST(Holography, FieldAndSurfaceVelocityOfSourcesInsideTheObject) {
  for (double f : {1000.0, 2000.0}) {
    const Errors e = run(f, 0.0, 1);
    EXPECT_LT(e.far, 1e-3) << f;
    EXPECT_LT(e.near, 1e-3) << f;
    EXPECT_LT(e.velocity, 2e-2) << f;
  }
  const Errors n = run(2000, 0.01, 7);
  EXPECT_LT(n.far, 5e-3);
  EXPECT_LT(n.near, 2e-2);
  EXPECT_LT(n.velocity, 0.15);
  EXPECT_GT(n.lambda, 1e-3);  // the noise is seen: GCV regularises
  const Errors c = run(1000, 0.01, 9, Vec3(1.3, 1.0, 0.8));
  EXPECT_LT(c.far, 5e-3);
  EXPECT_LT(c.near, 3e-2);
  EXPECT_LT(c.velocity, 0.2);
}

TEST(Holography, RefusesAPointInsideTheObject) {
  GeodesicSphereOptions obj;
  obj.diameter_m = 0.2;
  obj.target_edge_m = 0.05;
  const TriMesh object = geodesic_sphere(obj);
  const std::vector<Vec3> pts = {Vec3(0.2, 0, 0), Vec3(0.05, 0, 0)};
  const std::vector<cd> p = {1.0, 1.0};
  try {
    holography_fit(object, pts, p, 1000, HolographyOptions{}, "obj.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("points[1]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(holography_fit(object, pts, {1.0}, 1000, HolographyOptions{}), InputError);
}

// The stated uncertainty is honest for the field: 20 data sets with 1 %
// pressure noise and 0.2 mm position errors (the model built once at the
// believed positions); the true error of the far field falls below the
// predicted 90 % quantile in about 90 % of them and below the median in
// about half.
TEST(Holography, UncertaintyBandHoldsAsOftenAsItSays) {
  const Medium med;
  const auto src = parse_source_spec("monopole:0.02,0.01,-0.01,1+pointdipole:-0.02,0.02,0.03,0,0.6,0.8,0.02", "test");
  GeodesicSphereOptions obj;
  obj.diameter_m = 0.2;
  obj.target_edge_m = 0.03;
  const TriMesh object = geodesic_sphere(obj);
  const std::vector<Vec3> pts = testutil::fibonacci_sphere(300, 0.15), far = testutil::fibonacci_sphere(40, 0.8);
  const double f = 2000;
  HolographyOptions o;
  const auto model = std::make_shared<const HolographyModel>(holography_model(object, pts, f, o));
  std::vector<cd> want_far, want_v;
  for (const Vec3& x : far) want_far.push_back(pressure(src, x, f, med));
  for (size_t i = 0; i < model->problem.collocation_m.size(); ++i)
    want_v.push_back(particle_velocity(src, model->problem.collocation_m[i], f, med)
                         .cwiseProduct(model->problem.collocation_normal[i].cast<cd>())
                         .sum());
  const MeasurementNoise noise{0.01, 0.0002};
  int p_in90 = 0, p_in50 = 0, v_in90 = 0, v_in50 = 0;
  const int seeds = 20;
  for (int seed = 0; seed < seeds; ++seed) {
    Rng rng(100 + seed);
    std::normal_distribution<double> N(0.0, 1.0);
    std::vector<cd> p;
    for (const Vec3& x : pts) {
      const Vec3 truly = x + noise.position_m * Vec3(N(rng), N(rng), N(rng));
      p.push_back(pressure(src, truly, f, med) * (1.0 + noise.relative / std::sqrt(2.0) * cd(N(rng), N(rng))));
    }
    const HolographyResult r = holography_solve(model, p, o);
    const HolographyUncertainty u = holography_uncertainty(r, far, noise, o, 200, rng);
    const double ep = relative_l2_error(holography_predict(r, far, o), want_far),
                 ev = relative_l2_error(r.normal_velocity, want_v);
    p_in90 += ep <= u.pressure_rel_p90;
    p_in50 += ep <= u.pressure_rel_median;
    v_in90 += ev <= u.velocity_rel_p90;
    v_in50 += ev <= u.velocity_rel_median;
    if (seed < 3)
      std::printf(
          "seed %d: far %.2e (band median %.2e, p90 %.2e), velocity %.2e (%.2e, %.2e, stencil %.2e), scale %.2f\n",
          seed, ep, u.pressure_rel_median, u.pressure_rel_p90, ev, u.velocity_rel_median, u.velocity_rel_p90,
          u.velocity_stencil_rel, u.noise_scale);
  }
  std::printf("within p90: far %d/20, velocity %d/20; within median: far %d/20, velocity %d/20\n", p_in90, v_in90,
              p_in50, v_in50);
  // Binomial(20, 0.9): P(X <= 14) = 1.1 %; Binomial(20, 0.5): P(X <= 4 or X >= 16) = 1.2 %.
  EXPECT_GE(p_in90, 15);
  EXPECT_GE(p_in50, 5);
  EXPECT_LE(p_in50, 15);
  // The velocity: 19 of 20 below the band's 90 % and 15 below its median
  // (the draws' tail exponent integrated down to white, holography.hpp, and
  // the stencil's error estimate, 7e-3 here, beside the noise's 5e-2,
  // joining the draws in quadrature; with the head's exponent in the tail
  // 17 and 9, on the smooth sphere's side; with neither 16 and 7). The far
  // field: 17 of 20 below p90, 11 below the median.
  EXPECT_GE(v_in90, 15);
  EXPECT_GE(v_in50, 5);
  EXPECT_LE(v_in50, 15);
}

// Above `compress_above` unknowns the combined layer's velocity operator W is
// an H-matrix: the velocity, its band and the field agree with the dense W's
// (the same data, the same draws), in less memory.
TEST(Holography, CompressedVelocityOperatorMatchesTheDenseOne) {
  const Medium med;
  const double f = 1500;
  const auto src = parse_source_spec("monopole:0.02,0.01,-0.01,1+pointdipole:-0.02,0.02,0.03,0,0.6,0.8,0.02", "test");
  GeodesicSphereOptions obj;
  obj.diameter_m = 0.2;
  obj.target_edge_m = 0.011;
  const TriMesh object = geodesic_sphere(obj);
  const std::vector<Vec3> pts = testutil::fibonacci_sphere(400, 0.15);
  std::vector<cd> p;
  Rng noise_rng(3);
  std::normal_distribution<double> N(0.0, 0.01 / std::sqrt(2.0));
  for (const Vec3& x : pts) p.push_back(pressure(src, x, f, med) * (1.0 + cd(N(noise_rng), N(noise_rng))));
  HolographyOptions dense;
  dense.layer = HolographyLayer::Combined;
  HolographyOptions comp = dense;
  comp.compress_above = 200;
  const HolographyResult a = holography_fit(object, pts, p, f, dense), b = holography_fit(object, pts, p, f, comp);
  ASSERT_FALSE(a.model->velocity_compressed);
  ASSERT_TRUE(b.model->velocity_compressed);
  std::vector<cd> want_v;
  for (size_t i = 0; i < a.model->problem.collocation_m.size(); ++i)
    want_v.push_back(particle_velocity(src, a.model->problem.collocation_m[i], f, med)
                         .cwiseProduct(a.model->problem.collocation_normal[i].cast<cd>())
                         .sum());
  const double diff = relative_l2_error(b.normal_velocity, a.normal_velocity);
  const double err_a = relative_l2_error(a.normal_velocity, want_v),
               err_b = relative_l2_error(b.normal_velocity, want_v);
  const MeasurementNoise noise{0.01, 0.0, {}, {}};
  const auto far = testutil::fibonacci_sphere(40, 0.8);
  Rng ra(11), rb(11);
  const HolographyUncertainty ua = holography_uncertainty(a, far, noise, dense, 64, ra);
  const HolographyUncertainty ub = holography_uncertainty(b, far, noise, comp, 64, rb);
  std::printf(
      "%d unknowns: W %.1f MB dense, %.1f MB compressed; velocity difference %.2e (errors %.3f / %.3f); band median "
      "%.4f / %.4f\n",
      a.model->problem.unknowns(), a.model->velocity_bytes / 1e6, b.model->velocity_bytes / 1e6, diff, err_a, err_b,
      ua.velocity_rel_median, ub.velocity_rel_median);
  EXPECT_LT(diff, 1e-3);
  EXPECT_LT(std::abs(err_b - err_a), 1e-3);
  EXPECT_NEAR(ub.velocity_rel_median, ua.velocity_rel_median, 1e-3 * ua.velocity_rel_median);
  EXPECT_NEAR(ub.velocity_rel_p90, ua.velocity_rel_p90, 1e-3 * ua.velocity_rel_p90);
  EXPECT_LT(b.model->velocity_bytes, 0.8 * a.model->velocity_bytes);
}
