// Boundary-element reconstruction against independent truth: closed-form
// sphere eigenvalues of S and K, analytic source fields on a circle, the
// interior Dirichlet eigenfrequencies of a sphere (zeros of j_n).
// Convention p(t) = Re{P e^{+i w t}}, G = e^{-ikr}/(4 pi r).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "metrobot/acoustics/bem.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/error.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

namespace {

TriMesh sphere_mesh(double h, double diameter = 0.5, Vec3 center = Vec3::Zero()) {
  GeodesicSphereOptions o;
  o.diameter_m = diameter;
  o.target_edge_m = h;
  o.center_m = center;
  return geodesic_sphere(o);
}

std::vector<Vec3> circle(int n, double r, const Vec3& c = Vec3::Zero()) {
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    out.push_back(c + Vec3(r * std::cos(t), 0.0, r * std::sin(t)));  // the x-z plane through the centre
  }
  return out;
}

struct Case {
  double error = 0;
  BemSolution solution;
};

/// Analytic pressures at the collocation points -> BEM -> prediction on the circle; relative L2 error.
Case run_case(const BemProblem& P, const std::vector<Source>& src, double f, BemFormulation form,
              BemSolveOptions so = {}) {
  so.formulation = form;
  std::vector<cd> p;
  for (const auto& x : P.collocation_m) p.push_back(pressure(src, x, f, so.medium));
  Case c;
  c.solution = bem_solve(P, p, f, so);
  const auto targets = circle(100, 0.5, P.sphere_center_m);
  const auto q = bem_predict(P, c.solution, targets, so);
  std::vector<cd> ref;
  for (const auto& x : targets) ref.push_back(pressure(src, x, f, so.medium));
  c.error = relative_l2_error(q, ref);
  return c;
}

Source monopole(const Vec3& x, cd a = 1.0) {
  Source s;
  s.kind = SourceKind::Monopole;
  s.position_m = x;
  s.amplitude = a;
  return s;
}

Source point_dipole(const Vec3& x, const Vec3& axis, cd a = 0.02) {
  Source s;
  s.kind = SourceKind::PointDipole;
  s.position_m = x;
  s.axis = axis.normalized();
  s.amplitude = a;
  return s;
}

double djn(int n, double x) {  // j_n'(x)
  if (n == 0) return -std::sph_bessel(1, x);
  return std::sph_bessel(n - 1, x) - (n + 1) / x * std::sph_bessel(n, x);
}

double rel(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) { return (a - b).norm() / b.norm(); }

}  // namespace

TEST(BemProblem, SphereGeometryIsExact) {
  const TriMesh mesh = sphere_mesh(0.05, 0.5, Vec3(0.1, -0.2, 0.3));
  BemProblemOptions po;
  const BemProblem P = bem_problem(mesh, po);
  EXPECT_EQ(P.geometry, BemGeometry::Sphere);
  EXPECT_NEAR(P.sphere_radius_m, 0.25, 1e-12);
  // Area of the exactly mapped elements (degree-5 rule per element) vs 4 pi R^2.
  EXPECT_NEAR(P.total_area_m2 / (4 * M_PI * 0.0625), 1.0, 1e-7);
  // P0 collocation points are the measurement points (flat centroids pushed radially).
  const auto mp = measurement_points(mesh, ElementKind::P0);
  ASSERT_EQ(mp.size(), P.collocation_m.size());
  for (const auto& m : mp) EXPECT_LT((P.collocation_m[m.element] - m.position_m).norm(), 1e-12);
  const auto match = match_collocation_points(
      P,
      [&] {
        std::vector<Vec3> x;
        for (const auto& m : mp) x.push_back(m.position_m + Vec3(3e-5, 0, 0));
        return x;
      }(),
      1e-4);
  for (size_t i = 0; i < mp.size(); ++i) EXPECT_EQ(match[i], mp[i].element);
  // Normals at quadrature points are radial, points on the sphere.
  for (int e = 0; e < 50; ++e)
    for (const auto& q : P.rule5[e]) {
      EXPECT_NEAR((q.y - P.sphere_center_m).norm(), 0.25, 1e-14);
      EXPECT_NEAR(q.n.dot((q.y - P.sphere_center_m).normalized()), 1.0, 1e-13);
    }
  // P1 collocation at the vertices.
  po.elements = ElementKind::P1;
  const BemProblem P1 = bem_problem(mesh, po);
  EXPECT_EQ(P1.unknowns(), static_cast<int>(mesh.vertices_m.size()));
  // A flat-faceted polyhedron is not a sphere: curved PN geometry, area between the facets' and the sphere's.
  TriMesh squashed = mesh;
  for (auto& v : squashed.vertices_m) v.z() = 0.3 + 0.7 * (v.z() - 0.3);
  const BemProblem Pc = bem_problem(squashed, {});
  EXPECT_EQ(Pc.geometry, BemGeometry::Curved);
  EXPECT_THROW(bem_problem(squashed, {ElementKind::P0, BemGeometry::Sphere}), InputError);
}

