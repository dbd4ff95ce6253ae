// BEM benchmark: time, peak memory and achieved GFLOP/s of assembly and solve
// for P0 geodesic spheres (D = 0.5 m) at about 3,000 and 18,000 unknowns, one
// frequency (1 kHz), combined layer; beside the machine's dense complex
// matrix-multiply rate measured in the same run; relative L2 error of the
// predicted field (100 points on a circle of radius 0.5 m) against the
// analytic field of an off-centre monopole.
//
//   build-bem/bench/bench_bem            both cases
//   build-bem/bench/bench_bem --small    only the ~3,000-unknown case
// Results: printed, and written to bench_bem.json beside the executable.
//
// Flop counts (real floating-point operations):
//  - complex multiply-add = 8 flops, so a dense n x n complex GEMM is 8 n^3 and
//    a complex matvec 8 n^2;
//  - assembly: 40 flops per kernel evaluation (a quadrature point against a
//    collocation point: distance 8 incl. sqrt, 1/R and weights 6, sincos
//    counted as 10, G 4, dG/dn 12), times the evaluation count the assembly
//    reports; rule selection and geometry are not counted;
//  - GMRES: 8 n^2 per matvec plus 2 x 8 n j for the twice-applied Gram-Schmidt
//    at inner step j.
// Peak memory: VmHWM of /proc/self/status, reset before each phase by writing
// 5 to /proc/self/clear_refs (so each phase reports its own peak resident set).
#include <sys/resource.h>
#include <unistd.h>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "metrobot/acoustics/bem.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/gmres.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

namespace {

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double status_mb(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) return std::stod(line.substr(std::strlen(key))) / 1024.0;
  return -1;
}

double cpu_s() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

void reset_peak() {
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
}

/// Dense complex GEMM rate (GFLOP/s) with `threads` threads (columns split).
double gemm_rate(int n, int threads) {
  const Eigen::MatrixXcd A = Eigen::MatrixXcd::Random(n, n), B = Eigen::MatrixXcd::Random(n, n);
  Eigen::MatrixXcd C(n, n);
  double best = 1e300;
  for (int rep = 0; rep < 2; ++rep) {
    const double t0 = now_s();
    std::vector<std::thread> pool;
    auto work = [&](int t) {
      const int c0 = n * t / threads, c1 = n * (t + 1) / threads;
      C.middleCols(c0, c1 - c0).noalias() = A * B.middleCols(c0, c1 - c0);
    };
    for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& th : pool) th.join();
    best = std::min(best, now_s() - t0);
  }
  return 8.0 * n * double(n) * n / best / 1e9;
}

std::string exe_dir() {
  char buf[4096];
  const ssize_t len = ::readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (len <= 0) return ".";
  std::string p(buf, len);
  return p.substr(0, p.find_last_of('/'));
}

