#include "metrobot/calibration/identification.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <boost/math/special_functions/gamma.hpp>

#include "metrobot/core/error.hpp"

namespace metrobot::calib {

void IdentifyOptions::validate() const {
  if (!(robust_scale_m > 0 && robust_scale_m < 1))
    throw InputError("", 0, "robust_scale_m", "must be in (0, 1) m", std::to_string(robust_scale_m));
  if (max_iterations < 1) throw InputError("", 0, "max_iterations", "must be >= 1", std::to_string(max_iterations));
  if (!(rank_tolerance > 0 && rank_tolerance < 1e-2))
    throw InputError("", 0, "rank_tolerance", "must be in (0, 1e-2)", std::to_string(rank_tolerance));
  if (threads < 1) throw InputError("", 0, "threads", "must be >= 1", std::to_string(threads));
}

namespace {

// Residuals of one configuration: all its observed markers (marker < 0), or
// a single marker (marker >= 0, so that a robust loss acts per marker).
class MarkerCost final : public ceres::CostFunction {
 public:
  MarkerCost(const CalibrationModel& model, const Iso3& T_tb, const Eigen::VectorXd& base_values,
             const std::vector<int>& est, const Observation& obs, int marker)
      : model_(model), T_tb_(T_tb), base_(base_values), est_(est), obs_(obs), marker_(marker) {
    for (int m = 0; m < model.n_markers(); ++m)
      if ((marker < 0 || m == marker) && obs.markers[m].allFinite()) seen_.push_back(m);
    set_num_residuals(3 * static_cast<int>(seen_.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(est.size()));
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    Eigen::VectorXd v = base_;
    for (size_t i = 0; i < est_.size(); ++i) v[est_[i]] = params[0][i];
    std::vector<Vec3> pts;
    const bool one = marker_ >= 0;
    if (jacobians && jacobians[0]) {
      Eigen::MatrixXd J;
      model_.jacobian(T_tb_, v, obs_.q, est_, J, &pts, nullptr, marker_);
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> Jo(
          jacobians[0], num_residuals(), static_cast<Eigen::Index>(est_.size()));
      for (size_t k = 0; k < seen_.size(); ++k) Jo.middleRows(3 * k, 3) = J.middleRows(one ? 0 : 3 * seen_[k], 3);
    } else {
      model_.predict(T_tb_, v, obs_.q, pts);
    }
    for (size_t k = 0; k < seen_.size(); ++k) {
      const int m = seen_[k];
      Eigen::Map<Eigen::Vector3d>(residuals + 3 * k) = pts[one && jacobians && jacobians[0] ? 0 : m] - obs_.markers[m];
    }
    return true;
  }

 private:
  const CalibrationModel& model_;
  const Iso3 T_tb_;
  const Eigen::VectorXd& base_;
  const std::vector<int>& est_;
  const Observation& obs_;
  const int marker_;
  std::vector<int> seen_;
};

// Orthonormal-basis greedy rank test over columns in priority order.
std::vector<int> greedy_independent(const Eigen::MatrixXd& A, const std::vector<int>& order, double tol) {
  std::vector<int> kept;
  Eigen::MatrixXd Q(A.rows(), 0);
  for (int c : order) {
    Eigen::VectorXd r = A.col(c);
    const double n0 = r.norm();
    if (n0 <= 0) continue;
    r /= n0;
    for (int pass = 0; pass < 2; ++pass) r -= Q * (Q.transpose() * r);
    const double n = r.norm();
    if (n > tol) {
      Q.conservativeResize(Eigen::NoChange, Q.cols() + 1);
      Q.col(Q.cols() - 1) = r / n;
      kept.push_back(c);
    }
  }
  return kept;
}

}  // namespace

bool fit_base(const CalibrationModel& model, const Eigen::VectorXd& values, const std::vector<Observation>& data,
              Iso3& T) {
  std::vector<Vec3> src, dst;
  std::vector<Vec3> pts;
  for (const auto& o : data) {
    model.predict(Iso3::Identity(), values, o.q, pts);
    for (size_t m = 0; m < pts.size() && m < o.markers.size(); ++m)
      if (o.markers[m].allFinite()) {
        src.push_back(pts[m]);
        dst.push_back(o.markers[m]);
      }
  }
  return fit_rigid(src, dst, T);
}

int max_independent_equations(const CalibrationModel& model, const std::vector<Observation>& data) {
  int eq = 0;
  std::vector<bool> seen(model.n_markers(), false);
  for (const auto& ob : data) {
    int k = 0;
    for (int m = 0; m < model.n_markers() && m < static_cast<int>(ob.markers.size()); ++m)
      if (ob.markers[m].allFinite()) {
        ++k;
        seen[m] = true;
      }
    eq += std::min(3 * k, 6);
  }
  const int M = static_cast<int>(std::count(seen.begin(), seen.end(), true));
  return eq + std::max(0, 3 * M - 6);
}

int min_configurations(const CalibrationModel& model) {
  const int M = model.n_markers();
  const int shape = std::max(0, 3 * M - 6), per = std::min(3 * M, 6);
  return std::max(1, (model.n_free() - shape + per - 1) / per);
}

Iso3 IdentificationResult::T_tracker_base(const CalibrationModel& model) const {
  return T_tracker_base_fit * model.base_correction(values);
}

IdentificationResult identify(const CalibrationModel& model, const std::vector<Observation>& data,
                              const IdentifyOptions& o) {
  o.validate();
  MB_DEMAND(model.kind() == MeasurementKind::Points, "identify() handles marker (point) measurements");
  const auto t0 = std::chrono::steady_clock::now();
  IdentificationResult res;
  res.values = model.nominal_values();
  for (const auto& ob : data) res.n_observations += ob.observed_count();
  if (res.n_observations < 3 || !fit_base(model, res.values, data, res.T_tracker_base_fit))
    throw InputError("", 0, "measurements",
                     "cannot fit the base: need at least 3 observed, non-colinear marker positions");
  // Fewer equations than parameters: whatever LM returns is one of infinitely
  // many exact fits, so refuse instead of writing a model that only looks fitted.
  if (const int eq = max_independent_equations(model, data); eq < model.n_free())
    throw InputError("", 0, "measurements",
                     fmt::format("{} configurations give at most {} independent equations (6 per configuration: the "
                                 "pose of the marker body, plus {} for its shape) for {} parameters: at least {} "
                                 "configurations with every marker seen are needed, several times more for a useful "
                                 "calibration",
                                 data.size(), eq, std::max(0, 3 * model.n_markers() - 6), model.n_free(),
                                 min_configurations(model)));

  // Data-driven identifiability: which minimal-set members do these data fix?
  const std::vector<int> free = model.free_indices();
  Eigen::MatrixXd J;
  std::vector<Eigen::MatrixXd> blocks;
  int rows = 0;
  for (const auto& ob : data) {
    model.jacobian(res.T_tracker_base_fit, res.values, ob.q, free, J);
    for (int m = 0; m < model.n_markers(); ++m)
      if (ob.markers[m].allFinite()) {
        blocks.push_back(J.middleRows(3 * m, 3));
        rows += 3;
      }
  }
  Eigen::MatrixXd A(rows, free.size());
  for (size_t b = 0; b < blocks.size(); ++b) A.middleRows(3 * b, 3) = blocks[b];
  // Parameters of joints that never move go last: they are the ones to hold.
  const int n = model.dof();
  std::vector<bool> still(n, true);
  for (int i = 0; i < n; ++i) {
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& ob : data) {
      lo = std::min(lo, ob.q[i]);
      hi = std::max(hi, ob.q[i]);
    }
    still[i] = !(hi - lo > 1e-6);
  }
  const auto& P = model.parameters();
  std::vector<int> order_cols, late;
  for (size_t c = 0; c < free.size(); ++c) {
    const int jq = P[free[c]].joint_q;
    (jq >= 0 && still[jq] ? late : order_cols).push_back(static_cast<int>(c));
  }
  order_cols.insert(order_cols.end(), late.begin(), late.end());
  // Fast path: a well-conditioned scaled Gram matrix proves full rank (its
  // eigenvalues are the squared singular values); only otherwise run the
  // exact Gram-Schmidt elimination on the Jacobian itself.
  std::vector<int> kept_cols;
  {
    Eigen::VectorXd cn = A.colwise().norm().transpose().cwiseMax(1e-300);
    Eigen::MatrixXd G = cn.cwiseInverse().asDiagonal() * (A.transpose() * A) * cn.cwiseInverse().asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(G, Eigen::EigenvaluesOnly);
    const Eigen::VectorXd& ev = es.eigenvalues();
    const double floor = std::max(1e-10, o.rank_tolerance * o.rank_tolerance);
    const bool clearly_full = ev.size() > 0 && ev[0] > floor * ev[ev.size() - 1] && A.colwise().norm().minCoeff() > 0;
    kept_cols = clearly_full ? order_cols : greedy_independent(A, order_cols, o.rank_tolerance);
  }
  std::vector<bool> is_kept(free.size(), false);
  for (int c : kept_cols) is_kept[c] = true;
  for (size_t c = 0; c < free.size(); ++c) {
    if (is_kept[c]) {
      res.estimated.push_back(free[c]);
      continue;
    }
    const int jq = P[free[c]].joint_q;
    std::string why;
    if (jq >= 0 && still[jq])
      why = fmt::format("joint q{} ({}) never moves in the data", jq + 1,
                        model.chain().joints[model.chain().active[jq]].name);
    else
      why =
          "not identifiable from these data (rank-deficient identification Jacobian: marker layout or "
          "configurations hide it)";
    res.unidentifiable.push_back({free[c], why});
  }
  std::sort(res.estimated.begin(), res.estimated.end());