TEST(BemQuadrature, ErrorModelBoundsTheFarRules) {
  // The rule selection relies on rule_error(); check it against adaptive references.
  const BemProblem P = bem_problem(sphere_mesh(0.05), {});
  int checked = 0;
  for (double kd : {0.1, 0.5, 1.2})
    for (double q : {1.6, 3.0, 8.0, 25.0})
      for (int e = 0; e < 720; e += 240) {
        const double d = P.element_diameter_m[e], k = kd / d;
        const Vec3 radial = (P.element_center_m[e] - P.sphere_center_m).normalized();
        const Vec3 tangent = radial.cross(Vec3(0.3, 0.5, 0.8)).normalized();
        for (const Vec3& dir : {radial, tangent, Vec3((radial + tangent).normalized())}) {
          const Vec3 x = P.element_center_m[e] + q * d * dir;
          cd s0[3], d0[3];
          bem_element_integrals(P, e, x, k, -1, 1e-9, s0, d0);
          const double scale = std::abs(s0[0] + s0[1] + s0[2]);
          for (int deg : {2, 5}) {
            cd s1[3], d1[3];
            bem_element_integrals(P, e, x, k, deg, 0, s1, d1);
            double err = 0;
            for (int a = 0; a < 3; ++a) {
              err = std::max(err, std::abs(s1[a] - s0[a]) / scale);
              err = std::max(err, std::abs(d1[a] - d0[a]) / (scale * (1 / (q * d) + k)));
            }
            // The model in bem.cpp (degree 2: 0.01/q^2 + 1e-3 (d/R)^2 + 1e-3 (kd)^2; degree 5: 3e-4/q^4 + ...).
            const double dR = d / 0.25;
            const double model = deg == 2 ? 0.01 / (q * q) + 1e-3 * dR * dR + 1e-3 * kd * kd
                                          : 3e-4 / (q * q * q * q) + 1.5e-5 * dR * dR + 8e-6 * kd * kd * kd;
            EXPECT_LT(err, model) << "deg " << deg << " q " << q << " kd " << kd << " e " << e;
            ++checked;
          }
        }
      }
  EXPECT_GT(checked, 60);
}

