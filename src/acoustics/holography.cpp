#include "metrobot/acoustics/holography.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include <fmt/format.h>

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
Eigen::MatrixXcd velocity_operator(const BemProblem& P, double k, double eta, double frequency_hz,
                                   const HolographyOptions& o) {
  const int n = P.unknowns();
  const std::vector<double> h = unknown_size(P);
  const cd to_v(0, 1.0 / (2.0 * M_PI * frequency_hz * o.medium.density_kg_m3));  // V_n = i (du/dn) / (w rho)
  Eigen::MatrixXcd W = Eigen::MatrixXcd::Zero(n, n);
  if (eta > 0) {
    double a = 0;
    for (double x : h) a += x / double(n);
    a = std::min(a, 0.07 * 2 * M_PI / k);  // the cubic spans 4 a <= 0.28 wavelengths
    const double w[4] = {-13.0 / 3, 19.0 / 2, -7.0, 11.0 / 6};
    for (int q = 0; q < 4; ++q) {
      std::vector<Vec3> off;
      for (int i = 0; i < n; ++i)
        off.push_back(P.collocation_m[size_t(i)] + (q + 1) * a * P.collocation_normal[size_t(i)]);
      W += w[q] * transfer(P, off, k, o.quadrature_tolerance, eta, o.threads);
    }
    return W * (to_v / a);
  }
  BemMatrix S, K;
  bem_assemble_operators(P, k, solve_options(o), S, K);
  const double frac[3] = {0.3, 0.6, 0.9}, coef[3] = {18.0, -9.0, 2.0};
  W = -11.0 * Eigen::MatrixXcd(S);
  for (int m = 0; m < 3; ++m) {
    std::vector<Vec3> off;
    for (int i = 0; i < n; ++i)
      off.push_back(P.collocation_m[size_t(i)] + frac[m] * h[size_t(i)] * P.collocation_normal[size_t(i)]);
    W += coef[m] * transfer(P, off, k, o.quadrature_tolerance, 0.0, o.threads);
  }
  for (int i = 0; i < n; ++i) W.row(i) *= to_v / (6.0 * frac[0] * h[size_t(i)]);
  return W;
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

void HolographyOptions::validate() const {
  if (!(std::isfinite(quadrature_tolerance) && quadrature_tolerance > 0 && quadrature_tolerance < 1))
    throw InputError("", 0, "quadrature_tolerance", "must be in (0, 1)", fmt::format("{}", quadrature_tolerance));
  if (threads < 1) throw InputError("", 0, "threads", "must be at least 1", fmt::format("{}", threads));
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
  m.velocity = velocity_operator(m.problem, m.wavenumber, m.eta, f, o);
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
  const Eigen::VectorXcd v = m.velocity * r.density, fitted = m.transfer * r.density;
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

/// Standard deviation of each datum from the stated noise (relative noise and
/// the position error through the fitted field's gradient, by central
/// differences of the model), scaled up when the residual exceeds what the
/// noise explains (|b - T sigma|^2 ~ (M - dof) mean(c)).
Eigen::VectorXd data_sigma(const HolographyResult& r, const MeasurementNoise& noise, const HolographyOptions& o,
                           double& noise_scale) {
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
  Eigen::VectorXd c(M);
  for (long i = 0; i < M; ++i) {
    double g2 = 0;
    for (int a = 0; a < 3; ++a) g2 += std::norm((ps[size_t(6 * i + 2 * a)] - ps[size_t(6 * i + 2 * a + 1)]) / (2 * h));
    c(i) =
        noise.relative * noise.relative * std::norm(r.fitted_pa[size_t(i)]) + noise.position_m * noise.position_m * g2;
  }
  const double expected = std::max(1e-300, (double(M) - r.fit.dof) * c.mean());
  double res2 = 0;
  for (long i = 0; i < M; ++i) res2 += std::norm(r.measured_pa[size_t(i)] - r.fitted_pa[size_t(i)]);
  noise_scale = std::max(1.0, std::sqrt(res2 / expected));
  return c.cwiseSqrt() * noise_scale;
}

/// One quantity's band in the basis of the SVD (column-scaled T D^-1 = U S V^H):
/// X maps the scaled SVD coefficients to the quantity (X = Q D^-1 V, Q the
/// quantity's operator on the density), so with beta = U^H delta_b the
/// noise is X diag(f / s) beta, the noise in the plug-in bias estimate X
/// diag((f - 1) f / s) beta, and the bias Q (R T - I) sigma.
struct BandTerms {
  Eigen::MatrixXcd X;
  Eigen::VectorXcd bias, value;
  double noise_b2 = 0;
  std::vector<double> rel;
};

void debias(BandTerms& t) {
  const double n2 = t.bias.squaredNorm();
  t.bias *= n2 > 0 ? std::sqrt(std::max(0.0, n2 - t.noise_b2) / n2) : 0.0;
}

/// Per row of G = X diag(g) U^H: |G_t,:| weighted by the data's sigma.
std::vector<double> row_std(const Eigen::MatrixXcd& X, const Eigen::VectorXd& g, const Eigen::MatrixXcd& U,
                            const Eigen::VectorXd& sd) {
  const Eigen::MatrixXcd G = X * g.asDiagonal() * U.adjoint();
  std::vector<double> out;
  for (long t = 0; t < G.rows(); ++t) out.push_back((G.row(t).cwiseAbs().transpose().cwiseProduct(sd)).norm());
  return out;
}

}  // namespace

std::vector<HolographyUncertainty> holography_uncertainty_sets(const HolographyResult& r,
                                                               const std::vector<std::vector<Vec3>>& target_sets,
                                                               const MeasurementNoise& noise,
                                                               const HolographyOptions& o, int draws, Rng& rng) {
  const HolographyModel& m = *r.model;
  const TikhonovSvd& svd = m.svd;
  const long M = long(m.points_m.size()), k = svd.s.size();
  double noise_scale = 1;
  const Eigen::VectorXd sd = data_sigma(r, noise, o, noise_scale);
  // Filter factors at the fit's lambda (as solve_tikhonov): g = f / s, and
  // (f - 1) g for the bias estimate's noise, (R T - I) R.
  const double s1 = k > 0 ? svd.s(0) : 0.0, mu = r.fit.lambda * s1 * r.fit.lambda * s1;
  Eigen::VectorXd f(k), g(k), gb(k);
  for (long i = 0; i < k; ++i) {
    const double si = svd.s(i);
    f(i) = mu > 0 ? si * si / (si * si + mu) : (si > 1e-14 * s1 ? 1.0 : 0.0);
    g(i) = si > 0 ? f(i) / si : 0.0;
    gb(i) = (f(i) - 1.0) * g(i);
  }
  // The regularisation's bias: E[sigma^] = R T sigma, so it is
  // (R T - I) sigma = D^-1 V diag(f) V^H D sigma - sigma. Its plug-in
  // estimate at sigma^ carries noise, (R T - I) R delta_b, whose mean square
  // is subtracted (an unbiased estimate of the squared bias); the bias
  // vector is scaled to that norm.
  const Eigen::VectorXcd y = svd.scale.cast<cd>().cwiseProduct(r.density);
  const Eigen::VectorXcd bias =
      (svd.V * f.cast<cd>().cwiseProduct(svd.V.adjoint() * y)).cwiseQuotient(svd.scale.cast<cd>()) - r.density;
  const Eigen::MatrixXcd DV = svd.scale.cwiseInverse().asDiagonal() * svd.V;
  // Terms: the velocity first, then each target set's pressure.
  std::vector<BandTerms> terms(1 + target_sets.size());
  terms[0].X = m.velocity * DV;
  terms[0].bias = m.velocity * bias;
  terms[0].value = Eigen::Map<const Eigen::VectorXcd>(r.normal_velocity.data(), long(r.normal_velocity.size()));
  for (size_t s = 0; s < target_sets.size(); ++s) {
    const Eigen::MatrixXcd Pt =
        transfer(m.problem, target_sets[s], m.wavenumber, o.quadrature_tolerance, m.eta, o.threads);
    BandTerms& t = terms[s + 1];
    t.X = Pt * DV;
    t.bias = Pt * bias;
    t.value = Pt * r.density;
  }
  std::normal_distribution<double> N(0.0, std::sqrt(0.5));
  std::vector<Eigen::VectorXcd> betas;
  for (int d = 0; d < draws; ++d) {
    Eigen::VectorXcd db(M);
    for (long i = 0; i < M; ++i) db(i) = sd(i) * cd(N(rng), N(rng));
    Eigen::VectorXcd beta = svd.U.adjoint() * db;
    for (BandTerms& t : terms) t.noise_b2 += (t.X * gb.cast<cd>().cwiseProduct(beta)).squaredNorm() / draws;
    betas.push_back(std::move(beta));
  }
  for (BandTerms& t : terms) {
    debias(t);
    for (const auto& beta : betas)
      t.rel.push_back((t.bias + t.X * g.cast<cd>().cwiseProduct(beta)).norm() / std::max(1e-300, t.value.norm()));
  }
  HolographyUncertainty base;
  base.noise_scale = noise_scale;
  base.velocity_std_m_s = row_std(terms[0].X, g, svd.U, sd);
  base.velocity_rel_median = quantile(terms[0].rel, 0.5);
  base.velocity_rel_p90 = quantile(terms[0].rel, 0.9);
  std::vector<HolographyUncertainty> out(target_sets.size(), base);
  for (size_t s = 0; s < target_sets.size(); ++s) {
    out[s].pressure_std_pa = row_std(terms[s + 1].X, g, svd.U, sd);
    out[s].pressure_rel_median = quantile(terms[s + 1].rel, 0.5);
    out[s].pressure_rel_p90 = quantile(terms[s + 1].rel, 0.9);
  }
  return out;
}

HolographyUncertainty holography_uncertainty(const HolographyResult& r, const std::vector<Vec3>& targets,
                                             const MeasurementNoise& noise, const HolographyOptions& o, int draws,
                                             Rng& rng) {
  return holography_uncertainty_sets(r, {targets}, noise, o, draws, rng).front();
}

}  // namespace metrobot::acoustics
