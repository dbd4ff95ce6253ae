// Spherical-wave expansion and equivalent sources against analytic fields
// (sources.hpp is the independent truth).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/microphone.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/error.hpp"
#include "sphere_points.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

namespace {
std::vector<Vec3> sphere_points(double h, ElementKind kind = ElementKind::P1) {
  GeodesicSphereOptions o;
  o.diameter_m = 0.5;
  o.target_edge_m = h;
  std::vector<Vec3> out;
  for (const auto& p : measurement_points(geodesic_sphere(o), kind)) out.push_back(p.position_m);
  return out;
}

// 100 points on a circle of radius 0.5 m, tilted so it is not a symmetry plane of the mesh.
std::vector<Vec3> circle(double radius = 0.5, int n = 100) {
  const Mat3 R = (Eigen::AngleAxisd(0.3, Vec3(1, 0.2, 0).normalized())).toRotationMatrix();
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    out.push_back(R * Vec3(radius * std::cos(t), radius * std::sin(t), 0));
  }
  return out;
}

std::vector<cd> field(const std::vector<Source>& src, const std::vector<Vec3>& x, double f) {
  std::vector<cd> p;
  for (const auto& xi : x) p.push_back(pressure(src, xi, f, Medium{}));
  return p;
}

std::vector<cd> noisy(const std::vector<cd>& p, double sigma, unsigned long seed) {
  MicrophoneOptions mic;
  mic.sigma_measure = sigma;
  Rng rng(seed);
  std::vector<cd> out;
  for (const cd& v : p) out.push_back(add_measurement_noise(v, mic, rng));
  return out;
}

double error_of(const std::vector<Source>& src, const std::vector<Vec3>& meas, const std::vector<cd>& p, double f,
                const ReconstructionOptions& o, FieldModel* model_out = nullptr) {
  const auto targets = circle();
  const FieldModel m = reconstruct(meas, p, f, o);
  if (model_out) *model_out = m;
  return relative_l2_error(predict(m, targets), field(src, targets, f));
}
}  // namespace

TEST(SphericalWaves, ConventionHankelAndHarmonics) {
  for (double x : {0.1, 1.0, 7.3}) {
    const cd h0 = sph_hankel2(0, x);
    EXPECT_LT(std::abs(h0 - cd(0, 1) * std::exp(cd(0, -x)) / x), 1e-14 * std::abs(h0));
    // h_1^(2)(x) = -(x - i) e^{-ix} / x^2 ... i.e. (i/x^2 - 1/x) * (-1) * ... checked via the recurrence:
    // h_1 = -d h_0 / dx.
    const double d = 1e-6;
    const cd dh0 = (sph_hankel2(0, x + d) - sph_hankel2(0, x - d)) / (2 * d);
    EXPECT_LT(std::abs(sph_hankel2(1, x) + dh0), 1e-7 * std::abs(dh0));
  }
  const double th = 0.7, ph = -1.1;
  EXPECT_NEAR(std::abs(spherical_harmonic(0, 0, th, ph) - 1 / std::sqrt(4 * M_PI)), 0, 1e-15);
  const cd y11 = -std::sqrt(3 / (8 * M_PI)) * std::sin(th) * std::exp(cd(0, ph));
  EXPECT_LT(std::abs(spherical_harmonic(1, 1, th, ph) - y11), 1e-14);
  EXPECT_LT(std::abs(spherical_harmonic(1, -1, th, ph) + std::conj(y11)), 1e-14);  // Y_n^-m = (-1)^m conj(Y_n^m)
  const cd y20 = std::sqrt(5 / (16 * M_PI)) * (3 * std::cos(th) * std::cos(th) - 1);
  EXPECT_LT(std::abs(spherical_harmonic(2, 0, th, ph) - y20), 1e-14);
}

TEST(SphericalWaves, MonopoleAtCentreIsTheN0Term) {
  const auto meas = sphere_points(0.1);
  const double f = 1000, k = Medium{}.wavenumber(f);
  const std::vector<Source> src = {Source{}};  // unit monopole at the origin
  ReconstructionOptions o;
  o.order = 5;
  o.regularisation.kind = RegularisationKind::None;
  FieldModel m;
  const auto p = field(src, meas, f);
  m = reconstruct(meas, p, f, o);
  ASSERT_EQ(m.coefficients.size(), 36);
  const cd c00 = cd(0, -1) * k / std::sqrt(4 * M_PI);
  EXPECT_LT(std::abs(m.coefficients(0) - c00), 1e-10 * std::abs(c00));
  for (int i = 1; i < m.coefficients.size(); ++i) EXPECT_LT(std::abs(m.coefficients(i)), 1e-10 * std::abs(c00)) << i;
  // New points, inside and outside the measurement sphere.
  std::vector<Vec3> pts = circle(0.5);
  for (const auto& q : circle(0.13)) pts.push_back(q + Vec3(0, 0, 0.05));
  const double e = relative_l2_error(predict(m, pts), field(src, pts, f));
  std::printf("monopole at centre, N = 5: c00 error %.2e, prediction error %.2e\n",
              std::abs(m.coefficients(0) - c00) / std::abs(c00), e);
  EXPECT_LT(e, 1e-10);
  // GCV on noise-free data keeps that accuracy.
  o.regularisation.kind = RegularisationKind::Gcv;
  EXPECT_LT(relative_l2_error(predict(reconstruct(meas, p, f, o), pts), field(src, pts, f)), 1e-8);
}