TEST(BemOperators, SphereEigenvaluesOfSingleAndDoubleLayer) {
  // S Y_n = -i k a^2 j_n h_n Y_n, K Y_n = (-i k^2 a^2 j_n' h_n - 1/2) Y_n on a sphere of radius a.
  const double a = 0.25, k = 8.0;  // ka = 2
  BemSolveOptions so;
  so.quadrature_tolerance = 1e-5;
  for (ElementKind kind : {ElementKind::P0, ElementKind::P1}) {
    const BemProblem P = bem_problem(sphere_mesh(0.05), {kind, BemGeometry::Auto});
    BemMatrix S, K;
    bem_assemble_operators(P, k, so, S, K);
    for (int n = 0; n <= 3; ++n) {
      const int m = n > 0 ? 1 : 0;
      Eigen::VectorXcd y(P.unknowns());
      for (int i = 0; i < P.unknowns(); ++i) {
        const Vec3 d = P.collocation_m[i] - P.sphere_center_m;
        y(i) = spherical_harmonic(n, m, std::acos(d.z() / d.norm()), std::atan2(d.y(), d.x()));
      }
      const cd h = sph_hankel2(n, k * a);
      const cd s_n = cd(0, -1) * k * a * a * std::sph_bessel(n, k * a) * h;
      const cd k_n = cd(0, -1) * k * k * a * a * djn(n, k * a) * h - 0.5;
      const Eigen::VectorXcd Sy = S * y, Ky = K * y;
      const Eigen::VectorXcd sy = s_n * y, ky = k_n * y;
      const double es = rel(Sy, sy), ek = rel(Ky, ky);
      std::printf("%s n=%d: |S - s_n| %.2e (s_n = %.4f%+.4fi), |K - k_n| %.2e (k_n = %.4f%+.4fi)\n", to_string(kind), n,
                  es, s_n.real(), s_n.imag(), ek, k_n.real(), k_n.imag());
      // n = 0: the density is constant, so this checks the quadrature alone; n > 0 adds the
      // interpolation error of the P0 / P1 density (measured: P0 1.7e-3, 4.8e-3, 9.2e-3; P1 5e-3, 1.5e-2, 2.8e-2).
      const double bound = n == 0 ? 1e-5 : (kind == ElementKind::P0 ? 2e-3 : 6e-3) * n * (n + 1) / 2;
      EXPECT_LT(es, bound) << n;
      EXPECT_LT(ek, bound) << n;
    }
  }
  // k -> 0, constant density: K 1 = -1/2 at every collocation point (so the exterior trace of D 1 is 0).
  const BemProblem P = bem_problem(sphere_mesh(0.05), {});
  BemMatrix S, K;
  bem_assemble_operators(P, 1e-6, so, S, K);
  const Eigen::VectorXcd k1 = K * Eigen::VectorXcd::Ones(P.unknowns());
  EXPECT_LT((k1.array() + 0.5).abs().maxCoeff(), 1e-5);
  // and S 1 = a (the single layer of a uniform unit density at k = 0 is a on the sphere).
  const Eigen::VectorXcd s1 = S * Eigen::VectorXcd::Ones(P.unknowns());
  EXPECT_LT((s1.array() - a).abs().maxCoeff(), 1e-5 * a);
}

TEST(BemSphere, MonopoleP0MeetsTheTargets) {
  const std::vector<Source> src = {monopole(Vec3(0.03, -0.02, 0.05))};
  {
    const BemProblem P = bem_problem(sphere_mesh(0.05), {});
    ASSERT_EQ(P.unknowns(), 720);
    const Case c = run_case(P, src, 1000, BemFormulation::Combined);
    std::printf("P0 h=5 cm 1 kHz monopole bem-cl: %.3e (%s, residual %.1e)\n", c.error, to_string(c.solution.solver),
                c.solution.residual_rel);
    EXPECT_LT(c.error, 4e-3);
    EXPECT_LT(c.error, 1e-3);  // measured 7.4e-4
    EXPECT_LT(c.solution.residual_rel, 1e-8);
  }
  {
    const BemProblem P = bem_problem(sphere_mesh(0.025), {});
    ASSERT_EQ(P.unknowns(), 2880);
    const Case c = run_case(P, src, 2500, BemFormulation::Combined);
    std::printf("P0 h=2.5 cm 2.5 kHz monopole bem-cl: %.3e (%s, %d iterations, residual %.1e)\n", c.error,
                to_string(c.solution.solver), c.solution.iterations, c.solution.residual_rel);
    EXPECT_LT(c.error, 2.5e-3);
    EXPECT_LT(c.error, 1e-3);  // measured 7.5e-4
    EXPECT_EQ(to_string(c.solution.solver), std::string("gmres"));
    EXPECT_TRUE(c.solution.converged);
    EXPECT_LT(c.solution.iterations, 40);
  }
}