  // Levenberg-Marquardt.
  Eigen::VectorXd x(res.estimated.size());
  for (size_t i = 0; i < res.estimated.size(); ++i) x[i] = res.values[res.estimated[i]];
  ceres::Problem::Options popt;
  popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  const Eigen::VectorXd base_values = res.values;
  for (const auto& ob : data) {
    if (ob.observed_count() == 0) continue;
    if (o.robust_loss == RobustLoss::None) {  // one block per configuration: the chain is walked once
      problem.AddResidualBlock(new MarkerCost(model, res.T_tracker_base_fit, base_values, res.estimated, ob, -1),
                               nullptr, x.data());
      continue;
    }
    for (int m = 0; m < model.n_markers(); ++m) {
      if (!ob.markers[m].allFinite()) continue;
      ceres::LossFunction* loss = nullptr;
      if (o.robust_loss == RobustLoss::Huber) loss = new ceres::HuberLoss(o.robust_scale_m);
      if (o.robust_loss == RobustLoss::Cauchy) loss = new ceres::CauchyLoss(o.robust_scale_m);
      problem.AddResidualBlock(new MarkerCost(model, res.T_tracker_base_fit, base_values, res.estimated, ob, m), loss,
                               x.data());
    }
  }
  ceres::Solver::Options sopt;
  sopt.minimizer_type = ceres::TRUST_REGION;
  sopt.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // Normal equations of a few dozen columns: far cheaper than a QR of the
  // tall Jacobian each iteration, and well conditioned with Ceres' Jacobi
  // column scaling on the minimal (full-rank) set.
  sopt.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  sopt.max_num_iterations = o.max_iterations;
  sopt.function_tolerance = o.function_tolerance;
  sopt.gradient_tolerance = o.gradient_tolerance;
  sopt.parameter_tolerance = o.parameter_tolerance;
  sopt.num_threads = o.threads;
  sopt.logging_type = ceres::SILENT;
  sopt.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(sopt, &problem, &summary);
  for (size_t i = 0; i < res.estimated.size(); ++i) res.values[res.estimated[i]] = x[i];
  res.iterations = static_cast<int>(summary.iterations.size());
  res.converged = summary.termination_type == ceres::CONVERGENCE;
  res.termination = summary.message;
  res.n_residuals = summary.num_residuals;
  // RMS from the raw residuals (Ceres' costs include the robust loss).
  auto raw_rms_mm = [&](const Eigen::VectorXd& values) {
    double ss = 0;
    std::vector<Vec3> pts;
    for (const auto& ob : data) {
      model.predict(res.T_tracker_base_fit, values, ob.q, pts);
      for (int m = 0; m < model.n_markers(); ++m)
        if (ob.markers[m].allFinite()) ss += (pts[m] - ob.markers[m]).squaredNorm();
    }
    return 1e3 * std::sqrt(ss / std::max(1, res.n_residuals));
  };
  res.initial_rms_mm = raw_rms_mm(base_values);
  res.final_rms_mm = raw_rms_mm(res.values);

