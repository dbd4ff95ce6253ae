#pragma once
// Private to the acoustics module: the vectorised far-field kernel of the BEM
// assembly over a structure-of-arrays rule (BemProblem::RuleArrays).
// Per point i: (gr, gi) = w e^{-ikR}/(4 pi R), (dr, di) = w e^{-ikR}(1 + ikR)(x-y).n/(4 pi R^3).
#define MB_BEM_BATCH_ARGS                                                                             \
  double x0, double x1, double x2, double k, const double *__restrict Y, const double *__restrict Yy, \
      const double *__restrict Yz, const double *__restrict NX, const double *__restrict NY,          \
      const double *__restrict NZ, const double *__restrict W, int i0, int m, double *__restrict gr,  \
      double *__restrict gi, double *__restrict dr, double *__restrict di

namespace metrobot::acoustics::detail {

/// Points i0 <= i < m of the arrays against the point (x0, x1, x2): AVX2 + FMA
/// when the CPU has them (checked once), else the scalar loop.
void batch_kernel(MB_BEM_BATCH_ARGS);

}  // namespace metrobot::acoustics::detail