TEST(Reconstruction, NoiseFreeOffCentreSourcesBothMethods) {
  const auto meas = sphere_points(0.05);  // P1, 362 points
  ASSERT_EQ(meas.size(), 362u);
  Source mono;
  mono.position_m = Vec3(0.05, 0.03, -0.04);
  Source dip;
  dip.kind = SourceKind::PointDipole;
  dip.position_m = Vec3(0.03, -0.02, 0.04);
  dip.axis = Vec3(1, 1, 0.5).normalized();
  dip.amplitude = 0.05;
  for (const auto& src : {std::vector<Source>{mono}, std::vector<Source>{dip}})
    for (double f : {500.0, 1000.0})
      for (auto method : {ReconstructionMethod::Expansion, ReconstructionMethod::EquivalentSources}) {
        ReconstructionOptions o;
        o.method = method;
        FieldModel m;
        const double e = error_of(src, meas, field(src, meas, f), f, o, &m);
        std::printf("%-18s %-12s %6.0f Hz: order %2d, unknowns %3ld, lambda %.1e, dof %.1f, cond %.1e, error %.2e\n",
                    to_string(method), src[0].kind == SourceKind::Monopole ? "monopole" : "point dipole", f,
                    method == ReconstructionMethod::Expansion ? m.order : -1, static_cast<long>(m.coefficients.size()),
                    m.solve.lambda, m.solve.dof, m.solve.condition, e);
        EXPECT_LT(e, 1e-3);
      }
}

TEST(Reconstruction, NoiseMorePointsAndGcvChoice) {
  Source mono;
  mono.position_m = Vec3(0.04, 0.0, -0.03);
  Source dip;
  dip.kind = SourceKind::PointDipole;
  dip.position_m = Vec3(-0.02, 0.03, 0.02);
  dip.axis = Vec3(0, 0.6, 0.8);
  dip.amplitude = 0.03;
  const std::vector<Source> src = {mono, dip};
  const double f = 1000;
  for (auto method : {ReconstructionMethod::Expansion, ReconstructionMethod::EquivalentSources}) {
    double err_h[2];
    int hi = 0;
    for (double h : {0.1, 0.05}) {
      const auto meas = sphere_points(h);
      const auto p = noisy(field(src, meas, f), 0.05, 7);
      ReconstructionOptions o;
      o.method = method;
      if (method == ReconstructionMethod::Expansion) o.order = 9;  // 100 unknowns: noise-sensitive on 92 points
      // Sources deeper than the default 0.6 make the equivalent-source system ill-posed enough
      // for regularisation to matter (at 0.6 and 362 points lambda = 0 is within 3 % of GCV).
      if (method == ReconstructionMethod::EquivalentSources) o.retraction = 0.45;
      FieldModel m;
      const double e_gcv = error_of(src, meas, p, f, o, &m);
      o.regularisation = {RegularisationKind::None, 0};
      const double e_none = error_of(src, meas, p, f, o);
      o.regularisation = {RegularisationKind::Fixed, 100 * m.solve.lambda};
      const double e_big = error_of(src, meas, p, f, o);
      o.regularisation = {RegularisationKind::LCurve, 0};
      FieldModel ml;
      const double e_l = error_of(src, meas, p, f, o, &ml);
      std::printf(
          "%-18s h %.2f (%3zu pts), 5%% noise: GCV lambda %.2e (G %.2e, dof %.1f) error %.3e; lambda=0 %.3e; "
          "100x lambda %.3e; L-curve lambda %.2e error %.3e\n",
          to_string(method), h, meas.size(), m.solve.lambda, m.solve.gcv, m.solve.dof, e_gcv, e_none, e_big,
          ml.solve.lambda, e_l);
      if (method == ReconstructionMethod::EquivalentSources) {
        EXPECT_LT(e_gcv, 0.95 * e_none);
      } else {
        // Column-scaled spherical waves on a full sphere are nearly orthogonal (condition ~1.2):
        // the fit is well posed, GCV must not do worse than no regularisation.
        EXPECT_LT(e_gcv, 1.01 * e_none);
      }
      EXPECT_LT(e_gcv, e_big);
      EXPECT_LT(e_gcv, 0.05);
      EXPECT_LT(e_l, 0.1);
      err_h[hi++] = e_gcv;
    }
    EXPECT_LT(err_h[1], err_h[0]) << to_string(method);
  }
}

