// The simulated pressure-velocity probe: its velocity against the analytic
// particle velocity, its noise statistics, its file; the Kirchhoff-Helmholtz
// integral of PU data on a conformal (non-spherical) surface around a
// rounded box against the analytic field.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "characterize_acoustics_object.hpp"
#include "metrobot/acoustics/kirchhoff.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/offset_mesh.hpp"
#include "metrobot/acoustics/pu_probe.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/core/error.hpp"
#include "sphere_points.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

// Noise-free, the probe reads P and a . V with V = i grad P / (w rho): for a
// monopole far away along the axis, u = P / (rho c) (plane wave), and along
// a perpendicular axis u = 0. With 1 % noise the relative errors have RMS
// 1 % (5000 draws: within 5 %) and zero mean.
TEST(PuProbe, ReadsPressureAndAxialVelocityWithItsNoise) {
  const Medium med;
  const auto mono = parse_source_spec("monopole:0,0,0,1", "test");
  Rng rng(3);
  PuProbeOptions o;
  const Vec3 x(60.0, 0, 0);
  const PuReading along = pu_probe_reading(mono, x, Vec3::UnitX(), 1000, med, o, rng);
  EXPECT_LT(std::abs(along.velocity_m_s * med.density_kg_m3 * med.sound_speed_m_s / along.pressure_pa - 1.0), 2e-3);
  EXPECT_LT(std::abs(pu_probe_reading(mono, x, Vec3::UnitY(), 1000, med, o, rng).velocity_m_s),
            1e-9 * std::abs(along.velocity_m_s));
  const auto src = testutil::rounded_box_sources(Vec3::Zero());
  const Vec3 y(0.1, 0.15, -0.05), axis = Vec3(1, -2, 0.5).normalized();
  const cd want_u = axis.cast<cd>().dot(particle_velocity(src, y, 700, med)), want_p = pressure(src, y, 700, med);
  EXPECT_NEAR(std::abs(pu_probe_reading(src, y, axis, 700, med, o, rng).velocity_m_s - want_u), 0,
              1e-12 * std::abs(want_u));
  o.microphone.sigma_measure = 0.01;
  o.sigma_velocity = 0.01;
  double sp = 0, su = 0;
  cd mu = 0;
  const int n = 5000;
  for (int i = 0; i < n; ++i) {
    const PuReading r = pu_probe_reading(src, y, axis, 700, med, o, rng);
    sp += std::norm(r.pressure_pa / want_p - 1.0) / n;
    su += std::norm(r.velocity_m_s / want_u - 1.0) / n;
    mu += (r.velocity_m_s / want_u - 1.0) / double(n);
  }
  EXPECT_NEAR(std::sqrt(sp), 0.01, 5e-4);
  EXPECT_NEAR(std::sqrt(su), 0.01, 5e-4);
  EXPECT_LT(std::abs(mu), 5 * 0.01 / std::sqrt(double(n)));
  o.sigma_velocity = -1;
  try {
    o.validate();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "sigma_velocity");
  }
  EXPECT_EQ(parse_probe_kind(" PU "), ProbeKind::Pu);
  EXPECT_EQ(parse_probe_kind("pressure"), ProbeKind::Pressure);
  EXPECT_THROW(parse_probe_kind("velocity", "device.probe"), InputError);
}

// The PU file round-trips, is read as a measurement file by the pressure
// readers, and refuses a non-unit axis naming its line.
TEST(PuProbe, FileRoundTripsAndReadsAsPressures) {
  std::vector<PuSample> rows = {{Vec3(0.1, 0.2, 0.3), Vec3(0, 0, -1), 500, cd(0.5, -0.25), cd(1e-3, 2e-4)},
                                {Vec3(0.15, 0.2, 0.3), Vec3(0.6, 0, -0.8), 1000, cd(-0.1, 0.3), cd(-3e-4, 1e-5)}};
  const std::string text = format_pu_csv(rows);
  const auto back = parse_pu_csv(text, "wp.csv");
  ASSERT_EQ(back.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back[i].x_m, rows[i].x_m);
    EXPECT_EQ(back[i].axis, rows[i].axis);
    EXPECT_EQ(back[i].velocity_m_s, rows[i].velocity_m_s);
    EXPECT_EQ(back[i].pressure_pa, rows[i].pressure_pa);
  }
  const auto p = parse_measurements_csv(text, "wp.csv");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[1].pressure_pa, rows[1].pressure_pa);
  EXPECT_EQ(p[1].frequency_hz, 1000);
  rows[1].axis = Vec3(0.6, 0, -0.7);
  try {
    parse_pu_csv(format_pu_csv(rows), "wp.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.field(), "ax");
  }
}

// Exact PU data (P and the axial velocity along the inward normal) on the
// 5 cm offset surface of the rounded box, 3 cm elements: the
// Kirchhoff-Helmholtz integral gives the field 0.8 m away within 2e-2 at
// 500 Hz to 2 kHz (P0 and P1), the operator form equals the direct one,
// and with the velocity's sign flipped (an outward axis taken for inward)
// the error is of order one.
TEST(PuProbe, KirchhoffOfPuDataAroundABox) {
  const Medium med;
  const auto src = testutil::rounded_box_sources(Vec3::Zero());
  OffsetMeshOptions so;
  so.distance_m = 0.05;
  so.target_edge_m = 0.03;
  const TriMesh surface = offset_mesh(testutil::rounded_box(Vec3::Zero()), so).mesh;
  const auto far = testutil::fibonacci_sphere(40, 0.8);
  for (ElementKind kind : {ElementKind::P0, ElementKind::P1}) {
    const auto pts = measurement_points(surface, kind);
    for (double f : {500.0, 1000.0, 2000.0}) {
      std::vector<cd> p, u, want;
      PuProbeOptions exact;
      Rng rng(1);
      for (const auto& m : pts) {
        const PuReading r = pu_probe_reading(src, m.position_m, m.inward_normal, f, med, exact, rng);
        p.push_back(r.pressure_pa);
        u.push_back(r.velocity_m_s);
      }
      for (const Vec3& x : far) want.push_back(pressure(src, x, f, med));
      const SurfaceField data = pu_surface_field(pts, kind, p, u);
      const auto got = kirchhoff_helmholtz(surface, data, f, med, far);
      const double e = relative_l2_error(got, want);
      std::printf("Kirchhoff of PU data, box surface, %s %g Hz: far %.2e (%zu points)\n", to_string(kind), f, e,
                  pts.size());
      EXPECT_LT(e, 2e-2) << to_string(kind) << " " << f;
      const KirchhoffOperator op = kirchhoff_operator(surface, kind, f, med, far);
      EXPECT_LT(relative_l2_error(op.apply(data), got), 1e-12);
      if (f == 1000) {
        std::vector<cd> flipped;
        for (const cd& v : u) flipped.push_back(-v);
        EXPECT_GT(
            relative_l2_error(kirchhoff_helmholtz(surface, pu_surface_field(pts, kind, p, flipped), f, med, far), want),
            0.5);
      }
    }
  }
  EXPECT_THROW(pu_surface_field(measurement_points(surface, ElementKind::P0), ElementKind::P0, {1.0}, {1.0}),
               InputError);
}
