// BEM at scale (issue 14): the dense and the compressed (H-matrix, ACA+)
// combined-layer operator side by side on P0 geodesic spheres (D = 0.5 m,
// exact sphere geometry) at 10 elements per wavelength, the exterior
// Dirichlet problem of an off-centre monopole; per size and operator:
// unknowns, assembly time, GMRES time and iterations (near-field
// preconditioned, and without for comparison), peak resident memory
// of each phase, relative L2 error of the field at 100 points on a 0.8 m
// circle against the analytic one, the compression ratio; then the measured
// growth exponents of the compressed time and memory between the two
// largest sizes (N log N would be 1 + log(log N2 / log N1) / log(N2 / N1)).
//
//   build/bench/bem_scale [--nu 12,32,64] [--dense-max 21000] [--tolerance 1e-4] [--leaf 48]
//                         [--admissibility 2.5]
// nu: geodesic frequencies (20 nu^2 unknowns: 2,880, 20,480, 81,920).
// The dense operator is skipped above --dense-max unknowns (20,480: 6.7 GB).
#include <unistd.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "bench_memory.hpp"
#include "metrobot/acoustics/bem.hpp"
#include "metrobot/acoustics/hmatrix.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/gmres.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;
using namespace benchutil;

namespace {

struct Row {
  const char* kind;
  int n = 0;
  double assembly_s = 0, solve_s = 0, assembly_mb = 0, solve_mb = 0, error = 0, compression = 1;
  int iterations = 0;
};

void print(const Row& r) {
  std::printf(
      "%-10s %7d  assembly %7.2f s %8.0f MB  solve %7.2f s %8.0f MB (%3d it.)  total %7.2f s  error %.3e  "
      "compression %.4f\n",
      r.kind, r.n, r.assembly_s, r.assembly_mb, r.solve_s, r.solve_mb, r.iterations, r.assembly_s + r.solve_s, r.error,
      r.compression);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> nus = {12, 32, 64};
  int dense_max = 21000;
  HMatrixOptions ho;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--nu")) nus = parse_list(argv[i + 1]);
    if (!std::strcmp(argv[i], "--dense-max")) dense_max = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--tolerance")) ho.tolerance = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--leaf")) ho.leaf_size = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--admissibility")) ho.admissibility = std::atof(argv[i + 1]);
  }
  std::printf(
      "P0 spheres D = 0.5 m, 10 elements per wavelength, combined layer, GMRES 1e-6; %ld cores; "
      "H-matrix tolerance %.0e, leaf %d, admissibility %.1f\n",
      sysconf(_SC_NPROCESSORS_ONLN), ho.tolerance, ho.leaf_size, ho.admissibility);
  std::vector<Row> compressed;
  for (int nu : nus) {
    const double D = 0.5;
    GeodesicSphereOptions go;
    go.diameter_m = D;
    go.target_edge_m = 1.1 * 0.5257 * D / nu;  // about the mean edge of the class-I sphere
    int got = 0;
    TriMesh mesh = geodesic_sphere(go, &got);
    for (int t = 0; t < 40 && got != nu; ++t) {  // the frequency asked for, exactly
      go.target_edge_m *= got > nu ? 1.01 : 0.99;
      mesh = geodesic_sphere(go, &got);
    }
    const BemProblem P = bem_problem(mesh, {});
    const int n = P.unknowns();
    double h = 0;
    for (double d : P.element_diameter_m) h += d / n;
    BemSolveOptions so;
    so.progress = false;
    const double k = 2 * M_PI / (10 * h), f = k * so.medium.sound_speed_m_s / (2 * M_PI);
    std::printf("\n== nu %d: %d unknowns, mean element %.2f mm, %.0f Hz (ka = %.1f) ==\n", got, n, 1e3 * h, f,
                k * D / 2);
    std::vector<Source> src(1);
    src[0].position_m = Vec3(0.03, -0.02, 0.05);
    Eigen::VectorXcd b(n);
    for (int i = 0; i < n; ++i) b(i) = pressure(src, P.collocation_m[size_t(i)], f, so.medium);
    std::vector<Vec3> targets;
    std::vector<cd> want;
    for (int i = 0; i < 100; ++i) {
      const double t = 2 * M_PI * i / 100;
      targets.emplace_back(0.8 * std::cos(t), 0.8 * std::sin(t), 0.1);
      want.push_back(pressure(src, targets.back(), f, so.medium));
    }
    auto finish = [&](Row& r, const Eigen::VectorXcd& x) {
      BemSolution s;
      s.wavenumber = k;
      s.eta = k;
      s.frequency_hz = f;
      s.density = x;
      r.error = relative_l2_error(bem_predict(P, s, targets, so), want);
      print(r);
    };
    if (n <= dense_max) {
      Row r{"dense"};
      r.n = n;
      reset_peak();
      double t0 = now_s();
      const BemMatrix A = bem_assemble(P, k, BemFormulation::Combined, k, so);
      r.assembly_s = now_s() - t0;
      r.assembly_mb = peak_mb();
      reset_peak();
      t0 = now_s();
      Eigen::VectorXcd x;
      const GmresResult g = gmres([&](const Eigen::VectorXcd& v, Eigen::VectorXcd& w) { parallel_matvec(A, v, w, 2); },
                                  b, x, 1e-6, 200, 2000);
      r.solve_s = now_s() - t0;
      r.solve_mb = peak_mb();
      r.iterations = g.iterations;
      finish(r, x);
    }
    Row r{"compressed"};
    r.n = n;
    reset_peak();
    double t0 = now_s();
    HMatrix H(P, k, BemOperator::Combined, k, so, ho);
    r.assembly_s = now_s() - t0;
    r.assembly_mb = peak_mb();
    r.compression = H.stats().compression;
    H.precondition();  // the near-field (block-diagonal) preconditioner (bem_solve's `precondition`), for comparison;
                       // its LU factors count in the solve's peak memory
    reset_peak();
    t0 = now_s();
    Eigen::VectorXcd y, x;
    const GmresResult g = gmres(
        [&](const Eigen::VectorXcd& v, Eigen::VectorXcd& w) {
          Eigen::VectorXcd z;
          H.solve_diagonal(v, z);
          H.apply(z, w);
        },
        b, y, 1e-6, 200, 2000);
    H.solve_diagonal(y, x);
    r.solve_s = now_s() - t0;
    r.solve_mb = peak_mb();
    {
      Eigen::VectorXcd x0;  // the same solve without the preconditioner (bem_solve's default): the one reported
      t0 = now_s();
      const GmresResult g0 =
          gmres([&](const Eigen::VectorXcd& v, Eigen::VectorXcd& w) { H.apply(v, w); }, b, x0, 1e-6, 200, 2000);
      r.solve_s = now_s() - t0;
      r.iterations = g0.iterations;
      x = x0;
      std::printf("           GMRES iterations: %d without preconditioner, %d with the near-field one\n", g0.iterations,
                  g.iterations);
    }
    std::printf(
        "           %ld dense blocks (%.0f MB), %ld low-rank (%.0f MB, mean rank %.1f, max %d), %.3e entries "
        "computed\n",
        H.stats().dense_blocks, H.stats().dense_bytes / 1e6, H.stats().low_rank_blocks, H.stats().low_rank_bytes / 1e6,
        H.stats().mean_rank, H.stats().max_rank, double(H.stats().entries));
    finish(r, x);
    compressed.push_back(r);
  }
  if (compressed.size() >= 2) {
    const Row &a = compressed[compressed.size() - 2], &b = compressed.back();
    const double ratio = double(b.n) / a.n;
    const double nlogn = 1 + std::log(std::log(double(b.n)) / std::log(double(a.n))) / std::log(ratio);
    std::printf("\ngrowth from %d to %d unknowns (N log N: exponent %.2f): time exponent %.2f, memory exponent %.2f\n",
                a.n, b.n, nlogn, std::log((b.assembly_s + b.solve_s) / (a.assembly_s + a.solve_s)) / std::log(ratio),
                std::log(std::max(b.assembly_mb, b.solve_mb) / std::max(a.assembly_mb, a.solve_mb)) / std::log(ratio));
  }
  return 0;
}
