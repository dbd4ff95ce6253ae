#include "metrobot/acoustics/holography.hpp"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/timing.hpp"

namespace metrobot::acoustics {
namespace {

BemSolveOptions solve_options(const HolographyOptions& o) {
  BemSolveOptions s;
  s.formulation = BemFormulation::Single;
  s.quadrature_tolerance = o.quadrature_tolerance;
  s.threads = o.threads;
  s.medium = o.medium;
  s.progress = false;
  return s;
}

BemSolution as_solution(const HolographyResult& r) {
  BemSolution s;
  s.formulation = BemFormulation::Single;
  s.frequency_hz = r.frequency_hz;
  s.wavenumber = r.wavenumber;
  s.density = r.density;
  return s;
}

/// T_ij = (S phi_j)(x_i).
Eigen::MatrixXcd transfer(const BemProblem& P, const std::vector<Vec3>& x, double k, double tol) {
  const bool p0 = P.elements == ElementKind::P0;
  Eigen::MatrixXcd T = Eigen::MatrixXcd::Zero(long(x.size()), P.unknowns());
  for (size_t i = 0; i < x.size(); ++i)
    for (int e = 0; e < int(P.mesh.triangles.size()); ++e) {
      cd s[3], d[3];
      bem_element_integrals(P, e, x[i], k, -1, tol, s, d);
      if (p0)
        T(long(i), e) += s[0] + s[1] + s[2];
      else
        for (int a = 0; a < 3; ++a) T(long(i), P.mesh.triangles[size_t(e)][size_t(a)]) += s[a];
    }
  return T;
}

/// du/dn at the collocation points: u there (single layer, continuous) and at
/// three points out along the normal; a cubic through the four values.
std::vector<cd> normal_derivative(const HolographyResult& r, const HolographyOptions& o) {
  const BemProblem& P = r.problem;
  const int n = P.unknowns();
  const BemSolveOptions so = solve_options(o);
  BemMatrix S, K;
  bem_assemble_operators(P, r.wavenumber, so, S, K);
  const Eigen::VectorXcd u0 = S * r.density;
  std::vector<double> h(static_cast<size_t>(n), 0.0);
  if (P.elements == ElementKind::P0) {
    for (int e = 0; e < n; ++e) h[size_t(e)] = P.element_diameter_m[size_t(e)];
  } else {
    for (int v = 0; v < n; ++v)
      for (int e : P.vertex_elements[size_t(v)]) h[size_t(v)] = std::max(h[size_t(v)], P.element_diameter_m[size_t(e)]);
  }
  const double frac[3] = {0.3, 0.6, 0.9};
  std::vector<Vec3> off;
  for (int m = 0; m < 3; ++m)
    for (int i = 0; i < n; ++i)
      off.push_back(P.collocation_m[size_t(i)] + frac[m] * h[size_t(i)] * P.collocation_normal[size_t(i)]);
  const std::vector<cd> u = bem_predict(P, as_solution(r), off, so);
  // Derivative at 0 of the cubic through (0, u0), (a, u1), (2a, u2), (3a, u3):
  // (-11 u0 + 18 u1 - 9 u2 + 2 u3) / (6 a).
  std::vector<cd> dudn(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double a = frac[0] * h[size_t(i)];
    dudn[size_t(i)] = (-11.0 * u0(i) + 18.0 * u[size_t(i)] - 9.0 * u[size_t(n + i)] + 2.0 * u[size_t(2 * n + i)]) /
                      (6.0 * a);
  }
  return dudn;
}

}  // namespace

void HolographyOptions::validate() const {
  if (!(std::isfinite(quadrature_tolerance) && quadrature_tolerance > 0 && quadrature_tolerance < 1))
    throw InputError("", 0, "quadrature_tolerance", "must be in (0, 1)", fmt::format("{}", quadrature_tolerance));
  if (threads < 1) throw InputError("", 0, "threads", "must be at least 1", fmt::format("{}", threads));
  medium.validate();
}

HolographyResult holography_fit(const TriMesh& surface, const std::vector<Vec3>& points, const std::vector<cd>& p,
                                double f, const HolographyOptions& o, const std::string& source) {
  o.validate();
  const auto t0 = std::chrono::steady_clock::now();
  if (points.size() != p.size() || points.empty())
    throw InputError(source, 0, "pressures", fmt::format("{} points but {} pressures", points.size(), p.size()));
  if (!(std::isfinite(f) && f > 0)) throw InputError(source, 0, "frequency_hz", "must be positive", fmt::format("{}", f));
  HolographyResult r;
  r.problem = bem_problem(surface, o.surface, source);
  for (size_t i = 0; i < points.size(); ++i)
    if (inside_closed_mesh(r.problem.mesh, points[i]))
      throw InputError(source, 0, fmt::format("points[{}]", i),
                       fmt::format("measurement point ({:.4f}, {:.4f}, {:.4f}) m lies inside the object's surface",
                                   points[i].x(), points[i].y(), points[i].z()));
  r.frequency_hz = f;
  r.wavenumber = o.medium.wavenumber(f);
  const Eigen::MatrixXcd T = transfer(r.problem, points, r.wavenumber, o.quadrature_tolerance);
  const Eigen::VectorXcd b = Eigen::Map<const Eigen::VectorXcd>(p.data(), long(p.size()));
  r.fit = solve_tikhonov(T, b, o.regularisation);
  r.density = r.fit.x;
  const std::vector<cd> dudn = normal_derivative(r, o);
  const double w = 2.0 * M_PI * f;
  r.normal_velocity.resize(dudn.size());
  for (size_t i = 0; i < dudn.size(); ++i) r.normal_velocity[i] = cd(0, 1.0 / (w * o.medium.density_kg_m3)) * dudn[i];
  r.time_s = seconds_since(t0);
  return r;
}

std::vector<cd> holography_predict(const HolographyResult& r, const std::vector<Vec3>& targets,
                                   const HolographyOptions& o) {
  return bem_predict(r.problem, as_solution(r), targets, solve_options(o));
}

}  // namespace metrobot::acoustics
