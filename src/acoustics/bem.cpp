// Indirect BEM (single and combined layer), collocation with P0 / P1
// elements on exact-sphere, PN-curved or flat triangles. See bem.hpp for the
// equations and conventions (p(t) = Re{P e^{+i w t}}, G = e^{-ikr}/(4 pi r)).
#include "metrobot/acoustics/bem.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <numeric>
#include <thread>

#include <immintrin.h>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/progress.hpp"

namespace metrobot::acoustics {

namespace {

constexpr double kInv4Pi = 1.0 / (4.0 * M_PI);

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Rule on the reference triangle {u, v >= 0, u + v <= 1}; weights sum to 1/2.
struct RefRule {
  std::vector<double> u, v, w;
};

RefRule barycentric_rule(const std::vector<std::array<double, 4>>& pts) {  // (l0, l1, l2, weight of area 1)
  RefRule r;
  for (const auto& p : pts) {
    r.u.push_back(p[1]);
    r.v.push_back(p[2]);
    r.w.push_back(0.5 * p[3]);
  }
  return r;
}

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
// Radon's 7-point degree-5 rule.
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

// ---- vectorised far-field kernel ----
// Per point i: (gr, gi) = w e^{-ikR}/(4 pi R), (dr, di) = w e^{-ikR}(1 + ikR)(x-y).n/(4 pi R^3).
#define MB_BEM_BATCH_ARGS                                                                                   \
  double x0, double x1, double x2, double k, const double* __restrict Y, const double* __restrict Yy,     \
      const double* __restrict Yz, const double* __restrict NX, const double* __restrict NY,              \
      const double* __restrict NZ, const double* __restrict W, int i0, int m, double* __restrict gr,        \
      double* __restrict gi, double* __restrict dr, double* __restrict di

void batch_kernel_generic(MB_BEM_BATCH_ARGS) {
  for (int i = i0; i < m; ++i) {
    const double dx = x0 - Y[i], dy = x1 - Yy[i], dz = x2 - Yz[i];
    const double R = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double invR = 1.0 / R, t = k * R;
    double sv, cv;
    ::sincos(t, &sv, &cv);
    const double g = W[i] * kInv4Pi * invR;
    const double a = g * cv, b = -g * sv;
    const double dn = (dx * NX[i] + dy * NY[i] + dz * NZ[i]) * invR * invR, dnk = dn * t;
    gr[i] = a;
    gi[i] = b;
    dr[i] = a * dn - b * dnk;
    di[i] = a * dnk + b * dn;
  }
}

// AVX2 + FMA, 4 points at a time. sin / cos of t = kR >= 0: Cody-Waite reduction
// by pi/2 (Cephes constants: the products are exact for quadrant numbers below
// 2^29), Taylor polynomials on |r| <= pi/4 (truncation below 1e-15), quadrant by
// blends. Checked against std::sin / std::cos through the tests' BEM results.
__attribute__((target("avx2,fma"))) void batch_kernel_avx2(MB_BEM_BATCH_ARGS) {
  const __m256d vx0 = _mm256_set1_pd(x0), vx1 = _mm256_set1_pd(x1), vx2 = _mm256_set1_pd(x2), vk = _mm256_set1_pd(k);
  const __m256d one = _mm256_set1_pd(1.0), two_pi = _mm256_set1_pd(0.63661977236758134308);
  const __m256d c1 = _mm256_set1_pd(1.5707962512969971), c2 = _mm256_set1_pd(7.5497894158615964e-8),
                c3 = _mm256_set1_pd(5.3903028581581190e-15);
  const __m256d sign = _mm256_set1_pd(-0.0), quarter = _mm256_set1_pd(0.25), four = _mm256_set1_pd(4.0);
  const __m256d q1 = _mm256_set1_pd(1.0), q2 = _mm256_set1_pd(2.0), q3 = _mm256_set1_pd(3.0);
  const __m256d inv4pi = _mm256_set1_pd(kInv4Pi);
  int i = i0;
  for (; i + 4 <= m; i += 4) {
    const __m256d dx = _mm256_sub_pd(vx0, _mm256_loadu_pd(Y + i));
    const __m256d dy = _mm256_sub_pd(vx1, _mm256_loadu_pd(Yy + i));
    const __m256d dz = _mm256_sub_pd(vx2, _mm256_loadu_pd(Yz + i));
    const __m256d R2 = _mm256_fmadd_pd(dx, dx, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dz, dz)));
    const __m256d R = _mm256_sqrt_pd(R2);
    const __m256d invR = _mm256_div_pd(one, R);
    const __m256d t = _mm256_mul_pd(vk, R);
    const __m256d jq = _mm256_round_pd(_mm256_mul_pd(t, two_pi), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    __m256d r = _mm256_fnmadd_pd(jq, c1, t);
    r = _mm256_fnmadd_pd(jq, c2, r);
    r = _mm256_fnmadd_pd(jq, c3, r);
    const __m256d r2 = _mm256_mul_pd(r, r);
    __m256d ps = _mm256_set1_pd(-1.0 / 1307674368000.0);
    ps = _mm256_fmadd_pd(ps, r2, _mm256_set1_pd(1.0 / 6227020800.0));
    ps = _mm256_fmadd_pd(ps, r2, _mm256_set1_pd(-1.0 / 39916800.0));
    ps = _mm256_fmadd_pd(ps, r2, _mm256_set1_pd(1.0 / 362880.0));
    ps = _mm256_fmadd_pd(ps, r2, _mm256_set1_pd(-1.0 / 5040.0));
    ps = _mm256_fmadd_pd(ps, r2, _mm256_set1_pd(1.0 / 120.0));
    ps = _mm256_fmadd_pd(ps, r2, _mm256_set1_pd(-1.0 / 6.0));
    const __m256d sp = _mm256_fmadd_pd(_mm256_mul_pd(ps, r2), r, r);
    __m256d pc = _mm256_set1_pd(1.0 / 20922789888000.0);
    pc = _mm256_fmadd_pd(pc, r2, _mm256_set1_pd(-1.0 / 87178291200.0));
    pc = _mm256_fmadd_pd(pc, r2, _mm256_set1_pd(1.0 / 479001600.0));
    pc = _mm256_fmadd_pd(pc, r2, _mm256_set1_pd(-1.0 / 3628800.0));
    pc = _mm256_fmadd_pd(pc, r2, _mm256_set1_pd(1.0 / 40320.0));
    pc = _mm256_fmadd_pd(pc, r2, _mm256_set1_pd(-1.0 / 720.0));
    pc = _mm256_fmadd_pd(pc, r2, _mm256_set1_pd(1.0 / 24.0));
    pc = _mm256_fmadd_pd(pc, r2, _mm256_set1_pd(-0.5));
    const __m256d cp = _mm256_fmadd_pd(pc, r2, one);
    const __m256d qd = _mm256_fnmadd_pd(four, _mm256_floor_pd(_mm256_mul_pd(jq, quarter)), jq);
    const __m256d is1 = _mm256_cmp_pd(qd, q1, _CMP_EQ_OQ), is2 = _mm256_cmp_pd(qd, q2, _CMP_EQ_OQ),
                  is3 = _mm256_cmp_pd(qd, q3, _CMP_EQ_OQ);
    const __m256d odd = _mm256_or_pd(is1, is3);
    __m256d sv = _mm256_blendv_pd(sp, cp, odd), cv = _mm256_blendv_pd(cp, sp, odd);
    sv = _mm256_xor_pd(sv, _mm256_and_pd(_mm256_or_pd(is2, is3), sign));
    cv = _mm256_xor_pd(cv, _mm256_and_pd(_mm256_or_pd(is1, is2), sign));
    const __m256d g = _mm256_mul_pd(_mm256_mul_pd(_mm256_loadu_pd(W + i), inv4pi), invR);
    const __m256d a = _mm256_mul_pd(g, cv), b = _mm256_xor_pd(_mm256_mul_pd(g, sv), sign);
    const __m256d dot = _mm256_fmadd_pd(dx, _mm256_loadu_pd(NX + i),
                                        _mm256_fmadd_pd(dy, _mm256_loadu_pd(NY + i),
                                                        _mm256_mul_pd(dz, _mm256_loadu_pd(NZ + i))));
    const __m256d dn = _mm256_mul_pd(dot, _mm256_mul_pd(invR, invR)), dnk = _mm256_mul_pd(dn, t);
    _mm256_storeu_pd(gr + i, a);
    _mm256_storeu_pd(gi + i, b);
    _mm256_storeu_pd(dr + i, _mm256_fmsub_pd(a, dn, _mm256_mul_pd(b, dnk)));
    _mm256_storeu_pd(di + i, _mm256_fmadd_pd(a, dnk, _mm256_mul_pd(b, dn)));
  }
  batch_kernel_generic(x0, x1, x2, k, Y, Yy, Yz, NX, NY, NZ, W, i, m, gr, gi, dr, di);
}

void batch_kernel(MB_BEM_BATCH_ARGS) {
  static const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (avx2)
    batch_kernel_avx2(x0, x1, x2, k, Y, Yy, Yz, NX, NY, NZ, W, i0, m, gr, gi, dr, di);
  else
    batch_kernel_generic(x0, x1, x2, k, Y, Yy, Yz, NX, NY, NZ, W, i0, m, gr, gi, dr, di);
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

}  // namespace

BemGeometry parse_bem_geometry(const std::string& text, const std::string& field) {
  const std::string t = lower(text);
  if (t == "auto") return BemGeometry::Auto;
  if (t == "sphere") return BemGeometry::Sphere;
  if (t == "curved" || t == "pn") return BemGeometry::Curved;
  if (t == "flat") return BemGeometry::Flat;
  throw InputError("", 0, field, "expected auto, sphere, curved or flat", text);
}

const char* to_string(BemGeometry g) {
  switch (g) {
    case BemGeometry::Auto: return "auto";
    case BemGeometry::Sphere: return "sphere";
    case BemGeometry::Curved: return "curved";
    case BemGeometry::Flat: return "flat";
  }
  return "?";
}

void bem_element_point(const BemProblem& P, int e, double u, double v, Vec3& x, Vec3& x_u, Vec3& x_v) {
  const auto& T = P.mesh.triangles[e];
  const Vec3& p0 = P.mesh.vertices_m[T[0]];
  const Vec3 e1 = P.mesh.vertices_m[T[1]] - p0, e2 = P.mesh.vertices_m[T[2]] - p0;
  switch (P.geometry) {
    case BemGeometry::Sphere: {
      const Vec3 f = p0 + u * e1 + v * e2 - P.sphere_center_m;
      const double L = f.norm();
      const Vec3 fh = f / L;
      const double s = P.sphere_radius_m / L;
      x = P.sphere_center_m + P.sphere_radius_m * fh;
      x_u = s * (e1 - fh * fh.dot(e1));
      x_v = s * (e2 - fh * fh.dot(e2));
      return;
    }
    case BemGeometry::Curved: {
      const auto& b = P.pn_control[e];
      // b300, b030, b003, b210, b120, b021, b012, b102, b201, b111; w = 1 - u - v weights b300.
      const double w = 1 - u - v;
      x = b[0] * (w * w * w) + b[1] * (u * u * u) + b[2] * (v * v * v) + b[3] * (3 * w * w * u) +
          b[4] * (3 * w * u * u) + b[5] * (3 * u * u * v) + b[6] * (3 * u * v * v) + b[7] * (3 * w * v * v) +
          b[8] * (3 * w * w * v) + b[9] * (6 * w * u * v);
      const Vec3 dw = b[0] * (3 * w * w) + b[3] * (6 * w * u) + b[4] * (3 * u * u) + b[8] * (6 * w * v) +
                      b[7] * (3 * v * v) + b[9] * (6 * u * v);
      const Vec3 du = b[1] * (3 * u * u) + b[3] * (3 * w * w) + b[4] * (6 * w * u) + b[5] * (6 * u * v) +
                      b[6] * (3 * v * v) + b[9] * (6 * w * v);
      const Vec3 dv = b[2] * (3 * v * v) + b[8] * (3 * w * w) + b[5] * (3 * u * u) + b[7] * (6 * w * v) +
                      b[6] * (6 * u * v) + b[9] * (6 * w * u);
      x_u = du - dw;
      x_v = dv - dw;
      return;
    }
    case BemGeometry::Flat:
    case BemGeometry::Auto:
      x = p0 + u * e1 + v * e2;
      x_u = e1;
      x_v = e2;
      return;
  }
}

namespace {

/// Geometry at one parameter point: position, unit normal, Jacobian.
inline void element_geo(const BemProblem& P, int e, double u, double v, Vec3& x, Vec3& n, double& J) {
  Vec3 xu, xv;
  bem_element_point(P, e, u, v, x, xu, xv);
  const Vec3 c = xu.cross(xv);
  J = c.norm();
  n = c / J;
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

/// Rule on a parameter sub-triangle (a, b, c) of element e, evaluated on the fly.
void integrate_param_tri(const BemProblem& P, int e, const double* a, const double* b, const double* c,
                         const RefRule& r, const Vec3& x, double k, int nphi, ElemIntegral& acc) {
  const double e1u = b[0] - a[0], e1v = b[1] - a[1], e2u = c[0] - a[0], e2v = c[1] - a[1];
  const double area2 = std::abs(e1u * e2v - e1v * e2u);
  for (size_t q = 0; q < r.w.size(); ++q) {
    const double u = a[0] + r.u[q] * e1u + r.v[q] * e2u, v = a[1] + r.u[q] * e1v + r.v[q] * e2v;
    Vec3 y, n;
    double J;
    element_geo(P, e, u, v, y, n, J);
    const double phi[3] = {1 - u - v, u, v};
    kernel_point(x, y, n, r.w[q] * area2 * J, phi, nphi, k, acc);
  }
}

/// Recursive subdivision of a parameter triangle until the far rule holds.
void integrate_adaptive(const BemProblem& P, int e, const double* a, const double* b, const double* c, double diam,
                        const Vec3& x, double k, double tol, int nphi, int depth, ElemIntegral& acc) {
  const double m[2] = {(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3};
  Vec3 y, n;
  double J;
  element_geo(P, e, m[0], m[1], y, n, J);
  const double q = (x - y).norm() / diam;
  const int deg = choose_far_rule(q, k * diam, diam / P.curvature_radius_m, tol);
  if (deg >= 0 || depth >= 12) {
    const RefRule& r = deg == 1 ? rule_deg1() : deg == 2 ? rule_deg2() : rule_deg5();
    integrate_param_tri(P, e, a, b, c, r, x, k, nphi, acc);
    return;
  }
  const double ab[2] = {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])};
  const double bc[2] = {0.5 * (b[0] + c[0]), 0.5 * (b[1] + c[1])};
  const double ca[2] = {0.5 * (c[0] + a[0]), 0.5 * (c[1] + a[1])};
  const double h = 0.5 * diam;
  integrate_adaptive(P, e, a, ab, ca, h, x, k, tol, nphi, depth + 1, acc);
  integrate_adaptive(P, e, ab, b, bc, h, x, k, tol, nphi, depth + 1, acc);
  integrate_adaptive(P, e, ca, bc, c, h, x, k, tol, nphi, depth + 1, acc);
  integrate_adaptive(P, e, ab, bc, ca, h, x, k, tol, nphi, depth + 1, acc);
}

/// Singular integral: x = x(p0) lies in element e. Split at p0, Duffy on each piece.
void integrate_singular(const BemProblem& P, int e, const double* p0, const Vec3& x, double k, int order, int nphi,
                        ElemIntegral& acc) {
  const double* gx;
  const double* gw;
  gauss_cache().get(order, gx, gw);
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
        kernel_point(x, y, n, gw[i] * gw[j] * sr * det * J, phi, nphi, k, acc);
      }
    }
  }
}

