// Every FieldReconstructor (expansion, equivalent sources, BEM combined and
// single layer) through the one interface against an analytic monopole inside
// the measurement sphere (sources.hpp is the independent truth), with the
// tolerances of the methods' own tests (test_reconstruction.cpp: 1e-3 noise
// free; test_bem.cpp: 1e-3 for P0, h = 5 cm, 1 kHz).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "metrobot/acoustics/field_reconstructor.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/error.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

namespace {

TriMesh sphere_mesh() {
  GeodesicSphereOptions o;
  o.diameter_m = 0.5;
  o.target_edge_m = 0.05;
  return geodesic_sphere(o);
}

std::vector<Vec3> points_of(const TriMesh& mesh, ElementKind kind) {
  std::vector<Vec3> out;
  for (const auto& p : measurement_points(mesh, kind)) out.push_back(p.position_m);
  return out;
}

// 100 points on a tilted circle of radius 0.5 m about the centre (outside the 0.25 m sphere).
std::vector<Vec3> circle() {
  const Mat3 R = Eigen::AngleAxisd(0.3, Vec3(1, 0.2, 0).normalized()).toRotationMatrix();
  std::vector<Vec3> out;
  for (int i = 0; i < 100; ++i) {
    const double t = 2 * M_PI * i / 100;
    out.push_back(R * Vec3(0.5 * std::cos(t), 0.5 * std::sin(t), 0));
  }
  return out;
}

std::vector<cd> field(const std::vector<Source>& src, const std::vector<Vec3>& x, double f) {
  std::vector<cd> p;
  for (const auto& xi : x) p.push_back(pressure(src, xi, f, Medium{}));
  return p;
}

FieldReconstructorOptions options_for(ReconstructionMethod m, const TriMesh& mesh) {
  FieldReconstructorOptions o;
  o.reconstruction.method = m;
  o.bem.mesh = mesh;
  o.bem.mesh_path = "geodesic sphere";
  o.bem.solve.progress = false;
  return o;
}

}  // namespace

TEST(FieldReconstructor, EveryMethodRecoversAMonopoleInsideTheSphere) {
  const TriMesh mesh = sphere_mesh();
  Source mono;
  mono.position_m = Vec3(0.03, -0.02, 0.05);
  const std::vector<Source> src = {mono};
  const double f = 1000;
  const auto targets = circle();
  const auto truth = field(src, targets, f);
  for (ReconstructionMethod m : {ReconstructionMethod::Expansion, ReconstructionMethod::EquivalentSources,
                                 ReconstructionMethod::BemCombined, ReconstructionMethod::BemSingle}) {
    // The BEM measures at its collocation points (P0 centroids on the sphere),
    // the least-squares methods at the P1 vertices as in their own test.
    const bool bem = needs_complete_surface(m);
    const auto meas = points_of(mesh, bem ? ElementKind::P0 : ElementKind::P1);
    const auto p = field(src, meas, f);
    const std::unique_ptr<FieldReconstructor> rec = make_field_reconstructor(options_for(m, mesh));
    ASSERT_EQ(rec->method(), m);
    EXPECT_TRUE(rec->prepare(meas, std::vector<double>(meas.size(), f), MeasurementOrigin{}).empty());
    EXPECT_NO_THROW(rec->check_targets(targets, "targets"));
    const FitReport& r = rec->fit(meas, p, f);
    const double e = relative_l2_error(rec->predict(targets), truth);
    std::printf(
        "%-18s %d measurements, %d unknowns, criterion %s, lambda %.2e, residual %.2e, condition %.2e: error "
        "%.3e\n",
        to_string(m), r.measurements, r.unknowns, r.regularisation.criterion.c_str(), r.regularisation.lambda,
        r.regularisation.residual_rel, r.regularisation.condition, e);
    EXPECT_LT(e, 1e-3) << to_string(m);
    EXPECT_EQ(r.method, m);
    EXPECT_EQ(r.frequency_hz, f);
    EXPECT_NEAR(r.wavenumber, 2 * M_PI * f / 343.0, 1e-12);
    EXPECT_EQ(r.measurements, static_cast<int>(meas.size()));
    EXPECT_TRUE(r.reliable) << to_string(m);
    EXPECT_TRUE(r.reliability_issues.empty());
    EXPECT_GT(r.regularisation.condition, 1.0);
    // Noise-free data: the fit explains them.
    EXPECT_LT(r.regularisation.residual_rel, 1e-3) << to_string(m);
    if (bem) {
      EXPECT_EQ(r.unknowns, 720);
      EXPECT_EQ(r.order, 0);
      // 720 unknowns: above the combined layer's LU limit (300), below the single layer's (1500).
      EXPECT_EQ(r.regularisation.criterion, m == ReconstructionMethod::BemCombined ? "gmres" : "lu");
      EXPECT_TRUE(r.regularisation.converged);
      EXPECT_LT(r.regularisation.residual_rel, 1e-7);
      EXPECT_TRUE(std::isnan(r.regularisation.gcv));
    } else {
      EXPECT_EQ(r.regularisation.criterion, "gcv");
      EXPECT_GT(r.regularisation.lambda, 0.0);
      EXPECT_GT(r.regularisation.effective_dof, 1.0);
      EXPECT_LT(r.regularisation.effective_dof, static_cast<double>(r.unknowns) + 1e-9);
      EXPECT_FALSE(r.regularisation.at_upper_border);
      if (m == ReconstructionMethod::Expansion) {
        EXPECT_EQ(r.unknowns, (r.order + 1) * (r.order + 1));
      }
    }
    // Validity: the circle is outside every method's region; a point 0.1 m
    // from the centre is inside the BEM surface, and a point inside the
    // validity radius of the least-squares methods is flagged.
    const auto v = rec->valid_targets(targets);
    EXPECT_EQ(std::count(v.begin(), v.end(), 0), 0) << to_string(m);
    if (bem) {
      EXPECT_EQ(rec->valid_targets({Vec3(0.1, 0, 0)}), std::vector<char>{0});
    } else if (r.validity_radius_m > 0) {
      EXPECT_EQ(rec->valid_targets({Vec3(0.5 * r.validity_radius_m, 0, 0)}), std::vector<char>{0});
    }
    EXPECT_FALSE(rec->validity_region().empty());
    const nlohmann::json e_json = rec->fit_json(targets);
    EXPECT_EQ(e_json["frequency_hz"].get<double>(), f);
    EXPECT_EQ(e_json["unknowns"].get<int>(), r.unknowns);
    EXPECT_EQ(e_json["residual_relative"].get<double>(), r.regularisation.residual_rel);
    EXPECT_FALSE(rec->setup_json().empty());
  }
}

