#pragma once
// Private to the acoustics module: the element quadrature of the BEM
// (bem.hpp, "Quadrature"): fixed rules on the reference triangle, the point
// kernel, the far-rule error model, singular (Duffy) and near (adaptive
// subdivision) integration of one element against a point.
#include <cmath>
#include <vector>

#include "metrobot/acoustics/bem.hpp"

namespace metrobot::acoustics::detail {

constexpr double kInv4Pi = 1.0 / (4.0 * M_PI);

/// Rule on the reference triangle {u, v >= 0, u + v <= 1}; weights sum to 1/2.
struct RefRule {
  std::vector<double> u, v, w;
};

const RefRule& rule_deg1();
const RefRule& rule_deg2();
/// Radon's 7-point degree-5 rule.
const RefRule& rule_deg5();

/// Accumulated integrals of one element against the hats: s = int G phi_a, d = int dG/dn_y phi_a.
struct ElemIntegral {
  cd s[3] = {0, 0, 0};
  cd d[3] = {0, 0, 0};
  long evals = 0;
};

/// Adds one quadrature point. nphi = 1: constant density (P0), the hats are ignored.
inline void kernel_point(const Vec3& x, const Vec3& y, const Vec3& n, double w, const double* phi, int nphi, double k,
                         ElemIntegral& acc) {
  const double dx = x.x() - y.x(), dy = x.y() - y.y(), dz = x.z() - y.z();
  const double R2 = dx * dx + dy * dy + dz * dz;
  const double R = std::sqrt(R2);
  const double invR = 1.0 / R;
  double sn, cs;
  ::sincos(k * R, &sn, &cs);
  const double g = w * kInv4Pi * invR;
  const double gr = g * cs, gi = -g * sn;  // w e^{-ikR}/(4 pi R)
  const double dn = (dx * n.x() + dy * n.y() + dz * n.z()) * invR * invR;
  const double dnk = dn * k * R;
  // (gr + i gi)(dn + i dnk): w e^{-ikR}(1 + ikR)(x-y).n/(4 pi R^3); real arithmetic (no __muldc3)
  const double dr = gr * dn - gi * dnk, di = gr * dnk + gi * dn;
  if (nphi == 1) {
    acc.s[0] += cd(gr, gi);
    acc.d[0] += cd(dr, di);
  } else {
    for (int a = 0; a < nphi; ++a) {
      acc.s[a] += cd(gr * phi[a], gi * phi[a]);
      acc.d[a] += cd(dr * phi[a], di * phi[a]);
    }
  }
  ++acc.evals;
}

/// Estimated relative error of the degree-1, 2 and 5 rules on a piece of
/// diameter d at distance rho = q d from the point, wavenumber k, curvature
/// radius Rc (the Jacobian and the hats vary over a curved piece). Fitted
/// (conservatively) to measured errors against adaptive references on sphere
/// elements over q in [1.5, 40], k d in [0.05, 1.5] (tests/acoustics/test_bem.cpp
/// checks that the estimate bounds the error).
inline double rule_error(int p, double q, double kd, double dR) {
  const double q2 = q * q, kd2 = kd * kd, dR2 = dR * dR;
  if (p == 1) return 0.15 / q2 + 0.15 * dR2 + 0.05 * kd2;
  if (p == 2) return 0.01 / q2 + 1e-3 * dR2 + 1e-3 * kd2;
  return 3e-4 / (q2 * q2) + 1.5e-5 * dR2 + 8e-6 * kd2 * kd;
}

/// Degree of the cheapest far rule meeting tol, or -1 (too close: subdivide).
inline int choose_far_rule(double q, double kd, double dR, double tol) {
  if (q < 1.5) return -1;
  if (rule_error(1, q, kd, dR) < tol) return 1;
  if (rule_error(2, q, kd, dR) < tol) return 2;
  if (rule_error(5, q, kd, dR) < tol) return 5;
  return -1;
}

/// Geometry at one parameter point: position, unit normal, Jacobian.
inline void element_geo(const BemProblem& P, int e, double u, double v, Vec3& x, Vec3& n, double& J) {
  Vec3 xu, xv;
  bem_element_point(P, e, u, v, x, xu, xv);
  const Vec3 c = xu.cross(xv);
  J = c.norm();
  n = c / J;
}

/// Gauss-Legendre nodes and weights on [0, 1] with n points (cached, thread-safe).
void gauss_rule01(int n, const double*& x, const double*& w);

/// The quadrature of the functions below with any kernel: `point(y, n, w,
/// phi)` receives each quadrature point of the element (position, unit
/// normal, weight times Jacobian, the three hats at it).
/// Rule `r` on the parameter sub-triangle (a, b, c) of element e.
template <class Point>
void param_tri_with(const BemProblem& P, int e, const double* a, const double* b, const double* c, const RefRule& r,
                    Point&& point) {
  const double e1u = b[0] - a[0], e1v = b[1] - a[1], e2u = c[0] - a[0], e2v = c[1] - a[1];
  const double area2 = std::abs(e1u * e2v - e1v * e2u);
  for (size_t q = 0; q < r.w.size(); ++q) {
    const double u = a[0] + r.u[q] * e1u + r.v[q] * e2u, v = a[1] + r.u[q] * e1v + r.v[q] * e2v;
    Vec3 y, n;
    double J;
    element_geo(P, e, u, v, y, n, J);
    const double phi[3] = {1 - u - v, u, v};
    point(y, n, r.w[q] * area2 * J, phi);
  }
}
/// Recursive 4-way subdivision of (a, b, c) until the far rule for a piece
/// at x holds to `tol` (depth at most 12).
template <class Point>
void adaptive_with(const BemProblem& P, int e, const double* a, const double* b, const double* c, double diam,
                   const Vec3& x, double k, double tol, int depth, Point&& point) {
  const double m[2] = {(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3};
  Vec3 y, n;
  double J;
  element_geo(P, e, m[0], m[1], y, n, J);
  const int deg = choose_far_rule((x - y).norm() / diam, k * diam, diam / P.curvature_radius_m, tol);
  if (deg >= 0 || depth >= 12) {
    param_tri_with(P, e, a, b, c, deg == 1 ? rule_deg1() : deg == 2 ? rule_deg2() : rule_deg5(), point);
    return;
  }
  const double ab[2] = {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])};
  const double bc[2] = {0.5 * (b[0] + c[0]), 0.5 * (b[1] + c[1])};
  const double ca[2] = {0.5 * (c[0] + a[0]), 0.5 * (c[1] + a[1])};
  const double h = 0.5 * diam;
  adaptive_with(P, e, a, ab, ca, h, x, k, tol, depth + 1, point);
  adaptive_with(P, e, ab, b, bc, h, x, k, tol, depth + 1, point);
  adaptive_with(P, e, ca, bc, c, h, x, k, tol, depth + 1, point);
  adaptive_with(P, e, ab, bc, ca, h, x, k, tol, depth + 1, point);
}
/// Duffy quadrature about the parameter point p0 of element e (the
/// triangle split at p0, each piece's 1/R singularity cancelled by the
/// transform's Jacobian), `order` Gauss points per direction.
template <class Point>
void singular_with(const BemProblem& P, int e, const double* p0, int order, Point&& point) {
  const double* gx;
  const double* gw;
  gauss_rule01(order, gx, gw);
  const double corners[3][2] = {{0, 0}, {1, 0}, {0, 1}};
  for (int s = 0; s < 3; ++s) {
    const double* A = corners[s];
    const double* B = corners[(s + 1) % 3];
    const double au = A[0] - p0[0], av = A[1] - p0[1], bu = B[0] - A[0], bv = B[1] - A[1];
    const double det = std::abs(au * bv - av * bu);
    if (det < 1e-14) continue;  // p0 on this edge (P1: a vertex)
    for (int i = 0; i < order; ++i) {
      const double sr = gx[i];
      for (int j = 0; j < order; ++j) {
        const double t = gx[j];
        const double u = p0[0] + sr * (au + t * bu), v = p0[1] + sr * (av + t * bv);
        Vec3 y, n;
        double J;
        element_geo(P, e, u, v, y, n, J);
        const double phi[3] = {1 - u - v, u, v};
        point(y, n, gw[i] * gw[j] * sr * det * J, phi);
      }
    }
  }
}