TEST(BemSphere, DipolesMixedSourcesAndP1) {
  const BemProblem P0 = bem_problem(sphere_mesh(0.05), {});
  const BemProblem P1 = bem_problem(sphere_mesh(0.05), {ElementKind::P1, BemGeometry::Auto});
  // Off-centre point dipole (oblique axis), a two-monopole dipole, and a mix of everything.
  Source two;
  two.kind = SourceKind::Dipole;
  two.position_m = Vec3(-0.04, 0.03, 0.02);
  two.axis = Vec3(1, 1, 0).normalized();
  two.separation_m = 0.03;
  two.amplitude = 1.0;
  Source sph;
  sph.kind = SourceKind::PulsatingSphere;
  sph.position_m = Vec3(0.02, 0.02, -0.03);
  sph.radius_m = 0.04;
  sph.velocity_m_s = 0.01;
  const std::vector<std::vector<Source>> sources = {
      {point_dipole(Vec3(0.05, 0.0, -0.03), Vec3(0.3, -0.4, 0.87))},
      {two},
      {monopole(Vec3(0.03, -0.02, 0.05), cd(1.0, 0.5)), point_dipole(Vec3(-0.06, 0.02, 0.0), Vec3(0, 0, 1)), two, sph}};
  const char* names[] = {"point dipole", "two-monopole dipole", "mixed"};
  // Bounds a bit above the measured errors (printed).
  // measured P0: 1.34e-3, 2.35e-3 | 1.54e-3, 2.76e-3 | 6.0e-4, 9.6e-4; P1: 4.07e-3, 6.66e-3 | 3.90e-3, 6.15e-3
  // | 1.66e-3, 2.57e-3
  const double bound_p0[3][2] = {{1.6e-3, 2.8e-3}, {1.8e-3, 3.2e-3}, {8e-4, 1.2e-3}};
  const double bound_p1[3][2] = {{4.8e-3, 8e-3}, {4.6e-3, 7.4e-3}, {2e-3, 3.1e-3}};
  for (int s = 0; s < 3; ++s)
    for (int fi = 0; fi < 2; ++fi) {
      const double f = fi == 0 ? 1000 : 1500;
      const Case a = run_case(P0, sources[s], f, BemFormulation::Combined);
      const Case b = run_case(P1, sources[s], f, BemFormulation::Combined);
      std::printf("h=5 cm %6.0f Hz %-20s bem-cl P0 %.3e  P1 %.3e\n", f, names[s], a.error, b.error);
      EXPECT_LT(a.error, bound_p0[s][fi]) << names[s] << " " << f;
      EXPECT_LT(b.error, bound_p1[s][fi]) << names[s] << " " << f;
    }
}

TEST(BemSphere, ConvergesUnderRefinement) {
  // P0 and P1 errors fall with h (monopole, 1 kHz).
  const std::vector<Source> src = {monopole(Vec3(0.03, -0.02, 0.05))};
  double e0[2], e1[2];
  int i = 0;
  for (double h : {0.1, 0.05}) {
    e0[i] = run_case(bem_problem(sphere_mesh(h), {}), src, 1000, BemFormulation::Combined).error;
    e1[i] =
        run_case(bem_problem(sphere_mesh(h), {ElementKind::P1, BemGeometry::Auto}), src, 1000, BemFormulation::Combined)
            .error;
    std::printf("h=%.2f m: P0 %.3e, P1 %.3e\n", h, e0[i], e1[i]);
    ++i;
  }
  EXPECT_LT(e0[1], e0[0] / 2.5);
  EXPECT_LT(e1[1], e1[0] / 2.5);
}

TEST(BemSphere, IrregularFrequenciesCombinedHoldsSingleFails) {
  // a = 0.25 m: ka = 4.4934 (j_1 = 0) and 5.7635 (j_2 = 0) are interior Dirichlet
  // eigenvalues; off-centre sources excite the n = 1, 2 modes.
  const double a = 0.25, c = 343.0;
  const std::vector<Source> src = {monopole(Vec3(0.05, 0.03, -0.04)),
                                   point_dipole(Vec3(-0.03, 0.04, 0.05), Vec3(1, 0.5, 0.3), 0.03)};
  const BemProblem P = bem_problem(sphere_mesh(0.05), {});
  for (double ka0 : {4.493409457909064, 5.763459196894550}) {
    double cl[3], sl[3];
    int i = 0;
    for (double dka : {-0.15, 0.0, 0.15}) {
      const double f = (ka0 + dka) * c / (2 * M_PI * a);
      cl[i] = run_case(P, src, f, BemFormulation::Combined).error;
      sl[i] = run_case(P, src, f, BemFormulation::Single).error;
      std::printf("ka = %.4f (%.1f Hz): bem-cl %.3e  bem-sl %.3e\n", ka0 + dka, f, cl[i], sl[i]);
      ++i;
    }
    const double cl_nb = std::max(cl[0], cl[2]), sl_nb = std::max(sl[0], sl[2]);
    EXPECT_LT(cl[1], 2 * cl_nb) << "combined layer at ka = " << ka0;
    EXPECT_LT(cl[1], 3e-3);
    EXPECT_TRUE(sl[1] > 10 * sl_nb || sl[1] > 0.1) << "single layer at ka = " << ka0 << ": " << sl[1];
  }
}

