#include "metrobot/acoustics/kirchhoff.hpp"

#include <array>
#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"

namespace metrobot::acoustics {
namespace {

// Dunavant degree 5: barycentric (a, b, b) and permutations, weights sum to 1.
struct Rule {
  std::vector<std::array<double, 3>> bary;
  std::vector<double> w;
};

Rule dunavant5() {
  Rule r;
  r.bary.push_back({1.0 / 3, 1.0 / 3, 1.0 / 3});
  r.w.push_back(0.225);
  const double a1 = 0.059715871789770, b1 = 0.470142064105115, w1 = 0.132394152788506;
  const double a2 = 0.797426985353087, b2 = 0.101286507323456, w2 = 0.125939180544827;
  for (const auto& [a, b, w] : {std::array<double, 3>{a1, b1, w1}, std::array<double, 3>{a2, b2, w2}}) {
    r.bary.push_back({a, b, b});
    r.bary.push_back({b, a, b});
    r.bary.push_back({b, b, a});
    for (int i = 0; i < 3; ++i) r.w.push_back(w);
  }
  return r;
}

struct Tri {
  Vec3 x[3];
  cd p[3], dpdn[3];  // at the corners (equal for P0)
};

void check_surface(const TriMesh& m, const SurfaceField& d, const std::string& source) {
  if (!is_closed_oriented(m))
    throw InputError(source, 0, "mesh", "the Kirchhoff-Helmholtz integral needs a closed, consistently oriented surface");
  if (!(enclosed_volume(m) > 0))
    throw InputError(source, 0, "mesh", "the surface's normals point inwards (it must be outward-wound)");
  const size_t n = d.kind == ElementKind::P0 ? m.triangles.size() : m.vertices_m.size();
  if (d.pressure.size() != n || d.normal_velocity.size() != n)
    throw InputError(source, 0, "pressure", fmt::format("{} pressures and {} velocities for {} {} elements",
                                                        d.pressure.size(), d.normal_velocity.size(), n, to_string(d.kind)));
}

cd integrate(const Tri& t, const Vec3& x, double k, const Rule& rule, int depth) {
  const Vec3 e1 = t.x[1] - t.x[0], e2 = t.x[2] - t.x[0];
  const Vec3 cr = e1.cross(e2);
  const double area = 0.5 * cr.norm();
  const Vec3 n = cr.normalized();
  const Vec3 c = (t.x[0] + t.x[1] + t.x[2]) / 3.0;
  const double edge = std::max({e1.norm(), e2.norm(), (t.x[2] - t.x[1]).norm()});
  if (depth < 4 && (x - c).norm() < 3 * edge) {  // split into four
    Vec3 m[3];
    cd pm[3], qm[3];
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      m[i] = 0.5 * (t.x[i] + t.x[j]);
      pm[i] = 0.5 * (t.p[i] + t.p[j]);
      qm[i] = 0.5 * (t.dpdn[i] + t.dpdn[j]);
    }
    const Tri parts[4] = {{{t.x[0], m[0], m[2]}, {t.p[0], pm[0], pm[2]}, {t.dpdn[0], qm[0], qm[2]}},
                          {{m[0], t.x[1], m[1]}, {pm[0], t.p[1], pm[1]}, {qm[0], t.dpdn[1], qm[1]}},
                          {{m[2], m[1], t.x[2]}, {pm[2], pm[1], t.p[2]}, {qm[2], qm[1], t.dpdn[2]}},
                          {{m[0], m[1], m[2]}, {pm[0], pm[1], pm[2]}, {qm[0], qm[1], qm[2]}}};
    cd s = 0;
    for (const Tri& p : parts) s += integrate(p, x, k, rule, depth + 1);
    return s;
  }
  cd s = 0;
  for (size_t q = 0; q < rule.w.size(); ++q) {
    const auto& b = rule.bary[q];
    const Vec3 y = b[0] * t.x[0] + b[1] * t.x[1] + b[2] * t.x[2];
    const cd p = b[0] * t.p[0] + b[1] * t.p[1] + b[2] * t.p[2];
    const cd dpdn = b[0] * t.dpdn[0] + b[1] * t.dpdn[1] + b[2] * t.dpdn[2];
    const Vec3 R = x - y;
    const double r = R.norm();
    const cd G = std::exp(cd(0, -k * r)) / (4.0 * M_PI * r);
    const cd dG = cd(1.0, k * r) * G * R.dot(n) / (r * r);
    s += rule.w[q] * (p * dG - G * dpdn);
  }
  return s * area;
}

}  // namespace

std::vector<cd> kirchhoff_helmholtz(const TriMesh& surface, const SurfaceField& data, double f, const Medium& medium,
                                    const std::vector<Vec3>& targets, const std::string& source) {
  medium.validate();
  check_surface(surface, data, source);
  if (!(std::isfinite(f) && f > 0)) throw InputError(source, 0, "frequency_hz", "must be positive", fmt::format("{}", f));
  const double k = medium.wavenumber(f);
  const cd to_dpdn(0, -2.0 * M_PI * f * medium.density_kg_m3);  // dP/dn = -i w rho V_n
  std::vector<Tri> tris;
  for (size_t e = 0; e < surface.triangles.size(); ++e) {
    const auto& t = surface.triangles[e];
    Tri tri;
    for (int c = 0; c < 3; ++c) {
      tri.x[c] = surface.vertices_m[size_t(t[size_t(c)])];
      const size_t id = data.kind == ElementKind::P0 ? e : size_t(t[size_t(c)]);
      tri.p[c] = data.pressure[id];
      tri.dpdn[c] = to_dpdn * data.normal_velocity[id];
    }
    tris.push_back(tri);
  }
  const Rule rule = dunavant5();
  std::vector<cd> out(targets.size(), 0.0);
  for (long i = 0; i < long(targets.size()); ++i) {
    cd s = 0;
    for (const Tri& t : tris) s += integrate(t, targets[size_t(i)], k, rule, 0);
    out[size_t(i)] = s;
  }
  return out;
}

}  // namespace metrobot::acoustics