/// Per-element far rule `r` mapped onto element e (weights include the Jacobian).
void make_rule(const BemProblem& P, int e, const RefRule& r, std::vector<BemQuadPoint>& out);
/// Recursive subdivision of a parameter triangle (a, b, c) of element e until the far rule holds.
void integrate_adaptive(const BemProblem& P, int e, const double* a, const double* b, const double* c, double diam,
                        const Vec3& x, double k, double tol, int nphi, int depth, ElemIntegral& acc);
/// Singular integral: x = x(p0) lies in element e. Split at p0, Duffy on each piece.
void integrate_singular(const BemProblem& P, int e, const double* p0, const Vec3& x, double k, int order, int nphi,
                        ElemIntegral& acc);
/// Integral of element e against point x: `p0` non-null: x = x_e(p0) (singular); else far rule or adaptive.
void integrate_element(const BemProblem& P, int e, const Vec3& x, const double* p0, double k, double tol,
                       int sing_order, int nphi, ElemIntegral& acc);

/// The integration of element e against collocation point i that the
/// assembly uses: -2 singular (P0: e == i; P1: e around vertex i), a far rule
/// of degree 2 or 5 (a degree-1 choice is done as 2, as the vectorised pass
/// does), or -1 adaptive.
inline int collocation_rule(const BemProblem& P, int e, int i, double k, double tol) {
  if (P.elements == ElementKind::P0
          ? e == i
          : (P.mesh.triangles[e][0] == i || P.mesh.triangles[e][1] == i || P.mesh.triangles[e][2] == i))
    return -2;
  const double d = P.element_diameter_m[e];
  const int r =
      choose_far_rule((P.collocation_m[i] - P.element_center_m[e]).norm() / d, k * d, d / P.curvature_radius_m, tol);
  return r == 1 ? 2 : r;
}
/// Element e against collocation point i by `rule` (collocation_rule's).
void collocation_integral(const BemProblem& P, int e, int i, int rule, double k, double tol, int singular_order,
                          ElemIntegral& acc);

}  // namespace metrobot::acoustics::detail