  // Covariance: sigma^2 (J^T J)^-1 at the solution, on the column-scaled J.
  const int p = static_cast<int>(res.estimated.size());
  Eigen::MatrixXd Js(res.n_residuals, p);
  Eigen::VectorXd r(res.n_residuals);
  int row = 0;
  std::vector<Vec3> pts;
  for (const auto& ob : data) {
    model.jacobian(res.T_tracker_base_fit, res.values, ob.q, res.estimated, J, &pts);
    for (int m = 0; m < model.n_markers(); ++m)
      if (ob.markers[m].allFinite()) {
        Js.middleRows(row, 3) = J.middleRows(3 * m, 3);
        r.segment<3>(row) = pts[m] - ob.markers[m];
        row += 3;
      }
  }
  const int dof_res = std::max(1, res.n_residuals - p);
  res.sigma_m = std::sqrt(r.squaredNorm() / dof_res);
  Eigen::VectorXd scale = Js.colwise().norm().transpose().cwiseMax(1e-300);
  Eigen::MatrixXd Jn = Js * scale.cwiseInverse().asDiagonal();
  // The estimated set has full rank (checked above), so the scaled normal
  // matrix is well conditioned: invert it through its eigen-decomposition.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Jn.transpose() * Jn);
  Eigen::VectorXd ev = es.eigenvalues();
  Eigen::VectorXd inv(ev.size());
  for (int i = 0; i < ev.size(); ++i) inv[i] = ev[i] > 1e-24 * ev[ev.size() - 1] ? 1.0 / ev[i] : 0.0;
  res.condition = ev.size() == 0 ? 0.0 : ev[0] > 0 ? std::sqrt(ev[ev.size() - 1] / ev[0]) : INFINITY;
  Eigen::MatrixXd Cn = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
  res.covariance =
      res.sigma_m * res.sigma_m * scale.cwiseInverse().asDiagonal() * Cn * scale.cwiseInverse().asDiagonal();
  res.stddev = Eigen::VectorXd::Zero(model.n_candidates());
  for (int i = 0; i < p; ++i) res.stddev[res.estimated[i]] = std::sqrt(std::max(0.0, res.covariance(i, i)));
  res.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

Verification verify(const CalibrationModel& model, const Iso3& T_tb, const Eigen::VectorXd& values,
                    const std::vector<Observation>& data) {
  Verification v;
  const int M = model.n_markers();
  std::vector<double> sum(M, 0), sum2(M, 0), mx(M, 0);
  std::vector<int> cnt(M, 0);
  std::vector<Vec3> pts;
  for (const auto& ob : data) {
    model.predict(T_tb, values, ob.q, pts);
    for (int m = 0; m < M; ++m) {
      if (!ob.markers[m].allFinite()) continue;
      const double e = 1e3 * (pts[m] - ob.markers[m]).norm();
      v.errors_mm.push_back(e);
      sum[m] += e;
      sum2[m] += e * e;
      mx[m] = std::max(mx[m], e);
      cnt[m]++;
    }
  }
  double S = 0, S2 = 0, MX = 0;
  int C = 0;
  for (int m = 0; m < M; ++m) {
    ErrorStats s;
    s.count = cnt[m];
    if (cnt[m]) {
      s.mean_mm = sum[m] / cnt[m];
      s.rms_mm = std::sqrt(sum2[m] / cnt[m]);
      s.max_mm = mx[m];
    }
    v.per_marker.push_back(s);
    S += sum[m];
    S2 += sum2[m];
    MX = std::max(MX, mx[m]);
    C += cnt[m];
  }
  v.overall.count = C;
  if (C) {
    v.overall.mean_mm = S / C;
    v.overall.rms_mm = std::sqrt(S2 / C);
    v.overall.max_mm = MX;
  }
  return v;
}

ErrorStats noise_floor(double sigma_m) {
  ErrorStats s;
  s.mean_mm = 1e3 * sigma_m * 2.0 * std::sqrt(2.0 / M_PI);
  s.rms_mm = 1e3 * sigma_m * std::sqrt(3.0);
  s.max_mm = INFINITY;
  return s;
}

Adequacy assess_adequacy(const IdentificationResult& r, double noise_m, const AdequacyOptions& o) {
  Adequacy a;
  a.options = o;
  if (!(noise_m > 0) || r.n_residuals <= 0) return a;
  a.tested = true;
  const int n = r.n_residuals;
  a.dof = std::max(1, n - static_cast<int>(r.estimated.size()));
  a.sigma_mm = 1e3 * noise_m;
  a.residual_rms_mm = r.final_rms_mm;
  a.expected_rms_mm = a.sigma_mm * std::sqrt(static_cast<double>(a.dof) / n);
  a.ratio = a.residual_rms_mm / a.expected_rms_mm;
  a.chi2 = n * (a.residual_rms_mm / a.sigma_mm) * (a.residual_rms_mm / a.sigma_mm);
  a.p_value = boost::math::gamma_q(0.5 * a.dof, 0.5 * a.chi2);
  if (!std::isfinite(a.chi2)) {  // a residual that is not a number explains nothing
    a.adequate = false;
    return a;
  }
  a.adequate = !(a.p_value < o.alpha && a.ratio > o.min_ratio);
  a.noise_overstated = boost::math::gamma_p(0.5 * a.dof, 0.5 * a.chi2) < o.alpha && a.ratio * o.min_ratio < 1.0;
  return a;
}

std::string format_p_value(double p) { return p > 1e-300 ? fmt::format("= {:.2g}", p) : "< 1e-300"; }

void scale_uncertainty(IdentificationResult& r, double f) {
  r.covariance *= f;
  r.stddev *= std::sqrt(f);
}

namespace {
std::string adequacy_issue(const Adequacy& a) {
  return fmt::format(
      "the model does not explain the data: the calibration residual ({:.4f} mm RMS per coordinate) is {:.2f} times "
      "what the stated tracker noise leaves ({:.4f} mm; chi-square {:.4g} on {} degrees of freedom, p {}): "
      "the arm errs in ways the rigid kinematic model cannot describe (joint compliance under gravity with a "
      "heavy tool, gear errors, thermal drift), or the noise is understated; the uncertainty is scaled by the "
      "ratio, and the predicted error includes the unexplained residual",
      a.residual_rms_mm, a.ratio, a.expected_rms_mm, a.chi2, a.dof, format_p_value(a.p_value));
}
}  // namespace

Reliability assess_reliability(const CalibrationModel& model, const IdentificationResult& r, const Verification* before,
                               const Verification* after, double predicted_rms_m, const ReliabilityOptions& o) {
  Reliability out;
  auto issue = [&](std::string s) {
    out.reliable = false;
    out.issues.push_back(std::move(s));
  };
  if (!r.unidentifiable.empty()) {
    std::string names;
    for (size_t i = 0; i < r.unidentifiable.size() && i < 4; ++i)
      names += (i ? ", " : "") + model.parameters()[r.unidentifiable[i].index].name;
    if (r.unidentifiable.size() > 4) names += ", ...";
    issue(
        fmt::format("{} of {} parameters cannot be identified from these data and were held at nominal ({}): the "
                    "model is only corrected where the data reach",
                    r.unidentifiable.size(), model.n_free(), names));
  }
  if (!(r.condition <= o.max_condition))
    issue(
        fmt::format("the identification is ill-conditioned (condition number {:.3g} of the column-scaled Jacobian, "
                    "limit {:.0e}): the weakest parameter combination is {:.3g} times less determined than the "
                    "best one, so tracker noise decides it and the predicted uncertainty means nothing; measure "
                    "more varied configurations (calibrate select with the random sampler)",
                    r.condition, o.max_condition, r.condition));
  if (o.adequacy.tested && !o.adequacy.adequate) issue(adequacy_issue(o.adequacy));
  if (o.adequacy.tested && o.adequacy.noise_overstated)
    issue(
        fmt::format("the calibration residual ({:.4f} mm RMS per coordinate) is {:.2f} times what the stated tracker "
                    "noise leaves ({:.4f} mm): the stated noise is too large (--tracker-noise), and the "
                    "uncertainties, which assume it, overstate the error",
                    o.adequacy.residual_rms_mm, o.adequacy.ratio, o.adequacy.expected_rms_mm));
  if (!o.adequacy.tested && o.noise_m > 0 && r.sigma_m > o.max_sigma_ratio * o.noise_m)
    issue(
        fmt::format("the residual (sigma {:.4f} mm per coordinate) is {:.1f} times the stated tracker noise "
                    "({:.4f} mm): the model does not fit the data (wrong robot, tool link or markers, outliers, "
                    "or errors the kinematic model does not describe)",
                    1e3 * r.sigma_m, r.sigma_m / o.noise_m, 1e3 * o.noise_m));
  if (before && after && before->overall.count > 0) {
    if (!(after->overall.rms_mm < before->overall.rms_mm))
      issue(
          fmt::format("on the validation data the calibrated model is worse than the nominal one (RMS {:.4f} mm "
                      "vs {:.4f} mm)",
                      after->overall.rms_mm, before->overall.rms_mm));
    // Noise floor and parameter uncertainty are independent: together they
    // predict the validation RMS. Far beyond it, the model misses something.
    const double floor_mm = noise_floor(o.noise_m > 0 ? o.noise_m : r.sigma_m).rms_mm;
    const double expected_mm = std::hypot(floor_mm, 1e3 * predicted_rms_m);
    if (after->overall.rms_mm > o.max_validation_ratio * expected_mm)
      issue(
          fmt::format("the validation error ({:.4f} mm RMS) is {:.1f} times what tracker noise and parameter "
                      "uncertainty predict ({:.4f} mm): the model misses errors there (parameters held at nominal, "
                      "configurations unlike the measured ones, outliers or unmodelled effects)",
                      after->overall.rms_mm, after->overall.rms_mm / expected_mm, expected_mm));
    if (!(1e3 * predicted_rms_m < before->overall.rms_mm))
      issue(
          fmt::format("the error predicted from the parameter uncertainty alone ({:.4f} mm RMS) is as large as the "
                      "nominal model's validation error ({:.4f} mm): the calibration cannot be told from none",
                      1e3 * predicted_rms_m, before->overall.rms_mm));
  }
  return out;
}

double predicted_rms_error(const CalibrationModel& model, const IdentificationResult& res,
                           const std::vector<Eigen::VectorXd>& qs) {
  if (qs.empty() || res.estimated.empty()) return 0.0;
  double acc = 0;
  int cnt = 0;
  Eigen::MatrixXd J;
  for (const auto& q : qs) {
    model.jacobian(res.T_tracker_base_fit, res.values, q, res.estimated, J);
    Eigen::MatrixXd C = J * res.covariance * J.transpose();
    for (int m = 0; m < model.n_markers(); ++m) {
      acc += C.block<3, 3>(3 * m, 3 * m).trace();
      ++cnt;
    }
  }
  return std::sqrt(acc / cnt);
}

std::string IdentificationResult::brief_report(const CalibrationModel& model) const {
  std::string s = fmt::format(
      "identification: {} parameters estimated ({} in the minimal set, {} held), {} marker observations\n"
      "  LM: {} iterations, {} ({}), {:.3f} s\n"
      "  calibration-set RMS residual per coordinate: {:.4f} mm -> {:.4f} mm (sigma {:.4f} mm)\n",
      estimated.size(), model.n_free(), unidentifiable.size(), n_observations, iterations,
      converged ? "converged" : "NOT converged", termination, time_s, initial_rms_mm, final_rms_mm, 1e3 * sigma_m);
  for (const auto& h : unidentifiable)
    s += fmt::format("  held at nominal: {} — {}\n", model.parameters()[h.index].name, h.reason);
  return s;
}

}  // namespace metrobot::calib
