// BEM element quadrature (see bem_quadrature.hpp and bem.hpp): the fixed
// rules, Gauss-Legendre for the Duffy-transformed singular integrals, and the
// adaptive near-field subdivision.
#include "bem_quadrature.hpp"

#include <array>
#include <cmath>
#include <mutex>

namespace metrobot::acoustics {
namespace detail {

namespace {

RefRule barycentric_rule(const std::vector<std::array<double, 4>>& pts) {  // (l0, l1, l2, weight of area 1)
  RefRule r;
  for (const auto& p : pts) {
    r.u.push_back(p[1]);
    r.v.push_back(p[2]);
    r.w.push_back(0.5 * p[3]);
  }
  return r;
}

/// Gauss-Legendre nodes and weights on [0, 1].
void gauss_legendre01(int n, std::vector<double>& x, std::vector<double>& w) {
  x.resize(n);
  w.resize(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5));
    double dp = 1;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      if (n == 1) p1 = z, p0 = 1;
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    x[i] = 0.5 * (1 - z);
    w[i] = 1.0 / ((1 - z * z) * dp * dp);  // 2 / ((1 - z^2) P'^2) scaled by 1/2
  }
}

struct GaussCache {
  std::mutex m;
  std::vector<std::vector<double>> x, w;
  void get(int n, const double*& xs, const double*& ws) {
    std::lock_guard<std::mutex> lock(m);
    if ((int)x.size() <= n) {
      x.resize(n + 1);
      w.resize(n + 1);
    }
    if (x[n].empty()) gauss_legendre01(n, x[n], w[n]);
    xs = x[n].data();
    ws = w[n].data();
  }
};
GaussCache& gauss_cache() {
  static GaussCache c;
  return c;
}

}  // namespace

void gauss_rule01(int n, const double*& x, const double*& w) { gauss_cache().get(n, x, w); }

const RefRule& rule_deg1() {
  static const RefRule r = barycentric_rule({{1.0 / 3, 1.0 / 3, 1.0 / 3, 1.0}});
  return r;
}
const RefRule& rule_deg2() {
  static const RefRule r = barycentric_rule({{2.0 / 3, 1.0 / 6, 1.0 / 6, 1.0 / 3},
                                             {1.0 / 6, 2.0 / 3, 1.0 / 6, 1.0 / 3},
                                             {1.0 / 6, 1.0 / 6, 2.0 / 3, 1.0 / 3}});
  return r;
}
const RefRule& rule_deg5() {
  static const RefRule r = [] {
    const double s15 = std::sqrt(15.0);
    const double a1 = (6 - s15) / 21, b1 = (9 + 2 * s15) / 21, w1 = (155 - s15) / 1200;
    const double a2 = (6 + s15) / 21, b2 = (9 - 2 * s15) / 21, w2 = (155 + s15) / 1200;
    return barycentric_rule({{1.0 / 3, 1.0 / 3, 1.0 / 3, 9.0 / 40},
                             {b1, a1, a1, w1},
                             {a1, b1, a1, w1},
                             {a1, a1, b1, w1},
                             {b2, a2, a2, w2},
                             {a2, b2, a2, w2},
                             {a2, a2, b2, w2}});
  }();
  return r;
}

void make_rule(const BemProblem& P, int e, const RefRule& r, std::vector<BemQuadPoint>& out) {
  out.clear();
  for (size_t q = 0; q < r.w.size(); ++q) {
    BemQuadPoint p;
    double J;
    element_geo(P, e, r.u[q], r.v[q], p.y, p.n, J);
    p.w = r.w[q] * J;
    p.phi[0] = 1 - r.u[q] - r.v[q];
    p.phi[1] = r.u[q];
    p.phi[2] = r.v[q];
    out.push_back(p);
  }
}