TEST(Reconstruction, OptionsAndParsing) {
  EXPECT_EQ(parse_regularisation("GCV").kind, RegularisationKind::Gcv);
  EXPECT_EQ(parse_regularisation("lcurve").kind, RegularisationKind::LCurve);
  EXPECT_EQ(parse_regularisation("none").kind, RegularisationKind::None);
  const auto r = parse_regularisation("fixed:1e-4");
  EXPECT_EQ(r.kind, RegularisationKind::Fixed);
  EXPECT_DOUBLE_EQ(r.lambda, 1e-4);
  EXPECT_THROW(parse_regularisation("fixed:-1"), InputError);
  EXPECT_THROW(parse_regularisation("tsvd"), InputError);
  EXPECT_EQ(reconstruction_method_from_string("equivalent-sources"), ReconstructionMethod::EquivalentSources);
  EXPECT_THROW(reconstruction_method_from_string("bem"), InputError);
  ReconstructionOptions o;
  o.method =
      reconstruction_method_from_string("bem-cl");  // valid options; the BEM itself is bem_solve() (test_bem.cpp)
  EXPECT_NO_THROW(o.validate());
  EXPECT_EQ(reconstruction_method_from_string("bem-sl"), ReconstructionMethod::BemSingle);
  o.method = ReconstructionMethod::EquivalentSources;
  o.retraction = 1.2;
  EXPECT_THROW(o.validate(), InputError);
}

namespace {
// n nearly uniform directions (Fibonacci lattice) on a sphere of radius r.
// Several monopoles and point dipoles filling a region of 0.15 m (every source
// within 0.075 m of the origin, the extremes near the boundary), like a
// loudspeaker or a small machine measured in a directivity lab.
std::vector<Source> region_sources() {
  std::vector<Source> s;
  auto mono = [&](Vec3 p, cd a) {
    Source m;
    m.position_m = p;
    m.amplitude = a;
    s.push_back(m);
  };
  auto dip = [&](Vec3 p, Vec3 n, cd a) {
    Source d;
    d.kind = SourceKind::PointDipole;
    d.position_m = p;
    d.axis = n.normalized();
    d.amplitude = a;
    s.push_back(d);
  };
  mono(Vec3(0.07, 0.0, 0.01), 1.0);
  mono(Vec3(-0.05, 0.04, -0.03), cd(0.3, 0.8));
  mono(Vec3(0.0, -0.06, 0.04), cd(-0.6, 0.2));
  dip(Vec3(0.02, 0.03, -0.065), Vec3(1, 0.2, 0.4), cd(0.01, -0.004));
  dip(Vec3(-0.06, -0.03, 0.02), Vec3(0, 1, -1), cd(0.008, 0.006));
  return s;
}
}  // namespace

