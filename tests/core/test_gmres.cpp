// Restarted GMRES (core/gmres.hpp) against a known solution and a dense LU
// solve of a random nonsymmetric complex system.
#include <complex>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "metrobot/core/gmres.hpp"

using namespace metrobot;

namespace {

/// Random nonsymmetric complex matrix: shift * I + a Gaussian matrix scaled
/// by 1/sqrt(n) (eigenvalues in a disc of radius ~1 about `shift`, so the
/// condition number is about (shift + 1) / (shift - 1)).
Eigen::MatrixXcd random_system(int n, double shift, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXcd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = std::complex<double>(g(rng), g(rng)) / std::sqrt(2.0 * n);
  A.diagonal().array() += shift;
  return A;
}

Eigen::VectorXcd random_vector(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::VectorXcd x(n);
  for (int i = 0; i < n; ++i) x(i) = {g(rng), g(rng)};
  return x;
}

}  // namespace

TEST(Gmres, RecoversTheKnownSolutionAndMatchesLu) {
  const int n = 120;
  const Eigen::MatrixXcd A = random_system(n, 2.0, 11);
  const Eigen::VectorXcd x_true = random_vector(n, 12);
  const Eigen::VectorXcd b = A * x_true;
  const Eigen::VectorXcd x_lu = A.partialPivLu().solve(b);
  int calls = 0;
  const auto apply = [&](const Eigen::VectorXcd& v, Eigen::VectorXcd& w) {
    ++calls;
    w = A * v;
  };
  for (int restart : {200, 7}) {  // without restart, and restarted every 7 steps
    Eigen::VectorXcd x;
    calls = 0;
    const GmresResult r = gmres(apply, b, x, 1e-12, restart, 2000);
    EXPECT_TRUE(r.converged) << restart;
    EXPECT_LE(r.residual_rel, 1e-12) << restart;
    EXPECT_NEAR((A * x - b).norm() / b.norm(), r.residual_rel, 1e-14)
        << restart;  // the reported residual is the true one
    EXPECT_LT((x - x_true).norm() / x_true.norm(), 1e-10) << restart;
    EXPECT_LT((x - x_lu).norm() / x_lu.norm(), 1e-10) << restart;
    EXPECT_GT(r.iterations, 5) << restart;  // not solved by accident in a step or two
    EXPECT_LT(r.iterations, n) << restart;  // eigenvalues clustered about 2: far fewer steps than n
    // Every Arnoldi step is one matvec, plus one residual matvec per restart cycle.
    EXPECT_GT(calls, r.iterations) << restart;
    if (restart == 200) {
      // Without restarts the Hessenberg matrix spans the converged Krylov space:
      // its condition number lies within a factor 3 of the true one.
      const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(A);
      const double cond = svd.singularValues()(0) / svd.singularValues()(n - 1);
      EXPECT_GT(r.condition_estimate, cond / 3);
      EXPECT_LT(r.condition_estimate, cond * 3);
    }
  }
}

TEST(Gmres, StopsAtTheIterationLimitAndHandlesZeroRightHandSide) {
  const int n = 80;
  const Eigen::MatrixXcd A = random_system(n, 1.05, 21);  // nearly singular: slow convergence
  const Eigen::VectorXcd b = A * random_vector(n, 22);
  const auto apply = [&](const Eigen::VectorXcd& v, Eigen::VectorXcd& w) { w = A * v; };
  Eigen::VectorXcd x;
  const GmresResult r = gmres(apply, b, x, 1e-14, 5, 10);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 10);
  EXPECT_GT(r.residual_rel, 1e-14);
  EXPECT_LT(r.residual_rel, 1.0);  // GMRES never increases the residual
  Eigen::VectorXcd z = Eigen::VectorXcd::Ones(n);
  const GmresResult rz = gmres(apply, Eigen::VectorXcd::Zero(n), z, 1e-10, 5, 10);
  EXPECT_TRUE(rz.converged);
  EXPECT_EQ(rz.iterations, 0);
  EXPECT_EQ(z.norm(), 0.0);
}