/// Integral of element e against collocation point x. `p0` non-null: x = x_e(p0) (singular).
void integrate_element(const BemProblem& P, int e, const Vec3& x, const double* p0, double k, double tol, int sing_order,
                       int nphi, ElemIntegral& acc) {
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

}  // namespace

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

namespace {

template <class RowFn>
void parallel_rows(int n, int threads, const RowFn& fn, Progress* progress) {
  std::atomic<int> next{0}, done{0};
  const int chunk = std::max(1, std::min(64, n / (threads * 16) + 1));
  auto worker = [&](int tid) {
    for (;;) {
      const int r0 = next.fetch_add(chunk);
      if (r0 >= n) break;
      const int r1 = std::min(n, r0 + chunk);
      for (int r = r0; r < r1; ++r) fn(r, tid);
      done.fetch_add(r1 - r0);
      if (tid == 0 && progress) progress->update(done.load());
    }
  };
  threads = std::max(1, threads);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& th : pool) th.join();
}

}  // namespace

BemProblem bem_problem(const TriMesh& mesh, const BemProblemOptions& o, const std::string& source) {
  check_mesh(mesh, source);
  BemProblem P;
  P.mesh = mesh;
  P.elements = o.elements;
  Vec3 c;
  double R = 0;
  const bool sphere = fit_sphere(mesh.vertices_m, c, R);
  P.geometry = o.geometry;
  if (P.geometry == BemGeometry::Auto) P.geometry = sphere ? BemGeometry::Sphere : BemGeometry::Curved;
  if (P.geometry == BemGeometry::Sphere) {
    if (!sphere)
      throw InputError(source, 0, "--geometry", "the mesh vertices do not lie on a sphere (relative 1e-6)", "sphere");
    P.sphere_center_m = c;
    P.sphere_radius_m = R;
  }
  const int nv = static_cast<int>(mesh.vertices_m.size()), ne = static_cast<int>(mesh.triangles.size());
  // Vertex normals: area-weighted (radial on a sphere).
  P.vertex_normals.assign(nv, Vec3::Zero());
  P.vertex_elements.assign(nv, {});
  for (int e = 0; e < ne; ++e) {
    const auto& T = mesh.triangles[e];
    const Vec3 a = (mesh.vertices_m[T[1]] - mesh.vertices_m[T[0]]).cross(mesh.vertices_m[T[2]] - mesh.vertices_m[T[0]]);
    for (int q = 0; q < 3; ++q) {
      P.vertex_normals[T[q]] += a;
      P.vertex_elements[T[q]].push_back(e);
    }
  }
  for (int i = 0; i < nv; ++i)
    P.vertex_normals[i] = P.geometry == BemGeometry::Sphere ? Vec3((mesh.vertices_m[i] - c).normalized())
                                                            : Vec3(P.vertex_normals[i].normalized());
  if (P.geometry == BemGeometry::Curved) {
    P.pn_control.resize(ne);
    for (int e = 0; e < ne; ++e) {
      const auto& T = mesh.triangles[e];
      const Vec3 &P1 = mesh.vertices_m[T[0]], &P2 = mesh.vertices_m[T[1]], &P3 = mesh.vertices_m[T[2]];
      const Vec3 &N1 = P.vertex_normals[T[0]], &N2 = P.vertex_normals[T[1]], &N3 = P.vertex_normals[T[2]];
      auto w = [](const Vec3& Pi, const Vec3& Pj, const Vec3& Ni) { return (Pj - Pi).dot(Ni); };
      auto& b = P.pn_control[e];
      b[0] = P1;
      b[1] = P2;
      b[2] = P3;
      b[3] = (2 * P1 + P2 - w(P1, P2, N1) * N1) / 3;  // b210
      b[4] = (2 * P2 + P1 - w(P2, P1, N2) * N2) / 3;  // b120
      b[5] = (2 * P2 + P3 - w(P2, P3, N2) * N2) / 3;  // b021
      b[6] = (2 * P3 + P2 - w(P3, P2, N3) * N3) / 3;  // b012
      b[7] = (2 * P3 + P1 - w(P3, P1, N3) * N3) / 3;  // b102
      b[8] = (2 * P1 + P3 - w(P1, P3, N1) * N1) / 3;  // b201
      const Vec3 E = (b[3] + b[4] + b[5] + b[6] + b[7] + b[8]) / 6, V = (P1 + P2 + P3) / 3;
      b[9] = E + (E - V) / 2;
    }
  }
  P.element_diameter_m.resize(ne);
  P.element_center_m.resize(ne);
  P.rule1.resize(ne);
  P.rule2.resize(ne);
  P.rule5.resize(ne);
  std::vector<Vec3> center_normal(ne);
  for (int e = 0; e < ne; ++e) {
    const auto& T = mesh.triangles[e];
    const Vec3 &a = mesh.vertices_m[T[0]], &b = mesh.vertices_m[T[1]], &d = mesh.vertices_m[T[2]];
    P.element_diameter_m[e] = std::max({(a - b).norm(), (b - d).norm(), (d - a).norm()});
    double J;
    element_geo(P, e, 1.0 / 3, 1.0 / 3, P.element_center_m[e], center_normal[e], J);
    make_rule(P, e, rule_deg1(), P.rule1[e]);
    make_rule(P, e, rule_deg2(), P.rule2[e]);
    make_rule(P, e, rule_deg5(), P.rule5[e]);
  }
  auto fill = [&](const std::vector<std::vector<BemQuadPoint>>& rules, BemProblem::RuleArrays& a) {
    a.points_per_element = static_cast<int>(rules[0].size());
    for (const auto& r : rules)
      for (const auto& q : r) {
        a.x.push_back(q.y.x());
        a.y.push_back(q.y.y());
        a.z.push_back(q.y.z());
        a.nx.push_back(q.n.x());
        a.ny.push_back(q.n.y());
        a.nz.push_back(q.n.z());
        a.w.push_back(q.w);
        a.phi0.push_back(q.phi[0]);
        a.phi1.push_back(q.phi[1]);
        a.phi2.push_back(q.phi[2]);
      }
  };
  fill(P.rule2, P.soa2);
  fill(P.rule5, P.soa5);
  // Area with a high-order rule on each element (4 sub-triangles of the degree-5 rule).
  for (int e = 0; e < ne; ++e)
    for (const auto& q : P.rule5[e]) P.total_area_m2 += q.w;
  P.curvature_radius_m = P.geometry == BemGeometry::Sphere ? P.sphere_radius_m : std::sqrt(P.total_area_m2 / (4 * M_PI));
  if (P.elements == ElementKind::P0) {
    P.collocation_m = P.element_center_m;
    P.collocation_normal = center_normal;
  } else {
    for (int i = 0; i < nv; ++i) {
      P.collocation_m.push_back(mesh.vertices_m[i]);
      // Normal of the curved surface at the vertex: the vertex normal (sphere, PN); flat: area-weighted mean.
      P.collocation_normal.push_back(P.vertex_normals[i]);
    }
  }
  return P;
}

