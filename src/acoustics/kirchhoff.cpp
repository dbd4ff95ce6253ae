#include "metrobot/acoustics/kirchhoff.hpp"

#include <cmath>

#include <fmt/format.h>

#include "metrobot/acoustics/bem.hpp"
#include "metrobot/core/error.hpp"

namespace metrobot::acoustics {
namespace {

void check_closed(const TriMesh& m, const std::string& source) {
  if (!is_closed_oriented(m))
    throw InputError(source, 0, "mesh",
                     "the Kirchhoff-Helmholtz integral needs a closed, consistently oriented surface");
  if (!(enclosed_volume(m) > 0))
    throw InputError(source, 0, "mesh", "the surface's normals point inwards (it must be outward-wound)");
}

void check_surface(const TriMesh& m, const SurfaceField& d, const std::string& source) {
  check_closed(m, source);
  const size_t n = d.kind == ElementKind::P0 ? m.triangles.size() : m.vertices_m.size();
  if (d.pressure.size() != n || d.normal_velocity.size() != n)
    throw InputError(source, 0, "pressure",
                     fmt::format("{} pressures and {} velocities for {} {} elements", d.pressure.size(),
                                 d.normal_velocity.size(), n, to_string(d.kind)));
}

}  // namespace

KirchhoffOperator kirchhoff_operator(const TriMesh& surface, ElementKind kind, double f, const Medium& medium,
                                     const std::vector<Vec3>& targets, const std::string& source) {
  medium.validate();
  check_closed(surface, source);
  if (!(std::isfinite(f) && f > 0))
    throw InputError(source, 0, "frequency_hz", "must be positive", fmt::format("{}", f));
  BemProblemOptions geometry;
  geometry.elements = kind;
  const BemProblem P = bem_problem(surface, geometry, source);
  const double k = medium.wavenumber(f);
  const cd to_dpdn(0, -2.0 * M_PI * f * medium.density_kg_m3);  // dP/dn = -i w rho V_n
  const bool p0 = kind == ElementKind::P0;
  const double tol = BemSolveOptions{}.quadrature_tolerance;
  KirchhoffOperator op;
  op.kind = kind;
  op.from_pressure = Eigen::MatrixXcd::Zero(long(targets.size()), P.unknowns());
  op.from_velocity = Eigen::MatrixXcd::Zero(long(targets.size()), P.unknowns());
  for (size_t i = 0; i < targets.size(); ++i)
    for (int e = 0; e < int(P.mesh.triangles.size()); ++e) {
      cd s[3], d[3];  // int G phi_a, int dG/dn_y phi_a over the element (BEM quadrature)
      bem_element_integrals(P, e, targets[i], k, -1, tol, s, d);
      for (int a = 0; a < 3; ++a) {
        const long id = p0 ? long(e) : long(P.mesh.triangles[size_t(e)][size_t(a)]);
        op.from_pressure(long(i), id) += d[a];
        op.from_velocity(long(i), id) -= to_dpdn * s[a];
      }
    }
  return op;
}

std::vector<cd> KirchhoffOperator::apply(const SurfaceField& data) const {
  const long n = from_pressure.cols();
  if (long(data.pressure.size()) != n || long(data.normal_velocity.size()) != n)
    throw InputError("", 0, "pressure",
                     fmt::format("{} pressures and {} velocities for {} data points", data.pressure.size(),
                                 data.normal_velocity.size(), n));
  const Eigen::VectorXcd p = Eigen::Map<const Eigen::VectorXcd>(data.pressure.data(), n),
                         v = Eigen::Map<const Eigen::VectorXcd>(data.normal_velocity.data(), n);
  const Eigen::VectorXcd out = from_pressure * p + from_velocity * v;
  return std::vector<cd>(out.data(), out.data() + out.size());
}

std::vector<cd> kirchhoff_helmholtz(const TriMesh& surface, const SurfaceField& data, double f, const Medium& medium,
                                    const std::vector<Vec3>& targets, const std::string& source) {
  medium.validate();
  check_surface(surface, data, source);
  return kirchhoff_operator(surface, data.kind, f, medium, targets, source).apply(data);
}

SurfaceField pu_surface_field(const std::vector<MeasurementPoint>& points, ElementKind kind, const std::vector<cd>& p,
                              const std::vector<cd>& u, const std::string& source) {
  if (p.size() != points.size() || u.size() != points.size())
    throw InputError(source, 0, "pressure",
                     fmt::format("{} points, {} pressures and {} velocities", points.size(), p.size(), u.size()));
  SurfaceField d;
  d.kind = kind;
  d.pressure.assign(points.size(), cd(0));
  d.normal_velocity.assign(points.size(), cd(0));
  for (size_t i = 0; i < points.size(); ++i) {
    const int e = points[i].element;
    if (e < 0 || size_t(e) >= points.size())
      throw InputError(source, 0, fmt::format("points[{}].element", i), "outside the surface's data points",
                       fmt::format("{}", e));
    d.pressure[size_t(e)] = p[i];
    d.normal_velocity[size_t(e)] = -u[i];
  }
  return d;
}

}  // namespace metrobot::acoustics
