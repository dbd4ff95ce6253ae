#include "metrobot/acoustics/kirchhoff.hpp"

#include <cmath>

#include <fmt/format.h>

#include "metrobot/acoustics/bem.hpp"
#include "metrobot/core/error.hpp"

namespace metrobot::acoustics {
namespace {

void check_surface(const TriMesh& m, const SurfaceField& d, const std::string& source) {
  if (!is_closed_oriented(m))
    throw InputError(source, 0, "mesh",
                     "the Kirchhoff-Helmholtz integral needs a closed, consistently oriented surface");
  if (!(enclosed_volume(m) > 0))
    throw InputError(source, 0, "mesh", "the surface's normals point inwards (it must be outward-wound)");
  const size_t n = d.kind == ElementKind::P0 ? m.triangles.size() : m.vertices_m.size();
  if (d.pressure.size() != n || d.normal_velocity.size() != n)
    throw InputError(source, 0, "pressure",
                     fmt::format("{} pressures and {} velocities for {} {} elements", d.pressure.size(),
                                 d.normal_velocity.size(), n, to_string(d.kind)));
}

}  // namespace

std::vector<cd> kirchhoff_helmholtz(const TriMesh& surface, const SurfaceField& data, double f, const Medium& medium,
                                    const std::vector<Vec3>& targets, const std::string& source) {
  medium.validate();
  check_surface(surface, data, source);
  if (!(std::isfinite(f) && f > 0))
    throw InputError(source, 0, "frequency_hz", "must be positive", fmt::format("{}", f));
  BemProblemOptions geometry;
  geometry.elements = data.kind;
  const BemProblem P = bem_problem(surface, geometry, source);
  const double k = medium.wavenumber(f);
  const cd to_dpdn(0, -2.0 * M_PI * f * medium.density_kg_m3);  // dP/dn = -i w rho V_n
  const bool p0 = data.kind == ElementKind::P0;
  const double tol = BemSolveOptions{}.quadrature_tolerance;
  std::vector<cd> out(targets.size(), 0.0);
  for (size_t i = 0; i < targets.size(); ++i) {
    cd sum = 0;
    for (int e = 0; e < int(P.mesh.triangles.size()); ++e) {
      cd s[3], d[3];  // int G phi_a, int dG/dn_y phi_a over the element (BEM quadrature)
      bem_element_integrals(P, e, targets[i], k, -1, tol, s, d);
      for (int a = 0; a < 3; ++a) {
        const size_t id = p0 ? size_t(e) : size_t(P.mesh.triangles[size_t(e)][size_t(a)]);
        sum += data.pressure[id] * d[a] - to_dpdn * data.normal_velocity[id] * s[a];
      }
    }
    out[i] = sum;
  }
  return out;
}

}  // namespace metrobot::acoustics
