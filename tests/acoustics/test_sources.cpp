// Analytic fields against closed forms, finite differences and the Helmholtz equation.
#include <cmath>

#include <gtest/gtest.h>

#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/error.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

namespace {
const Medium air;

Source monopole(Vec3 s, double a = 1.0) {
  Source m;
  m.kind = SourceKind::Monopole;
  m.position_m = s;
  m.amplitude = a;
  return m;
}

// Second-order 7-point Laplacian.
cd laplacian(const std::vector<Source>& s, const Vec3& x, double f, double h) {
  cd sum = -6.0 * pressure(s, x, f, air);
  for (int a = 0; a < 3; ++a) {
    Vec3 e = Vec3::Zero();
    e[a] = h;
    sum += pressure(s, x + e, f, air) + pressure(s, x - e, f, air);
  }
  return sum / (h * h);
}
}  // namespace

TEST(SourceField, MonopoleClosedFormAndReciprocity) {
  const Vec3 s(0.05, -0.02, 0.1), x(0.4, 0.3, -0.2);
  const double f = 1000, k = 2 * M_PI * f / 343.0, r = (x - s).norm();
  const cd p = pressure(monopole(s, 2.5), x, f, air);
  // e^{-ikr} = cos(kr) - i sin(kr): outgoing for e^{+i w t}.
  EXPECT_NEAR(p.real(), 2.5 * std::cos(k * r) / (4 * M_PI * r), 1e-14);
  EXPECT_NEAR(p.imag(), -2.5 * std::sin(k * r) / (4 * M_PI * r), 1e-14);
  EXPECT_NEAR(std::abs(p - pressure(monopole(x, 2.5), s, f, air)), 0, 1e-15);  // reciprocity
  // Phase decreases with distance (the wave travels outwards for e^{+i w t}).
  const double dr = 1e-4;
  const cd p2 = pressure(monopole(s), s + (r + dr) * (x - s).normalized(), f, air);
  const cd p1 = pressure(monopole(s), x, f, air);
  EXPECT_NEAR(std::arg(p2 / p1), -k * dr, 1e-9);
}

TEST(SourceField, TwoMonopoleDipoleIsTheirDifference) {
  const auto src = parse_source_spec("dipole:0.01,0.02,0.03,0,0,2,0.04,1.5");
  ASSERT_EQ(src.size(), 1u);
  const Vec3 x(0.3, -0.1, 0.25);
  const cd expect = pressure(monopole(Vec3(0.01, 0.02, 0.05), 1.5), x, 700, air) -
                    pressure(monopole(Vec3(0.01, 0.02, 0.01), 1.5), x, 700, air);
  EXPECT_NEAR(std::abs(pressure(src, x, 700, air) - expect), 0, 1e-15);
}

TEST(SourceField, PointDipoleIsTheDerivativeOfTheMonopole) {
  const Vec3 s(0.02, 0.01, -0.03), n = Vec3(1, -2, 0.5).normalized();
  Source d;
  d.kind = SourceKind::PointDipole;
  d.position_m = s;
  d.axis = n;
  d.amplitude = 0.7;
  const double eps = 1e-5;
  for (double f : {200.0, 1000.0, 3000.0})
    for (const Vec3& x : {Vec3(0.3, 0, 0), Vec3(-0.1, 0.2, 0.25), Vec3(0, 0, -0.4)}) {
      // Central difference in the source position: (g(s + eps n) - g(s - eps n)) / (2 eps).
      const cd fd =
          0.7 * (pressure(monopole(s + eps * n), x, f, air) - pressure(monopole(s - eps * n), x, f, air)) / (2 * eps);
      const cd p = pressure(d, x, f, air);
      EXPECT_LT(std::abs(p - fd), 1e-7 * std::abs(p)) << f;
    }
  // Antisymmetric about the source along the axis, zero across it.
  EXPECT_NEAR(std::abs(pressure(d, s + 0.3 * n, 500, air) + pressure(d, s - 0.3 * n, 500, air)), 0, 1e-14);
  EXPECT_NEAR(std::abs(pressure(d, s + 0.3 * any_orthogonal(n), 500, air)), 0, 1e-15);
}