void BemSolveOptions::validate() const {
  if (!(std::isfinite(quadrature_tolerance) && quadrature_tolerance > 0 && quadrature_tolerance < 0.1))
    throw InputError("", 0, "--quadrature-tolerance", "must lie in (0, 0.1)", fmt::format("{}", quadrature_tolerance));
  if (singular_order < 2 || singular_order > 64)
    throw InputError("", 0, "--singular-order", "must lie in [2, 64]", std::to_string(singular_order));
  if (threads < 1 || threads > 256) throw InputError("", 0, "--threads", "must lie in [1, 256]", std::to_string(threads));
  if (!(std::isfinite(gmres_tolerance) && gmres_tolerance > 0 && gmres_tolerance < 1))
    throw InputError("", 0, "--gmres-tolerance", "must lie in (0, 1)", fmt::format("{}", gmres_tolerance));
  if (gmres_restart < 1) throw InputError("", 0, "--gmres-restart", "must be positive", std::to_string(gmres_restart));
  if (gmres_max_iterations < 1)
    throw InputError("", 0, "--gmres-max-iterations", "must be positive", std::to_string(gmres_max_iterations));
  if (!(std::isfinite(tikhonov_lambda) && tikhonov_lambda >= 0))
    throw InputError("", 0, "--tikhonov", "must be finite and >= 0", fmt::format("{}", tikhonov_lambda));
  if (!std::isfinite(eta)) throw InputError("", 0, "--eta", "must be finite", fmt::format("{}", eta));
  if (eta == 0) throw InputError("", 0, "--eta", "must not be 0 (the combined layer needs eta != 0)", "0");
  medium.validate();
}

