#include "metrobot/acoustics/holography.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "metrobot/acoustics/hmatrix.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/parallel.hpp"
#include "metrobot/core/timing.hpp"

namespace metrobot::acoustics {
namespace {

BemSolveOptions solve_options(const HolographyOptions& o) {
  BemSolveOptions s;
  s.formulation = BemFormulation::Single;
  s.quadrature_tolerance = o.quadrature_tolerance;
  s.threads = o.threads;
  s.medium = o.medium;
  s.progress = false;
  return s;
}

BemSolution as_solution(const HolographyResult& r) {
  BemSolution s;
  s.formulation = r.model->layer == HolographyLayer::Combined ? BemFormulation::Combined : BemFormulation::Single;
  s.eta = r.model->eta;
  s.frequency_hz = r.model->frequency_hz;
  s.wavenumber = r.model->wavenumber;
  s.density = r.density;
  return s;
}

/// T_ij = (S phi_j)(x_i), or ((D + i eta S) phi_j)(x_i) for the combined
/// layer (eta > 0); rows in parallel.
Eigen::MatrixXcd transfer(const BemProblem& P, const std::vector<Vec3>& x, double k, double tol, double eta,
                          int threads) {
  const bool p0 = P.elements == ElementKind::P0;
  const cd ie(0, eta);
  Eigen::MatrixXcd T = Eigen::MatrixXcd::Zero(long(x.size()), P.unknowns());
  parallel_for(int(x.size()), threads, [&](int i, int) {
    for (int e = 0; e < int(P.mesh.triangles.size()); ++e) {
      cd s[3], d[3];
      bem_element_integrals(P, e, x[size_t(i)], k, -1, tol, s, d);
      for (int a = 0; a < 3; ++a) {
        const cd v = eta > 0 ? d[a] + ie * s[a] : s[a];
        T(i, p0 ? e : P.mesh.triangles[size_t(e)][size_t(a)]) += v;
      }
    }
  });
  return T;
}

/// Characteristic element size at each unknown (P0: the element's diameter,
/// P1: the largest around the vertex).
std::vector<double> unknown_size(const BemProblem& P) {
  const int n = P.unknowns();
  std::vector<double> h(static_cast<size_t>(n), 0.0);
  if (P.elements == ElementKind::P0) {
    for (int e = 0; e < n; ++e) h[size_t(e)] = P.element_diameter_m[size_t(e)];
  } else {
    for (int v = 0; v < n; ++v)
      for (int e : P.vertex_elements[size_t(v)]) h[size_t(v)] = std::max(h[size_t(v)], P.element_diameter_m[size_t(e)]);
  }
  return h;
}

/// The stencils' spacing scale of the velocity check (velocity_operator).
constexpr double kCheckSpacing = 1.5;
/// The order assumed for the stencils' error in their spacing a (e ~ a^p):
/// from three spacings (a, 1.5 a, 2 a) with noise-free data, p was 2.8 /
/// 2.7 on the 25 cm box at 1 / 2 kHz and 2.2 / 2.7 on the scanned cabinet.
constexpr double kStencilOrder = 2.5;
/// Up to this many collocation points carry the check (every n/400-th).
constexpr int kCheckRows = 400;

/// W: V_n = W sigma, the outward normal derivative of the density's field
/// at each collocation point, as a matrix.
///  - Single layer: from u there (S, the continuous single layer) and at
///    0.3, 0.6, 0.9 sizes out along the normal; the derivative at 0 of the
///    cubic through the four values is (-11 u0 + 18 u1 - 9 u2 + 2 u3) / (6 a).
///  - Combined layer: the double layer of a piecewise density jumps from one
///    element to the next, so its field within an element size of the
///    surface is rough (a stencil there reads the jumps: velocity errors of
///    2-7 on the scanned cabinet). The stencil is off the surface: u at 1, 2,
///    3, 4 a, a the mean element size but at most 0.07 wavelengths, and the
///    derivative at 0 of the cubic through them, (-13/3 u1 + 19/2 u2 - 7 u3
///    + 11/6 u4) / a. Velocity errors at 500 / 1000 / 2000 Hz: scanned
///    cabinet 0.22 / 0.13 / 0.15, perturbed 25 cm box 0.13 / 0.09 / 0.13
///    (cap 0.1 wavelengths: 0.28 at 2 kHz on the box; no cap: 0.86).
/// Also the check: the same stencil with its spacing 1.5 times wider, at up
/// to 400 collocation points (`check_rows`), for the stencil error's
/// estimate (holography_uncertainty).
/// The combined layer's stencil weights (u at 1, 2, 3, 4 a).
constexpr double kStencil[4] = {-13.0 / 3, 19.0 / 2, -7.0, 11.0 / 6};

/// W's entries for the H-matrix: (W)_ij = scale sum_q w_q ((D + i eta S) phi_j)(x_i + (q + 1) a n_i),
/// the dense path's sum of transfer() matrices entry by entry.
struct VelocityEntries final : HMatrixEntries {
  const BemProblem& P;
  double k, eta, a, tol;
  cd scale;
  VelocityEntries(const BemProblem& P_, double k_, double eta_, double a_, double tol_, cd scale_)
      : P(P_), k(k_), eta(eta_), a(a_), tol(tol_), scale(scale_) {}
  void block(const int* rows, int m, const int* cols, int n, Eigen::MatrixXcd& out) const override {
    out = Eigen::MatrixXcd::Zero(m, n);
    const cd ie(0, eta);
    const bool p0 = P.elements == ElementKind::P0;
    for (int r = 0; r < m; ++r) {
      const int i = rows[r];
      for (int q = 0; q < 4; ++q) {
        const Vec3 x = P.collocation_m[size_t(i)] + (q + 1) * a * P.collocation_normal[size_t(i)];
        for (int c = 0; c < n; ++c) {
          const int j = cols[c];
          cd sum = 0, sv[3], dv[3];
          if (p0) {  // the element against its three hats, summed: the constant density
            bem_element_integrals(P, j, x, k, -1, tol, sv, dv);
            for (int h = 0; h < 3; ++h) sum += dv[h] + ie * sv[h];
          } else {
            for (int e : P.vertex_elements[size_t(j)]) {
              bem_element_integrals(P, e, x, k, -1, tol, sv, dv);
              const auto& T = P.mesh.triangles[size_t(e)];
              const int h = T[0] == j ? 0 : T[1] == j ? 1 : 2;
              sum += dv[h] + ie * sv[h];
            }
          }
          out(r, c) += kStencil[q] * sum;
        }
      }
    }
    out *= scale;
  }
};

/// W: V_n = W sigma, the outward normal derivative of the density's field
/// at each collocation point, as a matrix.
///  - Single layer: from u there (S, the continuous single layer) and at
///    0.3, 0.6, 0.9 sizes out along the normal; the derivative at 0 of the
///    cubic through the four values is (-11 u0 + 18 u1 - 9 u2 + 2 u3) / (6 a).
///  - Combined layer: the double layer of a piecewise density jumps from one
///    element to the next, so its field within an element size of the
///    surface is rough (a stencil there reads the jumps: velocity errors of
///    2-7 on the scanned cabinet). The stencil is off the surface: u at 1, 2,
///    3, 4 a, a the mean element size but at most 0.07 wavelengths, and the
///    derivative at 0 of the cubic through them, (-13/3 u1 + 19/2 u2 - 7 u3
///    + 11/6 u4) / a. Velocity errors at 500 / 1000 / 2000 Hz: scanned
///    cabinet 0.22 / 0.13 / 0.15, perturbed 25 cm box 0.13 / 0.09 / 0.13
///    (cap 0.1 wavelengths: 0.28 at 2 kHz on the box; no cap: 0.86). Above
///    `compress_above` unknowns W is an H-matrix on those entries (its rows'
///    points lie up to 4 a off the surface: `row_offset_m`).
/// Also the check: the same stencil with its spacing 1.5 times wider, at up
/// to 400 collocation points (`check_rows`), for the stencil error's
/// estimate (holography_uncertainty), and W's own rows there.
void velocity_operator(HolographyModel& m, const HolographyOptions& o) {
  const BemProblem& P = m.problem;
  const double k = m.wavenumber, eta = m.eta;
  const int n = P.unknowns();
  const std::vector<double> h = unknown_size(P);
  const cd to_v(0, 1.0 / (2.0 * M_PI * m.frequency_hz * o.medium.density_kg_m3));  // V_n = i (du/dn) / (w rho)
  std::vector<int>& rows = m.velocity_check_rows;
  rows.clear();
  const int stride = std::max(1, (n + kCheckRows - 1) / kCheckRows);
  for (int i = 0; i < n; i += stride) rows.push_back(i);
  const long c = long(rows.size());
  m.velocity_check = Eigen::MatrixXcd::Zero(c, n);
  auto offsets = [&](const std::vector<int>* at, auto&& distance) {
    std::vector<Vec3> off;
    const int count = at ? int(at->size()) : n;
    for (int j = 0; j < count; ++j) {
      const int i = at ? (*at)[size_t(j)] : j;
      off.push_back(P.collocation_m[size_t(i)] + distance(i) * P.collocation_normal[size_t(i)]);
    }
    return off;
  };
  if (eta > 0) {
    double a = 0;
    for (double x : h) a += x / double(n);
    a = std::min(a, 0.07 * 2 * M_PI / k);  // the cubic spans 4 a <= 0.28 wavelengths
    const double b = kCheckSpacing * a;
    const bool compress = o.compress_above >= 0 && n > o.compress_above;
    if (!compress) m.velocity = Eigen::MatrixXcd::Zero(n, n);
    for (int q = 0; q < 4; ++q) {
      const auto at = [&](double s) { return [s, q](int) { return (q + 1) * s; }; };
      if (!compress)
        m.velocity += kStencil[q] * transfer(P, offsets(nullptr, at(a)), k, o.quadrature_tolerance, eta, o.threads);
      m.velocity_check += kStencil[q] * transfer(P, offsets(&rows, at(b)), k, o.quadrature_tolerance, eta, o.threads);
    }
    m.velocity_check *= to_v / b;
    if (!compress) {
      m.velocity *= to_v / a;
      m.velocity_rows = m.velocity(rows, Eigen::all);
      m.velocity_bytes = double(m.velocity.size()) * sizeof(cd);
      return;
    }
    HMatrixOptions ho;
    ho.tolerance = o.compression_tolerance;
    ho.threads = o.threads;
    ho.row_offset_m = 4 * a;
    auto W = std::make_shared<const HMatrix>(P, VelocityEntries(P, k, eta, a, o.quadrature_tolerance, to_v / a), ho);
    m.velocity_bytes = W->stats().dense_bytes + W->stats().low_rank_bytes;
    m.velocity_rows = W->rows(rows);
    m.velocity_compressed = std::move(W);
    return;
  }
  BemMatrix S, K;
  bem_assemble_operators(P, k, solve_options(o), S, K);
  const double frac[3] = {0.3, 0.6, 0.9}, coef[3] = {18.0, -9.0, 2.0};
  Eigen::MatrixXcd& W = m.velocity;
  W = -11.0 * Eigen::MatrixXcd(S);
  for (long j = 0; j < c; ++j) m.velocity_check.row(j) = W.row(rows[size_t(j)]);
  for (int q = 0; q < 3; ++q) {
    W += coef[q] * transfer(P, offsets(nullptr, [&](int i) { return frac[q] * h[size_t(i)]; }), k,
                            o.quadrature_tolerance, 0.0, o.threads);
    m.velocity_check +=
        coef[q] * transfer(P, offsets(&rows, [&](int i) { return kCheckSpacing * frac[q] * h[size_t(i)]; }), k,
                           o.quadrature_tolerance, 0.0, o.threads);
  }
  for (int i = 0; i < n; ++i) W.row(i) *= to_v / (6.0 * frac[0] * h[size_t(i)]);
  for (long j = 0; j < c; ++j)
    m.velocity_check.row(j) *= to_v / (6.0 * kCheckSpacing * frac[0] * h[size_t(rows[size_t(j)])]);
  m.velocity_rows = W(rows, Eigen::all);
  m.velocity_bytes = double(W.size()) * sizeof(cd);
}

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

}  // namespace

HolographyLayer holography_layer_from_string(const std::string& text, const std::string& field) {
  if (text == "single") return HolographyLayer::Single;
  if (text == "combined") return HolographyLayer::Combined;
  throw InputError("", 0, field, "expected single or combined", text);
}
const char* to_string(HolographyLayer layer) { return layer == HolographyLayer::Combined ? "combined" : "single"; }

Eigen::MatrixXcd velocity_times(const HolographyModel& m, const Eigen::MatrixXcd& X) {
  if (!m.velocity_compressed) return m.velocity * X;
  Eigen::MatrixXcd Y;
  m.velocity_compressed->apply(X, Y);
  return Y;
}

void HolographyOptions::validate() const {
  if (!(std::isfinite(quadrature_tolerance) && quadrature_tolerance > 0 && quadrature_tolerance < 1))
    throw InputError("", 0, "quadrature_tolerance", "must be in (0, 1)", fmt::format("{}", quadrature_tolerance));
  if (threads < 1) throw InputError("", 0, "threads", "must be at least 1", fmt::format("{}", threads));
  if (!(std::isfinite(compression_tolerance) && compression_tolerance > 0 && compression_tolerance <= 0.1))
    throw InputError("", 0, "compression_tolerance", "must be in (0, 0.1]", fmt::format("{}", compression_tolerance));
  if (!(std::isfinite(eta_factor) && eta_factor > 0))
    throw InputError("", 0, "eta_factor", "must be positive", fmt::format("{}", eta_factor));
  medium.validate();
}

HolographyModel holography_model(const TriMesh& surface, const std::vector<Vec3>& points, double f,
                                 const HolographyOptions& o, const std::string& source) {
  o.validate();
  const auto t0 = std::chrono::steady_clock::now();
  if (points.empty()) throw InputError(source, 0, "points", "no measurement point");
  if (!(std::isfinite(f) && f > 0))
    throw InputError(source, 0, "frequency_hz", "must be positive", fmt::format("{}", f));
  HolographyModel m;
  m.problem = bem_problem(surface, o.surface, source);
  for (size_t i = 0; i < points.size(); ++i)
    if (inside_closed_mesh(m.problem.mesh, points[i]))
      throw InputError(source, 0, fmt::format("points[{}]", i),
                       fmt::format("measurement point ({:.4f}, {:.4f}, {:.4f}) m lies inside the object's surface",
                                   points[i].x(), points[i].y(), points[i].z()));
  m.frequency_hz = f;
  m.wavenumber = o.medium.wavenumber(f);
  m.points_m = points;
  m.layer = o.layer;
  m.eta = o.layer == HolographyLayer::Combined ? o.eta_factor * m.wavenumber : 0.0;
  m.transfer = transfer(m.problem, points, m.wavenumber, o.quadrature_tolerance, m.eta, o.threads);
  velocity_operator(m, o);
  m.svd = tikhonov_svd(m.transfer);
  m.time_s = seconds_since(t0);
  return m;
}

HolographyResult holography_solve(std::shared_ptr<const HolographyModel> model, const std::vector<cd>& p,
                                  const HolographyOptions& o, const std::string& source) {
  const HolographyModel& m = *model;
  if (p.size() != m.points_m.size())
    throw InputError(source, 0, "pressures", fmt::format("{} points but {} pressures", m.points_m.size(), p.size()));
  HolographyResult r;
  r.model = std::move(model);
  const Eigen::VectorXcd b = Eigen::Map<const Eigen::VectorXcd>(p.data(), long(p.size()));
  r.fit = solve_tikhonov(m.svd, m.transfer, b, o.regularisation);
  r.density = r.fit.x;
  const Eigen::VectorXcd v = velocity_times(m, r.density), fitted = m.transfer * r.density;
  r.normal_velocity.assign(v.data(), v.data() + v.size());
  r.fitted_pa.assign(fitted.data(), fitted.data() + fitted.size());
  r.measured_pa = p;
  return r;
}

HolographyResult holography_fit(const TriMesh& surface, const std::vector<Vec3>& points, const std::vector<cd>& p,
                                double f, const HolographyOptions& o, const std::string& source) {
  if (points.size() != p.size())
    throw InputError(source, 0, "pressures", fmt::format("{} points but {} pressures", points.size(), p.size()));
  return holography_solve(std::make_shared<const HolographyModel>(holography_model(surface, points, f, o, source)), p,
                          o, source);
}

std::vector<cd> holography_predict(const HolographyResult& r, const std::vector<Vec3>& targets,
                                   const HolographyOptions& o) {
  return bem_predict(r.model->problem, as_solution(r), targets, solve_options(o));
}

namespace {

/// The stated noise per datum (relative noise and the position error through
/// the fitted field's gradient, by central differences of the model) and the
/// data perturbation of each stated rigid turn (sigma times the gradient
/// along the rotation, at its points). `noise_scale` > 1 when the residual
/// exceeds what the noise explains (|b - T sigma|^2 ~ (M - dof) mean(c)).
struct DataNoise {
  Eigen::VectorXd sd;                   ///< per datum, independent
  std::vector<Eigen::VectorXcd> turns;  ///< one shared draw each
  double noise_scale = 1;
};

DataNoise data_noise(const HolographyResult& r, const MeasurementNoise& noise, const HolographyOptions& o) {
  const HolographyModel& m = *r.model;
  const long M = long(m.points_m.size());
  const double h = 1e-4;
  std::vector<Vec3> shifted;
  for (const Vec3& x : m.points_m)
    for (int a = 0; a < 3; ++a) {
      shifted.push_back(x + h * Vec3::Unit(a));
      shifted.push_back(x - h * Vec3::Unit(a));
    }
  const std::vector<cd> ps = holography_predict(r, shifted, o);
  auto grad = [&](long i) {
    Eigen::Vector3cd g;
    for (int a = 0; a < 3; ++a) g(a) = (ps[size_t(6 * i + 2 * a)] - ps[size_t(6 * i + 2 * a + 1)]) / (2 * h);
    return g;
  };
  DataNoise out;
  Eigen::VectorXd c(M);
  for (long i = 0; i < M; ++i)
    c(i) = noise.relative * noise.relative * std::norm(r.fitted_pa[size_t(i)]) +
           noise.position_m * noise.position_m * grad(i).squaredNorm();
  for (const RigidTurnError& t : noise.turns) {
    Eigen::VectorXcd g = Eigen::VectorXcd::Zero(M);
    const Vec3 axis = t.axis_dir.normalized();
    for (int i : t.points)
      if (i >= 0 && i < M)
        g(i) = t.sigma_rad * axis.cross(m.points_m[size_t(i)] - t.axis_point).cast<cd>().dot(grad(i));  // no conjugate
    out.turns.push_back(std::move(g));
  }
  const double expected = std::max(1e-300, (double(M) - r.fit.dof) * c.mean());
  double res2 = 0;
  for (long i = 0; i < M; ++i) res2 += std::norm(r.measured_pa[size_t(i)] - r.fitted_pa[size_t(i)]);
  out.noise_scale = std::max(1.0, std::sqrt(res2 / expected));
  out.sd = c.cwiseSqrt() * out.noise_scale;
  return out;
}

/// Empirical-Bayes prior of the density (column-scaled, y = D sigma) in the
/// SVD basis of T: mode i of y has variance tau^2 (s_i / s_1)^(2 alpha) (a
/// smoothness prior: the modes the data see least carry least; alpha = 0 is
/// white), so that the data's coefficients beta_i = U_i^H b have variance
/// tau^2 s_i^2 (s_i / s_1)^(2 alpha) + s2_i (s2_i the noise's along U_i;
/// taken as independent); (tau, alpha) maximise their likelihood (alpha on a grid in
/// [0, 4], log tau on a grid, then golden-section refinement). The null
/// space of T gets no variance unless alpha = 0.
///
/// The data cannot tell the exponent of the modes the regularisation damps
/// (filter factor below 1/2, s < s_break = sqrt(mu)): the marginal
/// likelihood changes by about one over a tail exponent from 0 to 4 on the
/// scanned cabinet. Yet that tail is the near field's and the velocity's
/// error: a smooth object's density (a sphere's) follows the head's
/// exponent, an object with edges and corners (the box, the cabinet) has a
/// rougher one. The draws therefore integrate over it: draw d of `draws`
/// has the tail exponent alpha u_d below s_break (continuous at it), u_d =
/// frac(1/2 + d / phi) spread evenly over [0, 1) by every prefix of the
/// draws (the hole's calibration uses the first 100): from the head's
/// smoothness down to white.
struct Prior {
  double tau = 0, alpha = 0;
  double s_break = 0;     ///< below it the tail exponent applies
  double alpha_tail = 0;  ///< the tail's exponent (set per draw; alpha: no break)
  double head(double s, double s1) const { return tau * tau * (alpha > 0 ? std::pow(s / s1, 2 * alpha) : 1.0); }
  double variance(double s, double s1) const {
    if (!(s < s_break) || alpha_tail == alpha) return head(s, s1);
    return head(s_break, s1) * std::pow(s / s_break, 2 * alpha_tail);
  }
  /// The prior of draw d: its tail exponent, spread over [0, alpha].
  Prior of_draw(long d) const {
    Prior p = *this;
    const double u = 0.5 + double(d) * 0.6180339887498949;
    p.alpha_tail = alpha * (u - std::floor(u));
    return p;
  }
};

Prior prior_of(const TikhonovSvd& svd, const Eigen::VectorXcd& b, const Eigen::VectorXd& s2) {
  const Eigen::VectorXd beta2 = (svd.U.adjoint() * b).cwiseAbs2();
  const long k = svd.s.size();
  Prior best;
  if (k == 0 || svd.s(0) <= 0) return best;
  const double s1 = svd.s(0);
  auto nll = [&](double lt, double alpha) {
    const Prior p{std::exp(lt), alpha};
    double v = 0;
    for (long i = 0; i < k; ++i) {
      const double var = p.variance(svd.s(i), s1) * svd.s(i) * svd.s(i) + s2(i);
      v += std::log(var) + beta2(i) / var;
    }
    return v;
  };
  const double l0 = std::log(std::max(1e-300, b.norm()) / s1), step = std::log(10.0) / 10;
  double fbest = 1e300, lbest = l0;
  for (double alpha = 0; alpha <= 4.0 + 1e-9; alpha += 0.1)
    for (double lt = l0 - 6 * std::log(10.0); lt <= l0 + 6 * std::log(10.0); lt += step) {
      const double v = nll(lt, alpha);
      if (v < fbest) fbest = v, lbest = lt, best.alpha = alpha;
    }
  double a = lbest - step, c = lbest + step;
  const double gr = 0.5 * (std::sqrt(5.0) - 1);
  for (int it = 0; it < 40; ++it) {
    const double x1 = c - gr * (c - a), x2 = a + gr * (c - a);
    if (nll(x1, best.alpha) < nll(x2, best.alpha))
      c = x2;
    else
      a = x1;
  }
  best.tau = std::exp(0.5 * (a + c));
  best.alpha_tail = best.alpha;
  return best;
}

Eigen::MatrixXcd complex_normal(long rows, long cols, Rng& rng) {
  std::normal_distribution<double> N(0.0, std::sqrt(0.5));
  Eigen::MatrixXcd Z(rows, cols);
  for (long j = 0; j < cols; ++j)
    for (long i = 0; i < rows; ++i) Z(i, j) = cd(N(rng), N(rng));
  return Z;
}

/// Complex normal draws (rows x draws) scaled per draw and row by the prior's
/// standard deviation over the singular value of that row's mode (`sv`,
/// relative to `sv1`; `divide`: over the singular value, for modes drawn
/// through F^H; modes below 1e-7 sv1 get none).
Eigen::MatrixXcd prior_modes(const Prior& prior, const Eigen::VectorXd& sv, double sv1, bool divide, long draws,
                             Rng& rng) {
  Eigen::MatrixXcd Z = complex_normal(sv.size(), draws, rng);
  for (long d = 0; d < draws; ++d) {
    const Prior p = prior.of_draw(d);
    for (long i = 0; i < sv.size(); ++i) {
      const double si = sv(i);
      if (divide)
        Z(i, d) *= si > 1e-7 * sv1 ? std::sqrt(p.variance(si, sv1)) / si : 0.0;
      else
        Z(i, d) *= std::sqrt(p.variance(si, sv1));
    }
  }
  return Z;
}

/// Per quantity: the relative L2 norm of each draw's error, the RMS error per row.
void band_of(const Eigen::MatrixXcd& errors, const Eigen::VectorXcd& value, std::vector<double>& rel,
             std::vector<double>& row_rms) {
  const double norm = std::max(1e-300, value.norm());
  rel.clear();
  for (long d = 0; d < errors.cols(); ++d) rel.push_back(errors.col(d).norm() / norm);
  row_rms.assign(size_t(errors.rows()), 0.0);
  for (long t = 0; t < errors.rows(); ++t)
    row_rms[size_t(t)] = errors.cols() > 0 ? errors.row(t).norm() / std::sqrt(double(errors.cols())) : 0.0;
}

/// Leave-patch-out calibration of the prior's scale for a hole: `patches`
/// patches of measured points, each as many as the hole's and about one
/// point (farthest-point centres, a seeded start), are left out in turn; the
/// rest, solved at the data's lambda, predicts the patch. rho scales the
/// prior's variance so that the predicted mean square error in the patches
/// (prior part times rho, plus the noise's, plus the patch data's own noise)
/// equals the observed one; at least 1, at most 100. In the data space (A =
/// T D^-1, G = A A^H = U S^2 U^H from the model's SVD), the reduced solve's
/// prediction at the patch p from the kept points k is G_pk (G_kk + mu)^-1 b_k
/// (Tikhonov's push-through identity), so no new factorisation of T is
/// needed. `AY` are the data of prior draws of the scaled density (M x draws).
double hole_calibration(const HolographyModel& m, const HolographyResult& r, const DataNoise& dn, int hole,
                        const Eigen::MatrixXcd& AY, double mu, int patches, Rng& rng) {
  const TikhonovSvd& svd = m.svd;
  const long M = long(m.points_m.size()), draws = AY.cols();
  if (hole <= 0 || M < 4 * long(hole) || svd.U.rows() != M) return 1.0;
  const Eigen::MatrixXcd G = svd.U * svd.s.cwiseAbs2().cast<cd>().asDiagonal() * svd.U.adjoint();
  const Eigen::VectorXcd b = Eigen::Map<const Eigen::VectorXcd>(r.measured_pa.data(), M);
  Eigen::MatrixXcd noise = dn.sd.cast<cd>().asDiagonal() * complex_normal(M, draws, rng);
  if (!dn.turns.empty()) {  // each turn's shared rotation, a real N(0, 1) per draw
    const Eigen::MatrixXcd xi = complex_normal(long(dn.turns.size()), draws, rng) * std::sqrt(2.0);
    for (size_t t = 0; t < dn.turns.size(); ++t) noise += dn.turns[t] * xi.row(long(t)).real().cast<cd>();
  }
  std::vector<double> dist(size_t(M), 1e300);
  long c = std::uniform_int_distribution<long>(0, M - 1)(rng);
  double obs = 0, pred_prior = 0, pred_rest = 0;
  for (int k = 0; k < patches; ++k) {
    std::vector<std::pair<double, long>> by;
    for (long i = 0; i < M; ++i) by.push_back({(m.points_m[size_t(i)] - m.points_m[size_t(c)]).squaredNorm(), i});
    std::partial_sort(by.begin(), by.begin() + hole, by.end());
    std::vector<char> in(size_t(M), 0);
    for (int j = 0; j < hole; ++j) in[size_t(by[size_t(j)].second)] = 1;
    std::vector<long> keep, patch;
    for (long i = 0; i < M; ++i) (in[size_t(i)] ? patch : keep).push_back(i);
    const long K = long(keep.size()), P = long(patch.size());
    Eigen::MatrixXcd Gkk(K, K), Gpk(P, K);
    for (long i = 0; i < K; ++i)
      for (long j = 0; j < K; ++j) Gkk(i, j) = G(keep[size_t(i)], keep[size_t(j)]);
    for (long i = 0; i < P; ++i)
      for (long j = 0; j < K; ++j) Gpk(i, j) = G(patch[size_t(i)], keep[size_t(j)]);
    Gkk.diagonal().array() += mu;
    const Eigen::LLT<Eigen::MatrixXcd> llt(Gkk);
    auto rows = [](const Eigen::MatrixXcd& X, const std::vector<long>& idx) {
      Eigen::MatrixXcd out(long(idx.size()), X.cols());
      for (size_t i = 0; i < idx.size(); ++i) out.row(long(i)) = X.row(idx[i]);
      return out;
    };
    const Eigen::MatrixXcd bk = rows(b, keep), bp = rows(b, patch);
    obs += (Gpk * llt.solve(bk) - bp).squaredNorm();
    pred_prior += (Gpk * llt.solve(rows(AY, keep)) - rows(AY, patch)).squaredNorm() / double(draws);
    // The noise's share: propagated from the kept points, and the patch data's own (the same draws).
    pred_rest += (Gpk * llt.solve(rows(noise, keep)) - rows(noise, patch)).squaredNorm() / double(draws);
    // The next patch: the measured point farthest from the patches so far.
    for (long i = 0; i < M; ++i)
      dist[size_t(i)] = std::min(dist[size_t(i)], (m.points_m[size_t(i)] - m.points_m[size_t(c)]).squaredNorm());
    c = long(std::max_element(dist.begin(), dist.end()) - dist.begin());
  }
  if (!(pred_prior > 0)) return 1.0;
  return std::clamp((obs - pred_rest) / pred_prior, 1.0, 100.0);
}

/// The velocity stencil's error, relative: Richardson's estimate from the
/// check stencil (spacing 1.5 a) against W's (a) on the density, |W_c sigma -
/// W sigma| / (1.5^p - 1) over |W sigma| at the check's rows, p =
/// kStencilOrder. The difference also carries the propagated data noise
/// (R delta_b, the draws' noise part `En`; the regularisation's part of the
/// error is what the estimate lacks, not what it carries), whose mean
/// square share is taken off: |D sigma|^2 - mean |D En_d|^2, D = W_c - W at
/// the rows. Against the true error with noise-free
/// data: 0.063 / 0.108 for 0.077 / 0.105 on the 25 cm box at 1 / 2 kHz,
/// 0.031 / 0.104 for 0.038 / 0.098 on the scanned cabinet.
double velocity_stencil_error(const HolographyModel& m, const HolographyResult& r, const Eigen::MatrixXcd& En) {
  const long c = long(m.velocity_check_rows.size());
  if (c == 0 || m.velocity_check.cols() != r.density.size()) return 0.0;
  const Eigen::MatrixXcd D = m.velocity_check - m.velocity_rows;
  double norm = 0;
  for (int i : m.velocity_check_rows) norm += std::norm(r.normal_velocity[size_t(i)]);
  if (!(norm > 0)) return 0.0;
  double diff = (D * r.density).squaredNorm();
  if (En.cols() > 0) diff -= (D * En).squaredNorm() / double(En.cols());
  return std::sqrt(std::max(0.0, diff) / norm) / (std::pow(kCheckSpacing, kStencilOrder) - 1.0);
}

}  // namespace

std::vector<HolographyUncertainty> holography_uncertainty_sets(const HolographyResult& r,
                                                               const std::vector<std::vector<Vec3>>& target_sets,
                                                               const MeasurementNoise& noise,
                                                               const HolographyOptions& o, int draws, Rng& rng) {
  const HolographyModel& m = *r.model;
  const TikhonovSvd& svd = m.svd;
  const long M = long(m.points_m.size()), k = svd.s.size(), N = svd.V.rows();
  const DataNoise dn = data_noise(r, noise, o);
  // Filter factors at the fit's lambda (as solve_tikhonov): f, and g = f / s.
  const double s1 = k > 0 ? svd.s(0) : 0.0, mu = r.fit.lambda * s1 * r.fit.lambda * s1;
  Eigen::VectorXd f(k), g(k);
  for (long i = 0; i < k; ++i) {
    const double si = svd.s(i);
    f(i) = mu > 0 ? si * si / (si * si + mu) : (si > 1e-14 * s1 ? 1.0 : 0.0);
    g(i) = si > 0 ? f(i) / si : 0.0;
  }
  const Eigen::VectorXcd b = Eigen::Map<const Eigen::VectorXcd>(r.measured_pa.data(), M);
  // White noise of the stated mean variance in every mode (the turns' share is small).
  Prior prior = prior_of(svd, b, Eigen::VectorXd::Constant(k, dn.sd.squaredNorm() / double(std::max<long>(1, M))));
  prior.s_break = std::sqrt(mu);
  // Error draws in the scaled coordinates: the regularisation's error
  // (R T - I) y for y from the prior (the damped modes and the null space of
  // T, which the data cannot see), plus the propagated data noise R delta_b.
  Eigen::MatrixXcd E(N, 0), E_noise(N, 0);  // the error draws, and their propagated-noise part
  double calibration = 1;
  if (draws > 0) {
    // The prior's draw: in the SVD basis of the whole measurement surface's
    // transfer (the measured points and the unmeasured ones, column-scaled as
    // T), so that what a hole hides is as likely as what the data see; white
    // (alpha = 0) draws fill the null space of T as well.
    Eigen::MatrixXcd Y;
    if (prior.alpha == 0) {
      Y = prior.tau * complex_normal(N, draws, rng);
    } else if (noise.unmeasured_m.empty()) {
      Y = svd.V * prior_modes(prior, svd.s, s1, false, draws, rng);
    } else {
      // The whole surface's scaled transfer F = [A; A_u] and its modes from
      // the Gram matrix F F^H = W diag(s^2) W^H (F has far fewer rows than
      // columns here): mode i of y is F^H w_i / s_i.
      const long H = long(noise.unmeasured_m.size());
      Eigen::MatrixXcd F(M + H, N);
      F.topRows(M) = m.transfer * svd.scale.cwiseInverse().asDiagonal();
      F.bottomRows(H) =
          transfer(m.problem, noise.unmeasured_m, m.wavenumber, o.quadrature_tolerance, m.eta, o.threads) *
          svd.scale.cwiseInverse().asDiagonal();
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXcd> es(F * F.adjoint());
      const Eigen::VectorXd sf = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
      const double sf1 = sf.maxCoeff();
      Prior whole = prior;
      whole.s_break = prior.s_break * sf1 / s1;  // the same filter factor on the whole surface's scale
      Y = F.adjoint() * (es.eigenvectors() * prior_modes(whole, sf, sf1, true, draws, rng));
    }
    if (!noise.unmeasured_m.empty()) {
      const long dc = std::min<long>(draws, 100);
      const Eigen::MatrixXcd AY = m.transfer * (svd.scale.cwiseInverse().cast<cd>().asDiagonal() * Y.leftCols(dc));
      calibration = hole_calibration(m, r, dn, int(noise.unmeasured_m.size()), AY, mu, 16, rng);
      Y *= std::sqrt(calibration);
    }
    const Eigen::MatrixXcd VY = svd.V.adjoint() * Y;
    Eigen::MatrixXcd dB = dn.sd.cast<cd>().asDiagonal() * complex_normal(M, draws, rng);
    if (!dn.turns.empty()) {
      const Eigen::MatrixXcd xi = complex_normal(long(dn.turns.size()), draws, rng) * std::sqrt(2.0);
      for (size_t t = 0; t < dn.turns.size(); ++t) dB += dn.turns[t] * xi.row(long(t)).real().cast<cd>();
    }
    const Eigen::MatrixXcd modes =
        (f.array() - 1.0).matrix().cast<cd>().asDiagonal() * VY + g.cast<cd>().asDiagonal() * (svd.U.adjoint() * dB);
    E = svd.V * modes - (Y - svd.V * VY);
    E = svd.scale.cwiseInverse().cast<cd>().asDiagonal() * E;  // to the density sigma = D^-1 y
    E_noise = svd.scale.cwiseInverse().cast<cd>().asDiagonal() *
              (svd.V * (g.cast<cd>().asDiagonal() * (svd.U.adjoint() * dB)));
  }
  HolographyUncertainty base;
  base.noise_scale = dn.noise_scale;
  base.prior_scale = prior.tau;
  base.prior_alpha = prior.alpha;
  base.prior_calibration = calibration;
  {
    const Eigen::VectorXcd v =
        Eigen::Map<const Eigen::VectorXcd>(r.normal_velocity.data(), long(r.normal_velocity.size()));
    std::vector<double> rel;
    band_of(velocity_times(m, E), v, rel, base.velocity_std_m_s);
    base.velocity_stencil_rel = velocity_stencil_error(m, r, E_noise);
    const double stencil_rms = base.velocity_stencil_rel * v.norm() / std::sqrt(double(std::max<long>(1, v.size())));
    for (double& x : rel) x = std::hypot(x, base.velocity_stencil_rel);
    for (double& x : base.velocity_std_m_s) x = std::hypot(x, stencil_rms);
    base.velocity_rel_median = quantile(rel, 0.5);
    base.velocity_rel_p90 = quantile(rel, 0.9);
  }
  std::vector<HolographyUncertainty> out(target_sets.size(), base);
  for (size_t s = 0; s < target_sets.size(); ++s) {
    const Eigen::MatrixXcd Pt =
        transfer(m.problem, target_sets[s], m.wavenumber, o.quadrature_tolerance, m.eta, o.threads);
    std::vector<double> rel;
    band_of(Pt * E, Pt * r.density, rel, out[s].pressure_std_pa);
    out[s].pressure_rel_median = quantile(rel, 0.5);
    out[s].pressure_rel_p90 = quantile(rel, 0.9);
  }
  return out;
}

HolographyUncertainty holography_uncertainty(const HolographyResult& r, const std::vector<Vec3>& targets,
                                             const MeasurementNoise& noise, const HolographyOptions& o, int draws,
                                             Rng& rng) {
  return holography_uncertainty_sets(r, {targets}, noise, o, draws, rng).front();
}

}  // namespace metrobot::acoustics