/// Recursive subdivision of a parameter triangle until the far rule holds.
void integrate_adaptive(const BemProblem& P, int e, const double* a, const double* b, const double* c, double diam,
                        const Vec3& x, double k, double tol, int nphi, int depth, ElemIntegral& acc) {
  adaptive_with(P, e, a, b, c, diam, x, k, tol, depth, [&](const Vec3& y, const Vec3& n, double w, const double* phi) {
    kernel_point(x, y, n, w, phi, nphi, k, acc);
  });
}

/// Singular integral: x = x(p0) lies in element e. Split at p0, Duffy on each piece.
void integrate_singular(const BemProblem& P, int e, const double* p0, const Vec3& x, double k, int order, int nphi,
                        ElemIntegral& acc) {
  singular_with(P, e, p0, order, [&](const Vec3& y, const Vec3& n, double w, const double* phi) {
    kernel_point(x, y, n, w, phi, nphi, k, acc);
  });
}

/// Integral of element e against collocation point x. `p0` non-null: x = x_e(p0) (singular).
void integrate_element(const BemProblem& P, int e, const Vec3& x, const double* p0, double k, double tol,
                       int sing_order, int nphi, ElemIntegral& acc) {
  if (p0) {
    integrate_singular(P, e, p0, x, k, sing_order, nphi, acc);
    return;
  }
  const double d = P.element_diameter_m[e];
  const double q = (x - P.element_center_m[e]).norm() / d;
  const int deg = choose_far_rule(q, k * d, d / P.curvature_radius_m, tol);
  if (deg >= 0) {
    const auto& rule = deg == 1 ? P.rule1[e] : deg == 2 ? P.rule2[e] : P.rule5[e];
    for (const auto& qp : rule) kernel_point(x, qp.y, qp.n, qp.w, qp.phi, nphi, k, acc);
    return;
  }
  const double a[2] = {0, 0}, b[2] = {1, 0}, c[2] = {0, 1};
  integrate_adaptive(P, e, a, b, c, d, x, k, tol, nphi, 0, acc);
}

void collocation_integral(const BemProblem& P, int e, int i, int rule, double k, double tol, int singular_order,
                          ElemIntegral& acc) {
  const bool p0 = P.elements == ElementKind::P0;
  const int nphi = p0 ? 1 : 3;
  const Vec3& x = P.collocation_m[size_t(i)];
  if (rule == -2) {
    double pv[2] = {1.0 / 3, 1.0 / 3};
    if (!p0) {
      const auto& T = P.mesh.triangles[size_t(e)];
      for (int a = 0; a < 3; ++a)
        if (T[size_t(a)] == i) {
          pv[0] = a == 1 ? 1.0 : 0.0;
          pv[1] = a == 2 ? 1.0 : 0.0;
        }
    }
    integrate_singular(P, e, pv, x, k, singular_order, nphi, acc);
  } else if (rule > 0) {
    for (const auto& qp : rule == 2 ? P.rule2[size_t(e)] : P.rule5[size_t(e)])
      kernel_point(x, qp.y, qp.n, qp.w, qp.phi, nphi, k, acc);
  } else {
    const double a0[2] = {0, 0}, b0[2] = {1, 0}, c0[2] = {0, 1};
    integrate_adaptive(P, e, a0, b0, c0, P.element_diameter_m[size_t(e)], x, k, tol, nphi, 0, acc);
  }
}

}  // namespace detail

using namespace detail;

void bem_element_integrals(const BemProblem& P, int e, const Vec3& x, double k, int degree, double tol, cd s[3],
                           cd d[3]) {
  ElemIntegral acc;
  if (degree < 0) {
    integrate_element(P, e, x, nullptr, k, tol, 10, 3, acc);
  } else {
    const auto& rule = degree == 1 ? P.rule1[e] : degree == 2 ? P.rule2[e] : P.rule5[e];
    for (const auto& qp : rule) kernel_point(x, qp.y, qp.n, qp.w, qp.phi, 3, k, acc);
  }
  for (int a = 0; a < 3; ++a) {
    s[a] = acc.s[a];
    d[a] = acc.d[a];
  }
}

}  // namespace metrobot::acoustics