namespace {

/// Row kernel shared by assembly and the operator test: calls out(col, s, d) per unknown.
/// Far elements whose rule is the most common one in the row are done in one
/// vectorised pass over all elements' points (batch_kernel), the rest one by one.
template <class Out>
void assemble_row(const BemProblem& P, int i, double k, const BemSolveOptions& o, long& evals, const Out& out) {
  const Vec3& x = P.collocation_m[i];
  const int ne = static_cast<int>(P.mesh.triangles.size());
  const bool p0 = P.elements == ElementKind::P0;
  const int nphi = p0 ? 1 : 3;
  thread_local std::vector<signed char> deg;
  thread_local std::vector<double> gr, gi, dr, di;
  deg.resize(ne);
  int c2 = 0, c5 = 0;
  for (int e = 0; e < ne; ++e) {
    const double d = P.element_diameter_m[e];
    const double q = (x - P.element_center_m[e]).norm() / d;
    int dg = choose_far_rule(q, k * d, d / P.curvature_radius_m, o.quadrature_tolerance);
    if (dg == 1) dg = 2;  // the vectorised pass has no degree-1 rule; degree 2 is cheap enough
    deg[e] = static_cast<signed char>(dg);
    c2 += dg == 2;
    c5 += dg == 5;
  }
  // Singular elements.
  if (p0) {
    deg[i] = -2;
  } else {
    for (int e : P.vertex_elements[i]) deg[e] = -2;
  }
  const int major = c2 >= c5 ? 2 : 5;
  const BemProblem::RuleArrays& A = major == 2 ? P.soa2 : P.soa5;
  const int npe = A.points_per_element;
  const bool batch = (major == 2 ? c2 : c5) * 4 >= ne;
  if (batch) {
    const int m = ne * npe;
    gr.resize(m);
    gi.resize(m);
    dr.resize(m);
    di.resize(m);
    batch_kernel(x.x(), x.y(), x.z(), k, A.x.data(), A.y.data(), A.z.data(), A.nx.data(), A.ny.data(), A.nz.data(),
                 A.w.data(), 0, m, gr.data(), gi.data(), dr.data(), di.data());
    evals += m;
  }
  for (int e = 0; e < ne; ++e) {
    if (batch && deg[e] == major) {
      const int b0 = e * npe;
      if (p0) {
        double sr = 0, si = 0, tr = 0, ti = 0;
        for (int q = b0; q < b0 + npe; ++q) {
          sr += gr[q];
          si += gi[q];
          tr += dr[q];
          ti += di[q];
        }
        out(e, cd(sr, si), cd(tr, ti));
      } else {
        const double* ph[3] = {A.phi0.data(), A.phi1.data(), A.phi2.data()};
        for (int a = 0; a < 3; ++a) {
          double sr = 0, si = 0, tr = 0, ti = 0;
          for (int q = b0; q < b0 + npe; ++q) {
            const double f = ph[a][q];
            sr += gr[q] * f;
            si += gi[q] * f;
            tr += dr[q] * f;
            ti += di[q] * f;
          }
          out(P.mesh.triangles[e][a], cd(sr, si), cd(tr, ti));
        }
      }
      continue;
    }
    ElemIntegral acc;
    if (deg[e] == -2) {
      double pv[2] = {1.0 / 3, 1.0 / 3};
      if (!p0) {
        const auto& T = P.mesh.triangles[e];
        for (int a = 0; a < 3; ++a)
          if (T[a] == i) {
            pv[0] = a == 1 ? 1.0 : 0.0;
            pv[1] = a == 2 ? 1.0 : 0.0;
          }
      }
      integrate_singular(P, e, pv, x, k, o.singular_order, nphi, acc);
    } else if (deg[e] > 0) {
      const auto& rule = deg[e] == 2 ? P.rule2[e] : P.rule5[e];
      for (const auto& qp : rule) kernel_point(x, qp.y, qp.n, qp.w, qp.phi, nphi, k, acc);
    } else {
      const double a0[2] = {0, 0}, b0[2] = {1, 0}, c0[2] = {0, 1};
      integrate_adaptive(P, e, a0, b0, c0, P.element_diameter_m[e], x, k, o.quadrature_tolerance, nphi, 0, acc);
    }
    evals += acc.evals;
    if (p0)
      out(e, acc.s[0], acc.d[0]);
    else
      for (int a = 0; a < 3; ++a) out(P.mesh.triangles[e][a], acc.s[a], acc.d[a]);
  }
}

}  // namespace