// Issue 10.6: 639 directions on a 1.4 m sphere around a 0.15 m source region
// (a public measured-directivity set) at 2 and 4 kHz. The old default order
// came from the measurement radius (order 54 at 2 kHz: 3,136 unknowns for
// 639 data, GCV at the top of its range, ~100 % error, reported as fine).
TEST(Reconstruction, SourceRegionOrderOnALargeMeasurementSphere) {
  const auto meas = testutil::fibonacci_sphere(639, 1.4);
  const auto src = region_sources();
  std::vector<Vec3> targets;  // outside the source region: 0.3 m and 0.8 m spheres
  for (const auto& p : testutil::fibonacci_sphere(60, 0.3)) targets.push_back(p);
  for (const auto& p : testutil::fibonacci_sphere(60, 0.8)) targets.push_back(p);
  std::vector<Vec3> far;  // between the measurement directions, on a 1.6 m sphere
  const Mat3 R = Eigen::AngleAxisd(0.37, Vec3(0.3, 1, 0.2).normalized()).toRotationMatrix();
  for (const auto& p : testutil::fibonacci_sphere(80, 1.6)) far.push_back(R * p);
  for (double f : {2000.0, 4000.0}) {
    const auto p = noisy(field(src, meas, f), 0.02, 11);
    const auto ref = field(src, targets, f);
    for (auto method : {ReconstructionMethod::Expansion, ReconstructionMethod::EquivalentSources}) {
      ReconstructionOptions o;
      o.method = method;
      const FieldModel m = reconstruct(meas, p, f, o);
      const double e = relative_l2_error(predict(m, targets), ref);
      std::printf(
          "%-18s %5.0f Hz default: order %2d, r_src %.3f m (estimated), unknowns %3ld, lambda %.1e, residual "
          "%.3f, reliable %d, error %.3e\n",
          to_string(method), f, m.order, m.source_radius_m, static_cast<long>(m.coefficients.size()), m.solve.lambda,
          m.solve.residual_rel, m.reliable, e);
      EXPECT_LT(e, 0.05) << to_string(method) << " " << f;
      EXPECT_LT(relative_l2_error(predict(m, far), field(src, far, f)), 0.05) << to_string(method) << " " << f;
      EXPECT_TRUE(m.reliable) << (m.reliability_issues.empty() ? "" : m.reliability_issues[0]);
      EXPECT_TRUE(m.source_radius_estimated);
      // The estimate brackets the region (0.075 m) without running off to the measurement radius.
      EXPECT_GT(m.source_radius_m, 0.03);
      EXPECT_LT(m.source_radius_m, 0.3);
      EXPECT_TRUE(invalid_targets(m, targets).empty());
      // The old default: r_src = the measurement radius (once: 3,136 unknowns are slow to fit).
      if (f != 2000.0) continue;
      o.source_radius_m = 1.4;
      if (method == ReconstructionMethod::EquivalentSources) o.retraction = 0.6;
      const FieldModel old = reconstruct(meas, p, f, o);
      const double e_old = relative_l2_error(predict(old, targets), ref);
      const double e_far = relative_l2_error(predict(old, far), field(src, far, f));
      std::printf(
          "%-18s %5.0f Hz old default: unknowns %4ld, lambda %.1e, dof %.0f, residual %.3f, reliable %d, "
          "%zu of %zu targets flagged, error %.3e (beyond the measurement sphere %.3e)\n",
          to_string(method), f, static_cast<long>(old.coefficients.size()), old.solve.lambda, old.solve.dof,
          old.solve.residual_rel, old.reliable, invalid_targets(old, targets).size(), targets.size(), e_old, e_far);
      EXPECT_GT(e_old, 0.5);
      // And now the tool says so: the expansion fit itself, equivalent sources
      // by the targets inside their 0.84 m surface.
      if (method == ReconstructionMethod::Expansion) {
        EXPECT_GT(e_far, 0.5);
        EXPECT_FALSE(old.reliable);
      }
      EXPECT_EQ(invalid_targets(old, targets).size(), targets.size());
    }
  }
}

// The SVD form of GCV used by solve_tikhonov() is the definition
// G = M |(I - H) b|^2 / tr(I - H)^2 with the influence matrix H, also when
// there are more unknowns than data (m < n), and lambda = 10 (the top of the
// range) filters everything out. Checked against H built explicitly.
TEST(Reconstruction, GcvMatchesTheInfluenceMatrixForWideSystems) {
  Rng rng(5);
  std::normal_distribution<double> g;
  for (const auto [M, n] : {std::pair{20, 50}, std::pair{40, 12}}) {
    Eigen::MatrixXcd A(M, n);
    Eigen::VectorXcd b(M);
    for (int i = 0; i < M; ++i) {
      for (int j = 0; j < n; ++j) A(i, j) = cd(g(rng), g(rng)) * (1.0 + j);
      b(i) = cd(g(rng), g(rng));
    }
    Eigen::VectorXd scale(n);
    for (int j = 0; j < n; ++j) scale(j) = A.col(j).norm();
    const Eigen::MatrixXcd As = A * scale.cwiseInverse().asDiagonal();
    const double s1 = Eigen::JacobiSVD<Eigen::MatrixXcd>(As).singularValues()(0);
    for (double lam : {1e-3, 0.1, 1.0}) {
      // H = As (As^H As + mu I)^-1 As^H = K (K + mu I)^-1 with K = As As^H (push-through; better conditioned).
      const Eigen::MatrixXcd K = As * As.adjoint();
      const Eigen::MatrixXcd H = K * (K + std::pow(lam * s1, 2) * Eigen::MatrixXcd::Identity(M, M)).inverse();
      const Eigen::MatrixXcd I_H = Eigen::MatrixXcd::Identity(M, M) - H;
      const double ref = M * (I_H * b).squaredNorm() / std::pow(I_H.trace().real(), 2);
      const TikhonovResult r = solve_tikhonov(A, b, {RegularisationKind::Fixed, lam});
      EXPECT_NEAR(r.gcv, ref, 1e-8 * ref) << M << "x" << n << " lambda " << lam;
      EXPECT_NEAR(r.dof, H.trace().real(), 1e-8 * n);
      EXPECT_EQ(r.underdetermined, n > M);
    }
  }
}