nlohmann::json run_case(double h, double f) {
  nlohmann::json j;
  GeodesicSphereOptions go;
  go.diameter_m = 0.5;
  go.target_edge_m = h;
  int nu = 0;
  const TriMesh mesh = geodesic_sphere(go, &nu);
  reset_peak();
  double t0 = now_s();
  const BemProblem P = bem_problem(mesh, {});
  const double t_problem = now_s() - t0;
  const double mem_problem = status_mb("VmHWM:");
  const int n = P.unknowns();
  std::printf("\n== P0 sphere D = 0.5 m, h = %.4f m (frequency %d): %d unknowns, %.0f Hz, bem-cl ==\n", h, nu, n, f);
  std::vector<Source> src(1);
  src[0].position_m = Vec3(0.03, -0.02, 0.05);
  BemSolveOptions so;
  so.threads = 2;
  so.progress = false;
  const double k = so.medium.wavenumber(f);
  std::vector<cd> p;
  for (const auto& x : P.collocation_m) p.push_back(pressure(src, x, f, so.medium));

  reset_peak();
  t0 = now_s();
  double c0 = cpu_s();
  long evals = 0;
  const BemMatrix A = bem_assemble(P, k, BemFormulation::Combined, k, so, &evals);
  const double t_asm = now_s() - t0, cpu_asm = cpu_s() - c0;
  const double mem_asm = status_mb("VmHWM:");

  reset_peak();
  t0 = now_s();
  c0 = cpu_s();
  Eigen::VectorXcd b(n), x = Eigen::VectorXcd::Zero(n);
  for (int i = 0; i < n; ++i) b(i) = p[i];
  const GmresResult g =
      gmres([&](const Eigen::VectorXcd& v, Eigen::VectorXcd& w) { parallel_matvec(A, v, w, so.threads); }, b, x,
            so.gmres_tolerance, so.gmres_restart, so.gmres_max_iterations);
  const double t_solve = now_s() - t0, cpu_solve = cpu_s() - c0;
  const double mem_solve = status_mb("VmHWM:");

  BemSolution sol;
  sol.wavenumber = k;
  sol.eta = k;
  sol.density = x;
  std::vector<Vec3> targets;
  for (int i = 0; i < 100; ++i) {
    const double t = 2 * M_PI * i / 100;
    targets.emplace_back(0.5 * std::cos(t), 0.5 * std::sin(t), 0.0);
  }
  t0 = now_s();
  const auto q = bem_predict(P, sol, targets, so);
  const double t_pred = now_s() - t0;
  std::vector<cd> ref;
  for (const auto& y : targets) ref.push_back(pressure(src, y, f, so.medium));
  const double err = relative_l2_error(q, ref);

  const double flops_asm = 40.0 * double(evals);
  // GMRES: iterations matvecs + one per restart cycle for the true residual, plus Gram-Schmidt.
  const int cycles = g.iterations / so.gmres_restart + 1;
  double flops_solve = 8.0 * double(n) * n * (g.iterations + cycles + 1);
  for (int jj = 0; jj < g.iterations; ++jj) flops_solve += 2 * 8.0 * n * (jj % so.gmres_restart + 1);

  std::printf("problem build   %8.2f s   peak RSS %8.0f MB\n", t_problem, mem_problem);
  std::printf("assembly        %8.2f s   peak RSS %8.0f MB   %.3e kernel evaluations (%.1f per entry)  %.2f GFLOP/s\n",
              t_asm, mem_asm, double(evals), double(evals) / (double(n) * n), flops_asm / t_asm / 1e9);
  std::printf("solve (GMRES)   %8.2f s   peak RSS %8.0f MB   %d iterations, residual %.2e  %.2f GFLOP/s\n", t_solve,
              mem_solve, g.iterations, g.residual_rel, flops_solve / t_solve / 1e9);
  std::printf("assembly+solve  %8.2f s   (matrix %.2f GB complex<double>)\n", t_asm + t_solve,
              double(n) * n * 16 / 1e9);
  std::printf(
      "process CPU time: assembly %.2f s, solve %.2f s (wall x threads would be %.2f / %.2f s: the machine "
      "is shared when CPU < wall x 2)\n",
      cpu_asm, cpu_solve, 2 * t_asm, 2 * t_solve);
  std::printf("predict (100)   %8.2f s   relative L2 error vs analytic %.3e\n", t_pred, err);
  j["h_m"] = h;
  j["geodesic_frequency"] = nu;
  j["unknowns"] = n;
  j["frequency_hz"] = f;
  j["method"] = "bem-cl P0, exact sphere geometry";
  j["problem_s"] = t_problem;
  j["assembly_s"] = t_asm;
  j["solve_s"] = t_solve;
  j["assembly_plus_solve_s"] = t_asm + t_solve;
  j["predict_s"] = t_pred;
  j["assembly_cpu_s"] = cpu_asm;
  j["solve_cpu_s"] = cpu_solve;
  j["peak_rss_mb"] = {{"problem", mem_problem}, {"assembly", mem_asm}, {"solve", mem_solve}};
  j["kernel_evaluations"] = evals;
  j["assembly_gflops"] = flops_asm / t_asm / 1e9;
  j["solve_gflops"] = flops_solve / t_solve / 1e9;
  j["gmres_iterations"] = g.iterations;
  j["gmres_residual"] = g.residual_rel;
  j["matrix_gb"] = double(n) * n * 16 / 1e9;
  j["relative_l2_error"] = err;
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  bool small_only = false;
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--small") small_only = true;
  nlohmann::json out;
  std::printf("dense complex GEMM 2000 x 2000 (Eigen, SIMD as compiled: %s)\n", Eigen::SimdInstructionSetsInUse());
  const double g1 = gemm_rate(2000, 1), g2 = gemm_rate(2000, 2);
  std::printf("  1 thread  %.2f GFLOP/s\n  2 threads %.2f GFLOP/s\n", g1, g2);
  out["gemm_2000_gflops"] = {{"threads_1", g1}, {"threads_2", g2}};
  out["flop_counting"] =
      "complex multiply-add = 8 flops; assembly 40 flops per kernel evaluation; GMRES 8 n^2 per matvec + 16 n j "
      "Gram-Schmidt";
  out["cases"] = nlohmann::json::array();
  out["cases"].push_back(run_case(0.025, 1000));
  if (!small_only) out["cases"].push_back(run_case(0.0095, 1000));
  out["machine_threads"] = std::thread::hardware_concurrency();
  double load[3] = {0, 0, 0};
  if (::getloadavg(load, 3) == 3) {
    out["load_average_1_5_15_min_at_end"] = {load[0], load[1], load[2]};
    std::printf("load average at the end (1, 5, 15 min): %.2f %.2f %.2f (other processes share the 2 cores)\n", load[0],
                load[1], load[2]);
  }
  const std::string path = exe_dir() + "/bench_bem.json";
  std::ofstream(path) << out.dump(2) << "\n";
  std::printf("\nwrote %s\n", path.c_str());
  return 0;
}