BemMatrix bem_assemble(const BemProblem& P, double k, BemFormulation f, double eta, const BemSolveOptions& o,
                       long* kernel_evaluations) {
  const int n = P.unknowns();
  BemMatrix A = BemMatrix::Zero(n, n);
  std::atomic<long> evals{0};
  Progress progress(fmt::format("BEM assembly ({} unknowns)", n), n, o.progress && n > 4000);
  parallel_rows(
      n, o.threads,
      [&](int i, int) {
        long ev = 0;
        cd* row = A.row(i).data();
        if (f == BemFormulation::Single)
          assemble_row(P, i, k, o, ev, [&](int j, cd s, cd) { row[j] += s; });
        else
          assemble_row(P, i, k, o, ev, [&](int j, cd s, cd d) { row[j] += cd(d.real() - eta * s.imag(), d.imag() + eta * s.real()); });
        if (f == BemFormulation::Combined) row[i] += 0.5;
        evals.fetch_add(ev, std::memory_order_relaxed);
      },
      &progress);
  progress.finish();
  if (kernel_evaluations) *kernel_evaluations = evals.load();
  return A;
}

void bem_assemble_operators(const BemProblem& P, double k, const BemSolveOptions& o, BemMatrix& S, BemMatrix& K) {
  const int n = P.unknowns();
  S = BemMatrix::Zero(n, n);
  K = BemMatrix::Zero(n, n);
  parallel_rows(
      n, o.threads,
      [&](int i, int) {
        long ev = 0;
        assemble_row(P, i, k, o, ev, [&](int j, cd s, cd d) {
          S(i, j) += s;
          K(i, j) += d;
        });
      },
      nullptr);
}