TEST(SourceField, PulsatingSphereImpedanceAndFarField) {
  const double a = 0.05, u = 0.01, f = 800, rho = 1.2, c = 343.0, k = 2 * M_PI * f / c;
  const Vec3 s(0.1, 0, 0);
  const auto src = parse_source_spec("sphere:0.1,0,0,0.05,0.01");
  // At the surface: P = z u, z = rho c i k a / (1 + i k a).
  const cd z = rho * c * cd(0, k * a) / cd(1, k * a);
  const cd pa = pressure(src, s + a * Vec3(0, 0.6, 0.8), f, air);
  EXPECT_NEAR(std::abs(pa - z * u), 0, 1e-14);
  // Pressure leads velocity by pi/2 - atan(ka) (mass-like at small ka, resistive rho c at large ka).
  EXPECT_NEAR(std::arg(z), M_PI / 2 - std::atan(k * a), 1e-12);
  EXPECT_NEAR(std::abs(z), rho * c * k * a / std::sqrt(1 + k * k * a * a), 1e-10);
  // Far field: |P| r is constant, and the field is the monopole with A = 4 pi i rho c k a^2 u e^{ika}/(1+ika).
  const double r1 = 5, r2 = 50;
  const cd p1 = pressure(src, s + Vec3(r1, 0, 0), f, air), p2 = pressure(src, s + Vec3(r2, 0, 0), f, air);
  EXPECT_NEAR(std::abs(p1) * r1, std::abs(p2) * r2, 1e-12 * std::abs(p1) * r1);
  const cd A = 4 * M_PI * cd(0, rho * c * k * a * a * u) * std::exp(cd(0, k * a)) / cd(1, k * a);
  EXPECT_NEAR(std::abs(p1 - pressure(monopole(s, 1.0), s + Vec3(r1, 0, 0), f, air) * A), 0, 1e-14);
  // Surface velocity from Euler's equation (i w rho V = -dP/dr) by finite difference equals u.
  const double h = 1e-6;
  // One-sided 3-point derivative at r = a (the field is undefined inside).
  const cd d3 = (-3.0 * pressure(src, s + Vec3(a, 0, 0), f, air) + 4.0 * pressure(src, s + Vec3(a + h, 0, 0), f, air) -
                 pressure(src, s + Vec3(a + 2 * h, 0, 0), f, air)) /
                (2 * h);
  const cd V = -d3 / cd(0, 2 * M_PI * f * rho);
  EXPECT_NEAR(V.real(), u, 1e-6 * u);
  EXPECT_NEAR(V.imag(), 0, 1e-6 * u);
  // Inside the sphere the field is undefined.
  EXPECT_TRUE(std::isnan(pressure(src, s, f, air).real()));
}

TEST(SourceField, EveryFieldSatisfiesHelmholtz) {
  const auto srcs = parse_source_spec(
      "monopole:0.01,0.02,0.03,1.5+dipole:-0.05,0,0.02,0,1,1,0.03+pointdipole:0,0.04,-0.02,1,0,0,0.2+"
      "sphere:0.02,-0.03,0,0.04,0.001");
  for (double f : {300.0, 1000.0, 2500.0}) {
    const double k = air.wavenumber(f);
    for (size_t i = 0; i <= srcs.size(); ++i) {
      std::vector<Source> s = i < srcs.size() ? std::vector<Source>{srcs[i]} : srcs;  // each, then the sum
      for (const Vec3& x : {Vec3(0.3, 0.1, -0.05), Vec3(-0.2, 0.25, 0.2)}) {
        const cd p = pressure(s, x, f, air);
        const cd residual = laplacian(s, x, f, 1e-3) + k * k * p;
        EXPECT_LT(std::abs(residual), 2e-4 * k * k * std::abs(p)) << "source " << i << " f " << f;
      }
    }
  }
}

TEST(SourceSpec, ParsesAndRoundTrips) {
  const auto s = parse_source_spec("monopole:0,0,1e+0+ pointdipole:1,2,3,0,0,5,2 + sphere:0,0,0,0.1,0.02");
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].kind, SourceKind::Monopole);
  EXPECT_DOUBLE_EQ(s[0].position_m.z(), 1.0);
  EXPECT_DOUBLE_EQ(s[0].amplitude.real(), 1.0);
  EXPECT_EQ(s[1].kind, SourceKind::PointDipole);
  EXPECT_NEAR((s[1].axis - Vec3::UnitZ()).norm(), 0, 1e-15);
  EXPECT_DOUBLE_EQ(s[1].amplitude.real(), 2.0);
  EXPECT_EQ(s[2].kind, SourceKind::PulsatingSphere);
  const auto again = parse_source_spec(format_source_spec(s));
  ASSERT_EQ(again.size(), 3u);
  EXPECT_EQ(format_source_spec(again), format_source_spec(s));
}

TEST(SourceSpec, BadTokensAreInputErrorsNamingTheToken) {
  for (const std::string bad :
       {"monopole:0,0", "dipole:0,0,0,0,0,0,0.1", "dipole:0,0,0,0,0,1,0", "sphere:0,0,0,-1,1", "quadrupole:0,0,0",
        "monopole:0,0,x", "monopole 0,0,0", "monopole:0,0,0+", "pointdipole:0,0,0,0,0,0", "monopole:0,0,nan"}) {
    try {
      parse_source_spec("monopole:1,1,1+" + bad, "--source");
      FAIL() << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "--source");
      const std::string what = e.what();
      const std::string head = bad.substr(0, bad.find_first_of(":+ "));
      EXPECT_NE(what.find(head), std::string::npos) << what;
    }
  }
  EXPECT_THROW((Medium{-1, 1.2}.validate()), InputError);
}
