// The BEM's far-field kernel (bem_kernel.hpp): a scalar loop and an AVX2 +
// FMA version with its own sin / cos, chosen at run time.
#include "bem_kernel.hpp"

#include <cmath>

#include <immintrin.h>

#include "bem_quadrature.hpp"

namespace metrobot::acoustics::detail {

namespace {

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
    const __m256d dot =
        _mm256_fmadd_pd(dx, _mm256_loadu_pd(NX + i),
                        _mm256_fmadd_pd(dy, _mm256_loadu_pd(NY + i), _mm256_mul_pd(dz, _mm256_loadu_pd(NZ + i))));
    const __m256d dn = _mm256_mul_pd(dot, _mm256_mul_pd(invR, invR)), dnk = _mm256_mul_pd(dn, t);
    _mm256_storeu_pd(gr + i, a);
    _mm256_storeu_pd(gi + i, b);
    _mm256_storeu_pd(dr + i, _mm256_fmsub_pd(a, dn, _mm256_mul_pd(b, dnk)));
    _mm256_storeu_pd(di + i, _mm256_fmadd_pd(a, dnk, _mm256_mul_pd(b, dn)));
  }
  batch_kernel_generic(x0, x1, x2, k, Y, Yy, Yz, NX, NY, NZ, W, i, m, gr, gi, dr, di);
}

}  // namespace

void batch_kernel(MB_BEM_BATCH_ARGS) {
  static const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (avx2)
    batch_kernel_avx2(x0, x1, x2, k, Y, Yy, Yz, NX, NY, NZ, W, i0, m, gr, gi, dr, di);
  else
    batch_kernel_generic(x0, x1, x2, k, Y, Yy, Yz, NX, NY, NZ, W, i0, m, gr, gi, dr, di);
}

}  // namespace metrobot::acoustics::detail