void parallel_matvec(const BemMatrix& A, const Eigen::VectorXcd& x, Eigen::VectorXcd& y, int threads) {
  const Eigen::Index n = A.rows();
  y.resize(n);
  threads = std::max(1, std::min<int>(threads, static_cast<int>(n / 64) + 1));
  if (threads == 1) {
    y.noalias() = A * x;
    return;
  }
  std::vector<std::thread> pool;
  auto work = [&](int t) {
    const Eigen::Index r0 = n * t / threads, r1 = n * (t + 1) / threads;
    y.segment(r0, r1 - r0).noalias() = A.middleRows(r0, r1 - r0) * x;
  };
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& th : pool) th.join();
}

GmresResult gmres_dense(const BemMatrix& A, const Eigen::VectorXcd& b, Eigen::VectorXcd& x, double tol, int restart,
                        int max_iterations, int threads) {
  GmresResult out;
  const Eigen::Index n = b.size();
  if (x.size() != n) x = Eigen::VectorXcd::Zero(n);
  const double bnorm = b.norm();
  if (!(bnorm > 0)) {
    x.setZero();
    out.converged = true;
    out.residual_rel = 0;
    return out;
  }
  const int m = std::max(1, std::min<int>(restart, static_cast<int>(n)));
  Eigen::MatrixXcd V(n, m + 1);
  Eigen::MatrixXcd H(m + 1, m), R(m + 1, m);  // Hessenberg (condition estimate) and its rotated form
  Eigen::VectorXcd cs(m), sn(m), g(m + 1), w(n), r(n);
  int total = 0;
  double smax = 0, smin = 0;
  for (;;) {
    parallel_matvec(A, x, w, threads);
    r = b - w;
    const double beta = r.norm();
    out.residual_rel = beta / bnorm;
    if (out.residual_rel <= tol) {
      out.converged = true;
      break;
    }
    if (total >= max_iterations || !std::isfinite(beta)) break;
    V.col(0) = r / beta;
    g.setZero();
    g(0) = beta;
    H.setZero();
    R.setZero();
    int j = 0;
    bool breakdown = false;
    while (j < m && total < max_iterations) {
      parallel_matvec(A, V.col(j), w, threads);
      ++total;
      for (int pass = 0; pass < 2; ++pass)  // Gram-Schmidt, reorthogonalised
        for (int i = 0; i <= j; ++i) {
          const cd h = V.col(i).dot(w);
          H(i, j) += h;
          w -= h * V.col(i);
        }
      const double hn = w.norm();
      H(j + 1, j) = hn;
      if (hn > 1e-300) V.col(j + 1) = w / hn;
      else breakdown = true;
      R.col(j).head(j + 2) = H.col(j).head(j + 2);
      for (int i = 0; i < j; ++i) {
        const cd t = std::conj(cs(i)) * R(i, j) + std::conj(sn(i)) * R(i + 1, j);
        R(i + 1, j) = -sn(i) * R(i, j) + cs(i) * R(i + 1, j);
        R(i, j) = t;
      }
      const double den = std::hypot(std::abs(R(j, j)), std::abs(R(j + 1, j)));
      if (den == 0) {
        cs(j) = 1;
        sn(j) = 0;
      } else {
        cs(j) = R(j, j) / den;
        sn(j) = R(j + 1, j) / den;
      }
      R(j, j) = den;
      R(j + 1, j) = 0;
      const cd gj = g(j);
      g(j) = std::conj(cs(j)) * gj;
      g(j + 1) = -sn(j) * gj;
      ++j;
      if (std::abs(g(j)) / bnorm <= tol || breakdown) break;
    }
    {
      Eigen::JacobiSVD<Eigen::MatrixXcd> svd(H.topLeftCorner(j + 1, j));
      smax = svd.singularValues()(0);
      smin = svd.singularValues()(j - 1);
    }
    const Eigen::VectorXcd y = R.topLeftCorner(j, j).triangularView<Eigen::Upper>().solve(g.head(j));
    x += V.leftCols(j) * y;
  }
  out.iterations = total;
  out.condition_estimate = smin > 0 ? smax / smin : 0.0;
  return out;
}

