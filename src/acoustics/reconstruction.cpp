#include "metrobot/acoustics/reconstruction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <Eigen/QR>
#include <Eigen/SVD>

#include "metrobot/core/error.hpp"
#include "metrobot/core/strings.hpp"

namespace metrobot::acoustics {

Regularisation parse_regularisation(const std::string& text, const std::string& field) {
  const std::string t = lower(text);
  Regularisation r;
  if (t == "gcv") return r;
  if (t == "lcurve" || t == "l-curve") {
    r.kind = RegularisationKind::LCurve;
    return r;
  }
  if (t == "none") {
    r.kind = RegularisationKind::None;
    return r;
  }
  if (t.rfind("fixed:", 0) == 0) {
    const std::string v = t.substr(6);
    size_t used = 0;
    double x = -1;
    try {
      x = std::stod(v, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (v.empty() || used != v.size() || !std::isfinite(x) || x < 0)
      throw InputError("", 0, field, "fixed:LAMBDA needs a finite LAMBDA >= 0", text);
    r.kind = RegularisationKind::Fixed;
    r.lambda = x;
    return r;
  }
  throw InputError("", 0, field, "expected gcv, lcurve, none or fixed:LAMBDA", text);
}

std::string to_string(const Regularisation& r) {
  switch (r.kind) {
    case RegularisationKind::Gcv:
      return "gcv";
    case RegularisationKind::LCurve:
      return "lcurve";
    case RegularisationKind::None:
      return "none";
    case RegularisationKind::Fixed:
      return fmt::format("fixed:{}", r.lambda);
  }
  return "?";
}

TikhonovSvd tikhonov_svd(const Eigen::MatrixXcd& A) {
  TikhonovSvd t;
  const Eigen::Index n = A.cols();
  t.scale.resize(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double s = A.col(j).norm();
    t.scale(j) = s > 0 && std::isfinite(s) ? s : 1.0;
  }
  const Eigen::MatrixXcd As = A * t.scale.cwiseInverse().asDiagonal();
  Eigen::BDCSVD<Eigen::MatrixXcd> svd(As, Eigen::ComputeThinU | Eigen::ComputeThinV);
  t.s = svd.singularValues();
  t.U = svd.matrixU();
  t.V = svd.matrixV();
  return t;
}

TikhonovResult solve_tikhonov(const Eigen::MatrixXcd& A, const Eigen::VectorXcd& b, const Regularisation& reg) {
  return solve_tikhonov(tikhonov_svd(A), A, b, reg);
}

TikhonovResult solve_tikhonov(const TikhonovSvd& svd, const Eigen::MatrixXcd& A, const Eigen::VectorXcd& b,
                              const Regularisation& reg) {
  TikhonovResult out;
  const Eigen::Index M = A.rows(), n = A.cols();
  out.underdetermined = n > M;
  const Eigen::VectorXd& scale = svd.scale;
  const Eigen::VectorXd& s = svd.s;
  const Eigen::Index r = s.size();
  const double s1 = r > 0 ? s(0) : 0.0;
  if (!(s1 > 0)) {
    out.x = Eigen::VectorXcd::Zero(n);
    out.residual_rel = 1;
    return out;
  }
  const Eigen::VectorXcd beta = svd.U.adjoint() * b;
  const double perp2 = (b - svd.U * beta).squaredNorm();
  const double smin_keep = 1e-14 * s1;
  double smin = s1;
  for (Eigen::Index i = 0; i < r; ++i)
    if (s(i) > 0) smin = std::min(smin, s(i));
  out.condition = s1 / smin;

  auto filters = [&](double lam, Eigen::VectorXd& f) {
    f.resize(r);
    const double l2 = (lam * s1) * (lam * s1);
    for (Eigen::Index i = 0; i < r; ++i) {
      if (lam > 0)
        f(i) = s(i) * s(i) / (s(i) * s(i) + l2);
      else
        f(i) = s(i) > smin_keep ? 1.0 : 0.0;
    }
  };
  auto stats = [&](double lam, double& res2, double& xn2, double& dof) {
    Eigen::VectorXd f;
    filters(lam, f);
    res2 = perp2;
    xn2 = 0;
    dof = 0;
    for (Eigen::Index i = 0; i < r; ++i) {
      res2 += (1 - f(i)) * (1 - f(i)) * std::norm(beta(i));
      if (s(i) > 0) xn2 += f(i) * f(i) * std::norm(beta(i)) / (s(i) * s(i));
      dof += f(i);
    }
  };
  auto gcv_of = [&](double res2, double dof) {
    const double den = static_cast<double>(M) - dof;
    if (den < 1e-9) return std::numeric_limits<double>::infinity();
    return static_cast<double>(M) * res2 / (den * den);
  };

  double lambda = 0;
  if (reg.kind == RegularisationKind::Fixed) {
    lambda = reg.lambda;
  } else if (reg.kind == RegularisationKind::Gcv || reg.kind == RegularisationKind::LCurve) {
    const int per_decade = 20;
    const double lo = -14, hi = 1;
    const int count = static_cast<int>((hi - lo) * per_decade) + 1;
    std::vector<double> rho(count), eta(count);
    double best = std::numeric_limits<double>::infinity();
    int best_i = 0;
    for (int i = 0; i < count; ++i) {
      const double lam = std::pow(10.0, lo + i / static_cast<double>(per_decade));
      double res2, xn2, dof;
      stats(lam, res2, xn2, dof);
      const double g = gcv_of(res2, dof);
      out.curve_lambda.push_back(lam);
      out.curve_gcv.push_back(g);
      rho[i] = 0.5 * std::log(std::max(res2, 1e-300));
      eta[i] = 0.5 * std::log(std::max(xn2, 1e-300));
      if (g < best) {
        best = g;
        best_i = i;
      }
    }
    if (reg.kind == RegularisationKind::Gcv) {
      lambda = out.curve_lambda[best_i];
      // A minimum in the last two grid points: every component is filtered out
      // (lambda >= ~s_1), the "fit" is the zero field. That is a failure of the
      // model (e.g. more unknowns than the data resolve), never a choice.
      out.at_upper_border = best_i >= count - 2;
    } else {
      // Maximum curvature of the L-curve (Hansen): kappa = (rho' eta'' - rho'' eta') / (rho'^2 + eta'^2)^{3/2}.
      double kbest = -std::numeric_limits<double>::infinity();
      int ki = count / 2;
      for (int i = 1; i + 1 < count; ++i) {
        const double r1 = 0.5 * (rho[i + 1] - rho[i - 1]), e1 = 0.5 * (eta[i + 1] - eta[i - 1]);
        const double r2 = rho[i + 1] - 2 * rho[i] + rho[i - 1], e2 = eta[i + 1] - 2 * eta[i] + eta[i - 1];
        const double den = std::pow(r1 * r1 + e1 * e1, 1.5);
        if (!(den > 1e-30)) continue;
        const double kap = (r1 * e2 - r2 * e1) / den;
        if (kap > kbest) {
          kbest = kap;
          ki = i;
        }
      }
      lambda = out.curve_lambda[ki];
      out.at_upper_border = ki >= count - 3;
    }
  }

  Eigen::VectorXd f;
  filters(lambda, f);
  Eigen::VectorXcd w(r);
  for (Eigen::Index i = 0; i < r; ++i) w(i) = s(i) > 0 ? beta(i) * (f(i) / s(i)) : cd(0);
  const Eigen::VectorXcd y = svd.V * w;
  out.x = y.cwiseQuotient(scale.cast<cd>());
  double res2, xn2, dof;
  stats(lambda, res2, xn2, dof);
  out.lambda = lambda;
  out.dof = dof;
  out.gcv = gcv_of(res2, dof);
  out.solution_norm = y.norm();
  const double bn = b.norm();
  out.residual_rel = bn > 0 ? (A * out.x - b).norm() / bn : 0.0;
  return out;
}

cd sph_hankel2(int n, double x) {
  return {std::sph_bessel(static_cast<unsigned>(n), x), -std::sph_neumann(static_cast<unsigned>(n), x)};
}

cd spherical_harmonic(int n, int m, double theta, double phi) {
  const int am = std::abs(m);
  const cd y =
      std::sph_legendre(static_cast<unsigned>(n), static_cast<unsigned>(am), theta) * std::exp(cd(0, am * phi));
  if (m >= 0) return y;
  return (am % 2 ? -1.0 : 1.0) * std::conj(y);
}

namespace {
constexpr ReconstructionMethod kMethods[] = {ReconstructionMethod::Expansion, ReconstructionMethod::EquivalentSources,
                                             ReconstructionMethod::BemCombined, ReconstructionMethod::BemSingle};
}  // namespace

ReconstructionMethod reconstruction_method_from_string(const std::string& text, const std::string& field) {
  const std::string t = lower(text);
  for (ReconstructionMethod m : kMethods)
    if (t == to_string(m)) return m;
  throw InputError("", 0, field, "unknown method (expected one of " + reconstruction_method_names() + ")", text);
}

std::string reconstruction_method_names() {
  std::string out;
  for (ReconstructionMethod m : kMethods) out += (out.empty() ? "" : ", ") + std::string(to_string(m));
  return out;
}

const char* to_string(ReconstructionMethod m) {
  switch (m) {
    case ReconstructionMethod::Expansion:
      return "expansion";
    case ReconstructionMethod::EquivalentSources:
      return "equivalent-sources";
    case ReconstructionMethod::BemCombined:
      return "bem-cl";
    case ReconstructionMethod::BemSingle:
      return "bem-sl";
  }
  return "?";
}

void ReconstructionOptions::validate() const {
  if (order > 60) throw InputError("", 0, "order", "order above 60 is not supported", std::to_string(order));
  if (!(retraction < 0 || (retraction > 0 && retraction < 1)))
    throw InputError("", 0, "retraction",
                     "must lie strictly between 0 and 1 (or be negative: automatic, from the source region)",
                     fmt::format("{}", retraction));
  if (!(source_radius_m < 0 || (std::isfinite(source_radius_m) && source_radius_m > 0)))
    throw InputError("", 0, "source_radius_m", "must be positive (m), or negative for the estimate from the data",
                     fmt::format("{}", source_radius_m));
  if (!center_m.allFinite()) throw InputError("", 0, "center_m", "must be finite");
  medium.validate();
}

int default_expansion_order(double k, double source_radius_m) {
  return std::min(60, static_cast<int>(std::ceil(k * source_radius_m)) + 3);
}

namespace {
void spherical(const Vec3& d, double& r, double& theta, double& phi) {
  r = d.norm();
  theta = r > 0 ? std::acos(std::clamp(d.z() / r, -1.0, 1.0)) : 0.0;
  phi = std::atan2(d.y(), d.x());
}
}  // namespace

Eigen::MatrixXcd transfer_matrix(const FieldModel& model, const std::vector<Vec3>& points_m) {
  const double k = model.wavenumber;
  if (model.method == ReconstructionMethod::Expansion) {
    const int N = model.order;
    Eigen::MatrixXcd A((Eigen::Index)points_m.size(), (N + 1) * (N + 1));
    for (size_t i = 0; i < points_m.size(); ++i) {
      double r, th, ph;
      spherical(points_m[i] - model.center_m, r, th, ph);
      for (int n = 0; n <= N; ++n) {
        const cd h = sph_hankel2(n, k * r);
        for (int m = -n; m <= n; ++m) A((Eigen::Index)i, n * n + n + m) = h * spherical_harmonic(n, m, th, ph);
      }
    }
    return A;
  }
  Eigen::MatrixXcd A((Eigen::Index)points_m.size(), (Eigen::Index)model.sources_m.size());
  for (size_t i = 0; i < points_m.size(); ++i)
    for (size_t j = 0; j < model.sources_m.size(); ++j)
      A((Eigen::Index)i, (Eigen::Index)j) = green(k, (points_m[i] - model.sources_m[j]).norm());
  return A;
}

OrderSelection select_expansion_order(const std::vector<Vec3>& points_m, const std::vector<cd>& pressures_pa, double k,
                                      const Vec3& center_m) {
  OrderSelection out;
  const Eigen::Index M = static_cast<Eigen::Index>(points_m.size());
  double rmin = std::numeric_limits<double>::infinity();
  for (const auto& p : points_m) rmin = std::min(rmin, (p - center_m).norm());
  if (!std::isfinite(rmin)) rmin = 0;
  // Unknowns at most half the data: the fit stays well determined and GCV meaningful.
  int cap = static_cast<int>(std::floor(std::sqrt(0.5 * static_cast<double>(M)))) - 1;
  const int geometric = default_expansion_order(k, rmin);  // the old rule: nothing beyond the measurement radius
  const int nmax = std::max(0, std::min({cap, geometric, 60}));
  const int nmin = std::min(3, nmax);
  Eigen::VectorXcd b(M);
  for (Eigen::Index i = 0; i < M; ++i) b(i) = pressures_pa[static_cast<size_t>(i)];
  // Orders up to `top` first (the QR costs M top^4): a larger range only when
  // the choice comes within 3 orders of it (many points, a large region).
  for (int top = std::min(nmax, 20);; top = std::min(nmax, 2 * top)) {
    FieldModel probe;
    probe.method = ReconstructionMethod::Expansion;
    probe.wavenumber = k;
    probe.center_m = center_m;
    probe.order = top;
    Eigen::MatrixXcd A = transfer_matrix(probe, points_m);
    for (Eigen::Index j = 0; j < A.cols(); ++j) {
      const double s = A.col(j).norm();
      if (s > 0 && std::isfinite(s)) A.col(j) /= s;
    }
    // Nested least-squares fits from one QR: the first p columns (degrees
    // 0..N, p = (N + 1)^2) leave the residual |(Q^H b)_{p..M-1}|.
    Eigen::HouseholderQR<Eigen::MatrixXcd> qr(A);
    const Eigen::VectorXcd qb = qr.householderQ().adjoint() * b;
    std::vector<double> tail(static_cast<size_t>(M) + 1, 0.0);
    for (Eigen::Index i = M - 1; i >= 0; --i) tail[i] = tail[i + 1] + std::norm(qb(i));
    double best = std::numeric_limits<double>::infinity();
    out.orders.clear();
    out.gcv.clear();
    for (int N = nmin; N <= top; ++N) {
      const Eigen::Index p = static_cast<Eigen::Index>(N + 1) * (N + 1);
      const double den = static_cast<double>(M - p);
      const double g =
          den > 0 ? static_cast<double>(M) * tail[p] / (den * den) : std::numeric_limits<double>::infinity();
      out.orders.push_back(N);
      out.gcv.push_back(g);
      best = std::min(best, g);
    }
    out.order = top;
    // The smallest order within 5 % of the minimum: noise-level differences do not buy degrees.
    for (size_t i = 0; i < out.orders.size(); ++i)
      if (out.gcv[i] <= 1.05 * best) {
        out.order = out.orders[i];
        break;
      }
    if (top == nmax || out.order < top - 3) break;
  }
  out.at_data_cap = out.order == nmax && nmax == cap && cap < geometric;
  out.source_radius_m = k > 0 ? std::max(0, out.order - 3) / k : 0.0;
  return out;
}

FieldModel reconstruct(const std::vector<Vec3>& points_m, const std::vector<cd>& pressures_pa, double frequency_hz,
                       const ReconstructionOptions& options) {
  MB_DEMAND(
      options.method == ReconstructionMethod::Expansion || options.method == ReconstructionMethod::EquivalentSources,
      "reconstruct(): BEM methods need a mesh, use bem_solve() (metrobot/acoustics/bem.hpp)");
  FieldModel model;
  model.method = options.method;
  model.wavenumber = options.medium.wavenumber(frequency_hz);
  model.center_m = options.center_m;
  const double k = model.wavenumber;
  // Order the source region calls for (expansion: the model's order;
  // equivalent sources: the radius of their shells).
  bool at_data_cap = false;
  int region_order = 0;
  if (options.order >= 0 && options.method == ReconstructionMethod::Expansion) {
    region_order = options.order;
    model.source_radius_m = options.source_radius_m > 0 ? options.source_radius_m : std::max(0, region_order - 3) / k;
    model.source_radius_estimated = !(options.source_radius_m > 0);
  } else if (options.source_radius_m > 0) {
    model.source_radius_m = options.source_radius_m;
    region_order = default_expansion_order(k, options.source_radius_m);
  } else {
    const OrderSelection sel = select_expansion_order(points_m, pressures_pa, k, options.center_m);
    region_order = sel.order;
    model.source_radius_m = sel.source_radius_m;
    model.source_radius_estimated = true;
    model.order_candidates = sel.orders;
    model.order_gcv = sel.gcv;
    at_data_cap = sel.at_data_cap;
  }
  if (options.method == ReconstructionMethod::Expansion) {
    model.order = region_order;
  } else {
    double rmin = std::numeric_limits<double>::infinity();
    for (const auto& p : points_m) rmin = std::min(rmin, (p - options.center_m).norm());
    // Shell radius: k r_e = N keeps j_n(k r_e) away from its tail for every degree n <= N,
    // at least the source region, and no further out than the former fixed
    // retraction 0.6 (sources close to the measurement points make peaked columns).
    const double r_e = std::min(std::max(region_order / k, model.source_radius_m), 0.6 * rmin);
    size_t idx = 0;
    // One source per distinct measurement point (repeated positions would give equal columns).
    for (const auto& p : points_m) {
      Vec3 y;
      const Vec3 d = p - options.center_m;
      if (options.retraction > 0) {
        y = options.center_m + options.retraction * d;
      } else {
        if (!(d.norm() > 0)) continue;
        y = options.center_m + (idx % 2 ? 0.8 * r_e : r_e) * d.normalized();
      }
      bool dup = false;
      for (const auto& q : model.sources_m)
        if ((q - y).norm() < 1e-12) {
          dup = true;
          break;
        }
      if (!dup) {
        model.sources_m.push_back(y);
        ++idx;
      }
    }
  }
  const Eigen::MatrixXcd A = transfer_matrix(model, points_m);
  Eigen::VectorXcd b((Eigen::Index)pressures_pa.size());
  for (size_t i = 0; i < pressures_pa.size(); ++i) b((Eigen::Index)i) = pressures_pa[i];
  model.solve = solve_tikhonov(A, b, options.regularisation);
  model.coefficients = model.solve.x;

  // What the tool can tell about its own result.
  const auto issue = [&](std::string s) {
    model.reliable = false;
    model.reliability_issues.push_back(std::move(s));
  };
  const double f = frequency_hz;
  if (model.solve.at_upper_border)
    issue(fmt::format(
        "{:g} Hz: {} chose lambda = {:.3g} at the top of its search range (residual {:.3f}): the model "
        "does not explain the data ({} unknowns for {} measurements{})",
        f, to_string(options.regularisation), model.solve.lambda, model.solve.residual_rel, A.cols(), A.rows(),
        options.method == ReconstructionMethod::Expansion ? "; a smaller order or source_radius_m" : ""));
  else if (model.solve.residual_rel > 0.5)
    issue(fmt::format("{:g} Hz: residual {:.3f} of the data: the model does not explain the measurements", f,
                      model.solve.residual_rel));
  if (model.solve.underdetermined && options.regularisation.kind == RegularisationKind::None)
    issue(fmt::format("{:g} Hz: {} unknowns for {} measurements without regularisation (minimum-norm solution)", f,
                      A.cols(), A.rows()));
  else if (model.solve.underdetermined && model.solve.dof > 0.9 * static_cast<double>(A.rows()))
    // More unknowns than data and (almost) every datum used up: the model
    // interpolates the measurements, noise included, and says nothing in between.
    issue(
        fmt::format("{:g} Hz: {} unknowns for {} measurements and {:.0f} effective degrees of freedom: the fit "
                    "interpolates the data (residual {:.3g}) instead of modelling the field{}",
                    f, A.cols(), A.rows(), model.solve.dof, model.solve.residual_rel,
                    options.method == ReconstructionMethod::Expansion ? "; a smaller order or source_radius_m" : ""));
  if (at_data_cap && model.solve.residual_rel > 0.1)
    issue(
        fmt::format("{:g} Hz: the estimated order {} is the largest {} measurements resolve and the residual is "
                    "{:.3f}: the field needs more measurement points",
                    f, region_order, A.rows(), model.solve.residual_rel));
  return model;
}

double validity_radius(const FieldModel& model) {
  if (model.method == ReconstructionMethod::Expansion) return model.source_radius_m;
  double r = 0;
  for (const auto& y : model.sources_m) r = std::max(r, (y - model.center_m).norm());
  return r;
}

std::vector<size_t> invalid_targets(const FieldModel& model, const std::vector<Vec3>& targets_m) {
  const double r = validity_radius(model);
  std::vector<size_t> out;
  for (size_t i = 0; i < targets_m.size(); ++i)
    if ((targets_m[i] - model.center_m).norm() <= r) out.push_back(i);
  return out;
}

std::vector<cd> predict(const FieldModel& model, const std::vector<Vec3>& targets_m) {
  const Eigen::VectorXcd p = transfer_matrix(model, targets_m) * model.coefficients;
  return std::vector<cd>(p.data(), p.data() + p.size());
}

double relative_l2_error(const std::vector<cd>& predicted, const std::vector<cd>& reference) {
  double num = 0, den = 0;
  for (size_t i = 0; i < predicted.size() && i < reference.size(); ++i) {
    num += std::norm(predicted[i] - reference[i]);
    den += std::norm(reference[i]);
  }
  return den > 0 ? std::sqrt(num / den) : std::sqrt(num);
}

}  // namespace metrobot::acoustics