TEST(BemSphere, SingleLayerAwayFromEigenfrequenciesAndTikhonov) {
  const std::vector<Source> src = {monopole(Vec3(0.03, -0.02, 0.05))};
  const BemProblem P = bem_problem(sphere_mesh(0.05), {});
  const Case sl = run_case(P, src, 800, BemFormulation::Single);
  std::printf("bem-sl 800 Hz: %.3e (cond %.2e)\n", sl.error, sl.solution.condition_estimate);
  EXPECT_LT(sl.error, 2e-3);
  BemSolveOptions so;
  so.tikhonov_lambda = 1e-4;
  const Case t = run_case(P, src, 800, BemFormulation::Single, so);
  EXPECT_EQ(to_string(t.solution.solver), std::string("tikhonov"));
  EXPECT_LT(t.error, 5e-3);
}

TEST(BemSolver, GmresMatchesLu) {
  const std::vector<Source> src = {monopole(Vec3(0.03, -0.02, 0.05))};
  const BemProblem P = bem_problem(sphere_mesh(0.05), {});
  BemSolveOptions lu, gm;
  lu.lu_max_unknowns = 1000;
  gm.lu_max_unknowns = 0;
  gm.gmres_restart = 5;  // exercises restarts
  const Case a = run_case(P, src, 1200, BemFormulation::Combined, lu);
  const Case b = run_case(P, src, 1200, BemFormulation::Combined, gm);
  EXPECT_EQ(to_string(a.solution.solver), std::string("lu"));
  EXPECT_EQ(to_string(b.solution.solver), std::string("gmres"));
  EXPECT_TRUE(b.solution.converged);
  EXPECT_GT(b.solution.iterations, 5);
  EXPECT_LT(rel(b.solution.density, a.solution.density), 1e-7);
  EXPECT_GT(b.solution.condition_estimate, 1.0);
  EXPECT_GT(a.solution.condition_estimate, 1.0);
}

TEST(BemSolver, OptionsValidate) {
  BemSolveOptions o;
  EXPECT_NO_THROW(o.validate());
  o.eta = 0;
  EXPECT_THROW(o.validate(), InputError);
  o = {};
  o.quadrature_tolerance = 0;
  EXPECT_THROW(o.validate(), InputError);
  o = {};
  o.threads = 0;
  EXPECT_THROW(o.validate(), InputError);
  EXPECT_THROW(bem_geometry_from_string("round"), InputError);
  EXPECT_EQ(bem_geometry_from_string("PN"), BemGeometry::Curved);
}

TEST(BemGeometryKinds, CurvedPnTrianglesRemoveTheFlatFacetFloor) {
  // The same geodesic mesh as exact sphere, PN-curved and flat triangles (P0, the
  // pressures at each geometry's own collocation points). Measured: 7.4e-4, 7.4e-4, 4.4e-3.
  const std::vector<Source> src = {monopole(Vec3(0.03, -0.02, 0.05))};
  const TriMesh mesh = sphere_mesh(0.05);
  double err[3];
  int i = 0;
  for (BemGeometry g : {BemGeometry::Sphere, BemGeometry::Curved, BemGeometry::Flat}) {
    const BemProblem P = bem_problem(mesh, {ElementKind::P0, g});
    EXPECT_EQ(P.geometry, g);
    err[i] = run_case(P, src, 1000, BemFormulation::Combined).error;
    std::printf("geometry %-6s P0 h=5 cm 1 kHz: %.3e (area error %.1e)\n", to_string(g), err[i],
                P.total_area_m2 / (4 * M_PI * 0.0625) - 1);
    ++i;
  }
  EXPECT_LT(err[0], 1e-3);
  EXPECT_LT(err[1], 1e-3);
  EXPECT_GT(err[2], 3e-3);  // the flat-facet floor the reference implementation had
  EXPECT_LT(err[2], 6e-3);
}
