// Pressure-velocity data on a closed surface: the analytic pressure gradient
// against finite differences, and the Kirchhoff-Helmholtz integral against
// the analytic field outside (and the extinction theorem inside).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "metrobot/acoustics/kirchhoff.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/error.hpp"
#include "sphere_points.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

namespace {

std::vector<Source> interior_sources() {
  return parse_source_spec("monopole:0.03,0.02,-0.01,1+pointdipole:-0.02,0.01,0.04,0.6,0,0.8,0.02", "test");
}

/// Exact P and outward V_n at a mesh's measurement points, in element order.
SurfaceField exact_data(const TriMesh& mesh, ElementKind kind, const std::vector<Source>& src, double f,
                        const Medium& med) {
  SurfaceField d;
  d.kind = kind;
  const auto pts = measurement_points(mesh, kind);
  d.pressure.resize(pts.size());
  d.normal_velocity.resize(pts.size());
  for (const auto& p : pts) {
    d.pressure[size_t(p.element)] = pressure(src, p.position_m, f, med);
    d.normal_velocity[size_t(p.element)] =
        particle_velocity(src, p.position_m, f, med).cwiseProduct((-p.inward_normal).cast<cd>()).sum();
  }
  return d;
}

}  // namespace

TEST(SourceGradient, MatchesCentralDifferencesForEveryKind) {
  const Medium med;
  const auto sources = parse_source_spec(
      "monopole:0.1,0,0,1+dipole:0,0.1,0,0,0,1,0.02,0.5+pointdipole:0,0,0.1,1,0,0,0.02+sphere:-0.1,0,0,0.03,0.01",
      "test");
  const Vec3 x(0.23, -0.17, 0.31);
  const double h = 1e-6;
  for (const Source& s : sources)
    for (double f : {200.0, 2000.0}) {
      const Vec3c g = pressure_gradient(s, x, f, med);
      for (int a = 0; a < 3; ++a) {
        const Vec3 e = h * Vec3::Unit(a);
        const cd fd = (pressure(s, x + e, f, med) - pressure(s, x - e, f, med)) / (2 * h);
        EXPECT_LT(std::abs(g[a] - fd), 1e-6 * std::abs(pressure(s, x, f, med)) / 0.1) << int(s.kind) << " " << f;
      }
    }
  // V = i grad P / (w rho): a monopole's far-field velocity is P / (rho c) along r^.
  const auto mono = parse_source_spec("monopole:0,0,0,1", "test");
  const Vec3 far(40.0, 0, 0);
  const Vec3c v = particle_velocity(mono, far, 1000, med);
  EXPECT_NEAR(std::abs(v[0] * med.density_kg_m3 * med.sound_speed_m_s / pressure(mono, far, 1000, med) - 1.0), 0, 2e-3);
}

// Exact P and V_n on a 0.4 m geodesic sphere around a monopole and a point
// dipole: the field 0.8 m away within 1.2e-2 (500 Hz, 1 kHz) and 2.5e-2
// (2 kHz) at ~3 cm elements for P0 and P1 (on the BEM's exact sphere it is
// 2.5e-4 to 4e-3), converging at second order (halving the elements divides
// the error by more than 3); inside, the integral vanishes.
TEST(KirchhoffHelmholtz, ReproducesTheFieldOutsideAndVanishesInside) {
  const Medium med;
  const auto src = interior_sources();
  const auto far = testutil::fibonacci_sphere(60, 0.8), inside = testutil::fibonacci_sphere(20, 0.08);
  for (double f : {500.0, 1000.0, 2000.0}) {
    std::vector<cd> want_far, want_in;
    for (const Vec3& x : far) want_far.push_back(pressure(src, x, f, med));
    for (const Vec3& x : inside) want_in.push_back(pressure(src, x, f, med));
    for (ElementKind kind : {ElementKind::P0, ElementKind::P1}) {
      double err[2];
      for (int level = 0; level < 2; ++level) {
        GeodesicSphereOptions so;
        so.diameter_m = 0.4;
        so.target_edge_m = level == 0 ? 0.03 : 0.015;
        const TriMesh mesh = geodesic_sphere(so);
        const SurfaceField d = exact_data(mesh, kind, src, f, med);
        err[level] = relative_l2_error(kirchhoff_helmholtz(mesh, d, f, med, far), want_far);
        std::printf("kirchhoff %g Hz %s edge %g: %.2e\n", f, to_string(kind), so.target_edge_m, err[level]);
        if (level == 0) {
          // The bounds a flat-facet integral would meet (facets up to
          // h^2 / (8 a) = 0.56 mm inside the sphere: 1e-2 at 1 kHz).
          EXPECT_LT(err[0], f <= 1000 ? 1.2e-2 : 2.5e-2) << f << " Hz " << to_string(kind);
          std::vector<cd> zero = kirchhoff_helmholtz(mesh, d, f, med, inside);
          double num = 0, den = 0;
          for (size_t i = 0; i < zero.size(); ++i) num += std::norm(zero[i]), den += std::norm(want_in[i]);
          EXPECT_LT(std::sqrt(num / den), 2e-2) << f << " Hz " << to_string(kind);
        }
      }
      EXPECT_GT(err[0] / err[1], 3.0) << f << " Hz " << to_string(kind) << ": " << err[0] << " -> " << err[1];
    }
  }
}

TEST(KirchhoffHelmholtz, RefusesAnOpenOrInwardSurfaceAndMismatchedData) {
  const Medium med;
  GeodesicSphereOptions so;
  so.diameter_m = 0.4;
  so.target_edge_m = 0.08;
  TriMesh mesh = geodesic_sphere(so);
  SurfaceField d = exact_data(mesh, ElementKind::P0, interior_sources(), 500, med);
  const std::vector<Vec3> x = {Vec3(1, 0, 0)};
  TriMesh inward = mesh;
  for (auto& t : inward.triangles) std::swap(t[1], t[2]);
  EXPECT_THROW(kirchhoff_helmholtz(inward, d, 500, med, x), InputError);
  TriMesh open = mesh;
  open.triangles.pop_back();
  d.pressure.pop_back();
  d.normal_velocity.pop_back();
  EXPECT_THROW(kirchhoff_helmholtz(open, d, 500, med, x), InputError);
  d.pressure.pop_back();
  EXPECT_THROW(kirchhoff_helmholtz(mesh, d, 500, med, x), InputError);
}