TEST(FieldReconstructor, MethodNamesFactoryAndBemData) {
  EXPECT_EQ(reconstruction_method_from_string("BEM-CL"), ReconstructionMethod::BemCombined);
  for (auto m : {ReconstructionMethod::Expansion, ReconstructionMethod::EquivalentSources,
                 ReconstructionMethod::BemCombined, ReconstructionMethod::BemSingle})
    EXPECT_EQ(reconstruction_method_from_string(to_string(m)), m);  // to_string is the inverse
  try {
    reconstruction_method_from_string("holography", "--method");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "--method");
    EXPECT_EQ(e.value(), "holography");
    for (const char* name : {"expansion", "equivalent-sources", "bem-cl", "bem-sl"})
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
  EXPECT_EQ(reconstruction_method_names(), "expansion, equivalent-sources, bem-cl, bem-sl");
  for (auto s : {BemSolver::Lu, BemSolver::Gmres, BemSolver::Tikhonov})
    EXPECT_EQ(bem_solver_from_string(to_string(s)), s);
  EXPECT_THROW(bem_solver_from_string("cg"), InputError);
  for (auto g : {BemGeometry::Auto, BemGeometry::Sphere, BemGeometry::Curved, BemGeometry::Flat})
    EXPECT_EQ(bem_geometry_from_string(to_string(g)), g);
  EXPECT_FALSE(needs_complete_surface(ReconstructionMethod::Expansion));
  EXPECT_TRUE(needs_complete_surface(ReconstructionMethod::BemSingle));

  // The BEM without a mesh, and bad BEM options: InputError naming the struct field.
  FieldReconstructorOptions o;
  o.reconstruction.method = ReconstructionMethod::BemCombined;
  try {
    make_field_reconstructor(o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "mesh_path");
  }
  const TriMesh mesh = sphere_mesh();
  o.bem.mesh = mesh;
  o.bem.solve.gmres_tolerance = 2;
  try {
    make_field_reconstructor(o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "gmres_tolerance");
  }
  o.bem.solve.gmres_tolerance = 1e-8;
  o.bem.match_tolerance_m = 0;
  EXPECT_THROW(make_field_reconstructor(o), InputError);
  o.bem.match_tolerance_m = 1e-4;

  // prepare(): a row off the mesh and a missing collocation point name the file and line.
  const auto rec = make_field_reconstructor(o);
  auto pts = points_of(mesh, ElementKind::P0);
  std::vector<double> freqs(pts.size(), 1000.0);
  MeasurementOrigin origin{"m.csv", {}};
  for (size_t i = 0; i < pts.size(); ++i) origin.lines.push_back(static_cast<int>(i) + 2);
  auto moved = pts;
  moved[4] += Vec3(0.01, 0, 0);
  try {
    rec->prepare(moved, freqs, origin);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "m.csv");
    EXPECT_EQ(e.line(), 6);
    EXPECT_EQ(e.field(), "x,y,z");
  }
  auto fewer = pts;
  fewer.pop_back();
  try {
    rec->prepare(fewer, std::vector<double>(fewer.size(), 1000.0), origin);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "m.csv");
    EXPECT_NE(std::string(e.what()).find("no measurement at 1000 Hz"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(rec->prepare(pts, freqs, origin));

  // The expansion refuses a target at its centre (the outgoing expansion is singular there).
  FieldReconstructorOptions x;
  const auto ex = make_field_reconstructor(x);
  EXPECT_THROW(ex->check_targets({Vec3::Zero()}, "t.csv"), InputError);
  // Its centre from the data: the sphere through the points.
  FieldReconstructorOptions xc;
  xc.estimate_center = true;
  const auto ec = make_field_reconstructor(xc);
  std::vector<Vec3> shifted;
  for (const auto& q : points_of(mesh, ElementKind::P1)) shifted.push_back(q + Vec3(0.1, 0.2, -0.3));
  ec->prepare(shifted, std::vector<double>(shifted.size(), 1000.0), MeasurementOrigin{});
  const auto c = ec->setup_json()["center_m"];
  EXPECT_NEAR(c[0].get<double>(), 0.1, 1e-9);
  EXPECT_NEAR(c[1].get<double>(), 0.2, 1e-9);
  EXPECT_NEAR(c[2].get<double>(), -0.3, 1e-9);
  EXPECT_EQ(ec->setup_json()["center_rule"], "centre of the sphere through the measurement points");
}
