#pragma once
// Restarted GMRES (Saad & Schultz, SIAM J. Sci. Stat. Comput. 7, 1986) for a
// square complex system A x = b, A given only by its action y = A x.
//
// Arnoldi with classical Gram-Schmidt applied twice (reorthogonalised), Givens
// rotations on the Hessenberg matrix, restart after `restart` inner steps.
// Stops when the true relative residual |b - A x| / |b| (recomputed at each
// restart) is at most `tolerance`, or after `max_iterations` matvecs.
// condition_estimate is s_max / s_min of the last cycle's Hessenberg matrix
// (an estimate of the condition number of A restricted to the Krylov space).
// A numeric kernel: never throws.
#include <algorithm>
#include <cmath>
#include <complex>

#include <Eigen/Core>
#include <Eigen/SVD>

namespace metrobot {

struct GmresResult {
  int iterations = 0;  ///< matvecs in the Arnoldi steps (not counting the residual matvecs)
  bool converged = false;
  double residual_rel = 1;  ///< true relative residual at the last restart
  double condition_estimate = 0;
};

/// `apply(v, w)` sets w = A v for `const Eigen::VectorXcd& v`, `Eigen::VectorXcd& w`
/// (w is resized by apply or already of size n). `x` is the initial guess
/// (zero when its size does not match b) and the result.
template <class Apply>
GmresResult gmres(const Apply& apply, const Eigen::VectorXcd& b, Eigen::VectorXcd& x, double tolerance, int restart,
                  int max_iterations) {
  using cd = std::complex<double>;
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
  Eigen::VectorXcd cs(m), sn(m), g(m + 1), w(n), r(n), v(n);
  int total = 0;
  double smax = 0, smin = 0;
  for (;;) {
    apply(x, w);
    r = b - w;
    const double beta = r.norm();
    out.residual_rel = beta / bnorm;
    if (out.residual_rel <= tolerance) {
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
      v = V.col(j);
      apply(v, w);
      ++total;
      for (int pass = 0; pass < 2; ++pass)  // Gram-Schmidt, reorthogonalised
        for (int i = 0; i <= j; ++i) {
          const cd h = V.col(i).dot(w);
          H(i, j) += h;
          w -= h * V.col(i);
        }
      const double hn = w.norm();
      H(j + 1, j) = hn;
      if (hn > 1e-300)
        V.col(j + 1) = w / hn;
      else
        breakdown = true;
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
      if (std::abs(g(j)) / bnorm <= tolerance || breakdown) break;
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

}  // namespace metrobot