BemSolution bem_solve(const BemProblem& P, const std::vector<cd>& p, double frequency_hz, const BemSolveOptions& o) {
  BemSolution sol;
  sol.formulation = o.formulation;
  sol.frequency_hz = frequency_hz;
  sol.wavenumber = o.medium.wavenumber(frequency_hz);
  sol.eta = o.eta < 0 ? sol.wavenumber : o.eta;
  const int n = P.unknowns();
  Eigen::VectorXcd b(n);
  for (int i = 0; i < n; ++i) b(i) = i < (int)p.size() ? p[i] : cd(0);
  auto t0 = std::chrono::steady_clock::now();
  const BemMatrix A = bem_assemble(P, sol.wavenumber, o.formulation, sol.eta, o, &sol.kernel_evaluations);
  sol.assembly_s = seconds_since(t0);
  sol.matrix_bytes = static_cast<double>(n) * n * sizeof(cd);
  t0 = std::chrono::steady_clock::now();
  if (o.tikhonov_lambda > 0) {
    Regularisation reg;
    reg.kind = RegularisationKind::Fixed;
    reg.lambda = o.tikhonov_lambda;
    const Eigen::MatrixXcd Ac = A;
    const TikhonovResult t = solve_tikhonov(Ac, b, reg);
    sol.density = t.x;
    sol.solver = "tikhonov";
    sol.condition_estimate = t.condition;
  } else if (n <= (o.lu_max_unknowns >= 0 ? o.lu_max_unknowns
                                             : (o.formulation == BemFormulation::Single ? 1500 : 300))) {
    const Eigen::MatrixXcd Ac = A;
    Eigen::PartialPivLU<Eigen::MatrixXcd> lu(Ac);
    sol.density = lu.solve(b);
    sol.solver = "lu";
    const double rc = lu.rcond();
    sol.condition_estimate = rc > 0 ? 1.0 / rc : std::numeric_limits<double>::infinity();
  } else {
    Progress progress(fmt::format("BEM GMRES ({} unknowns)", n), 1, o.progress && n > 4000);
    Eigen::VectorXcd x = Eigen::VectorXcd::Zero(n);
    const GmresResult g = gmres_dense(A, b, x, o.gmres_tolerance, o.gmres_restart, o.gmres_max_iterations, o.threads);
    progress.finish();
    sol.density = x;
    sol.solver = "gmres";
    sol.iterations = g.iterations;
    sol.converged = g.converged;
    sol.condition_estimate = g.condition_estimate;
  }
  Eigen::VectorXcd r;
  parallel_matvec(A, sol.density, r, o.threads);
  const double bn = b.norm();
  sol.residual_rel = bn > 0 ? (r - b).norm() / bn : 0.0;
  if (!sol.density.allFinite()) sol.converged = false;
  sol.solve_s = seconds_since(t0);
  return sol;
}

