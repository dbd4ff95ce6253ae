// BEM collocation assembly (bem.hpp, "Discretisation"): one row per
// collocation point, far elements through the vectorised kernel, near and
// singular ones through the element quadrature; the threaded dense matvec.
#include <atomic>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "bem_kernel.hpp"
#include "bem_parallel.hpp"
#include "bem_quadrature.hpp"
#include "metrobot/acoustics/bem.hpp"
#include "metrobot/core/progress.hpp"

namespace metrobot::acoustics {

using namespace detail;

namespace {

/// Row kernel shared by assembly and the operator test: calls out(col, s, d) per unknown.
/// Far elements whose rule is the most common one in the row are done in one
/// vectorised pass over all elements' points (batch_kernel), the rest one by one.
template <class Out>
void assemble_row(const BemProblem& P, int i, double k, const BemSolveOptions& o, long& evals, const Out& out) {
  const Vec3& x = P.collocation_m[i];
  const int ne = static_cast<int>(P.mesh.triangles.size());
  const bool p0 = P.elements == ElementKind::P0;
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
    collocation_integral(P, e, i, deg[e], k, o.quadrature_tolerance, o.singular_order, acc);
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
          assemble_row(P, i, k, o, ev,
                       [&](int j, cd s, cd d) { row[j] += cd(d.real() - eta * s.imag(), d.imag() + eta * s.real()); });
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
  parallel_for(threads, threads, [&](int t, int) {
    const Eigen::Index r0 = n * t / threads, r1 = n * (t + 1) / threads;
    y.segment(r0, r1 - r0).noalias() = A.middleRows(r0, r1 - r0) * x;
  });
}

}  // namespace metrobot::acoustics