std::vector<cd> bem_predict(const BemProblem& P, const BemSolution& sol, const std::vector<Vec3>& targets,
                            const BemSolveOptions& o) {
  std::vector<cd> out(targets.size(), cd(0));
  const int ne = static_cast<int>(P.mesh.triangles.size());
  const bool p0 = P.elements == ElementKind::P0;
  const double k = sol.wavenumber;
  const cd ie(0, sol.eta);
  parallel_rows(
      static_cast<int>(targets.size()), o.threads,
      [&](int t, int) {
        cd u = 0;
        for (int e = 0; e < ne; ++e) {
          ElemIntegral acc;
          integrate_element(P, e, targets[t], nullptr, k, o.quadrature_tolerance, o.singular_order, p0 ? 1 : 3, acc);
          for (int a = 0; a < (p0 ? 1 : 3); ++a) {
            const cd sig = p0 ? sol.density(e) : sol.density(P.mesh.triangles[e][a]);
            u += sig * (sol.formulation == BemFormulation::Single ? acc.s[a] : acc.d[a] + ie * acc.s[a]);
          }
        }
        out[t] = u;
      },
      nullptr);
  return out;
}

std::vector<int> match_collocation_points(const BemProblem& P, const std::vector<Vec3>& pts, double tol) {
  const int n = P.unknowns();
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return P.collocation_m[a].x() < P.collocation_m[b].x(); });
  std::vector<double> xs(n);
  for (int i = 0; i < n; ++i) xs[i] = P.collocation_m[order[i]].x();
  std::vector<int> out(pts.size(), -1);
  for (size_t q = 0; q < pts.size(); ++q) {
    const Vec3& p = pts[q];
    auto it = std::lower_bound(xs.begin(), xs.end(), p.x() - tol);
    double best = tol;
    for (; it != xs.end() && *it <= p.x() + tol; ++it) {
      const int c = order[it - xs.begin()];
      const double d = (P.collocation_m[c] - p).norm();
      if (d <= best) {
        best = d;
        out[q] = c;
      }
    }
  }
  return out;
}

}  // namespace metrobot::acoustics
