#include "metrobot/calibration/selection.hpp"

#include <cmath>

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "metrobot/core/error.hpp"
#include "metrobot/core/progress.hpp"

namespace metrobot::calib {

void SelectionOptions::validate() const {
  if (exchange_passes < 0 || exchange_passes > 50)
    throw InputError("", 0, "exchange_passes", "must be in [0, 50]", std::to_string(exchange_passes));
}

std::vector<Eigen::MatrixXd> candidate_jacobians(const CalibrationModel& model,
                                                 const std::vector<Eigen::VectorXd>& qs) {
  std::vector<Eigen::MatrixXd> out;
  out.reserve(qs.size());
  const auto free = model.free_indices();
  const Eigen::VectorXd v = model.nominal_values();
  for (const auto& q : qs) {
    Eigen::MatrixXd J;
    model.jacobian(Iso3::Identity(), v, q, free, J);
    out.push_back(std::move(J));
  }
  return out;
}

Eigen::VectorXd column_scale(const std::vector<Eigen::MatrixXd>& js) {
  Eigen::VectorXd s = Eigen::VectorXd::Zero(js.empty() ? 0 : js.front().cols());
  for (const auto& J : js) s += J.colwise().squaredNorm().transpose();
  return s.cwiseSqrt().cwiseMax(1e-300);
}

Identifiability identifiability(const std::vector<Eigen::MatrixXd>& js, const std::vector<int>& subset,
                                const Eigen::VectorXd& scale) {
  Identifiability r;
  r.configurations = static_cast<int>(subset.size());
  if (subset.empty()) return r;
  const int P = static_cast<int>(scale.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(P, P);
  for (int i : subset) {
    Eigen::MatrixXd Jn = js[i] * scale.cwiseInverse().asDiagonal();
    A.noalias() += Jn.transpose() * Jn;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
  Eigen::VectorXd s = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();  // ascending
  const double smin = s[0], smax = s[P - 1];
  double logsum = 0, inv = 0;
  for (int i = 0; i < P; ++i) {
    logsum += std::log(std::max(s[i], 1e-300));
    inv += 1.0 / std::max(s[i], 1e-300);
  }
  r.O1 = std::exp(logsum / P) / std::sqrt(double(subset.size()));
  r.O2 = smax > 0 ? smin / smax : 0;
  r.O3 = smin;
  r.O4 = smax > 0 ? smin * smin / smax : 0;
  r.O5 = 1.0 / inv;
  r.condition = smin > 0 ? smax / smin : INFINITY;
  return r;
}

namespace {
// log det(I + W^T W) with W = L^{-1} Jn^T, A = L L^T.
double gain(const Eigen::LLT<Eigen::MatrixXd>& llt, const Eigen::MatrixXd& JnT) {
  Eigen::MatrixXd W = llt.matrixL().solve(JnT);
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(W.cols(), W.cols());
  M.noalias() += W.transpose() * W;
  Eigen::LLT<Eigen::MatrixXd> m(M);
  return 2.0 * m.matrixLLT().diagonal().array().log().sum();
}
}  // namespace

SelectionResult select_configurations(const CalibrationModel& model, const std::vector<Eigen::VectorXd>& cands, int K,
                                      const SelectionOptions& o) {
  o.validate();
  const int N = static_cast<int>(cands.size());
  if (K < 1 || K > N)
    throw InputError("", 0, "K", fmt::format("must be between 1 and the number of candidates ({})", N),
                     std::to_string(K));
  auto js = candidate_jacobians(model, cands);
  Eigen::VectorXd scale = column_scale(js);
  const int P = static_cast<int>(scale.size());
  std::vector<Eigen::MatrixXd> JnT(N);
  for (int i = 0; i < N; ++i) JnT[i] = (js[i] * scale.cwiseInverse().asDiagonal()).transpose();
  SelectionResult res;
  std::vector<int> all(N);
  for (int i = 0; i < N; ++i) all[i] = i;
  res.pool_index = identifiability(js, all, scale);

  // Small ridge so that the first picks are defined; its weight is far below
  // any real information (each column of the pool has unit norm).
  const double ridge = 1e-8;
  Eigen::MatrixXd A = ridge * Eigen::MatrixXd::Identity(P, P);
  std::vector<char> chosen(N, 0);
  Progress progress("selecting configurations", K + long(o.exchange_passes) * K);
  for (int k = 0; k < K; ++k) {
    Eigen::LLT<Eigen::MatrixXd> llt(A);
    double best = -INFINITY;
    int bi = -1;
    for (int c = 0; c < N; ++c) {
      if (chosen[c]) continue;
      double g = gain(llt, JnT[c]);
      if (g > best) {
        best = g;
        bi = c;
      }
    }
    chosen[bi] = 1;
    res.selected.push_back(bi);
    A.noalias() += JnT[bi] * JnT[bi].transpose();
    progress.update(k + 1);
  }
  // Fedorov exchange: swap a selected configuration for a better candidate.
  for (int pass = 0; pass < o.exchange_passes; ++pass) {
    int swaps = 0;
    for (int s = 0; s < K; ++s) {
      const int i = res.selected[s];
      Eigen::MatrixXd Ai = A - JnT[i] * JnT[i].transpose();
      Eigen::LLT<Eigen::MatrixXd> llt(Ai);
      if (llt.info() != Eigen::Success) continue;
      const double gi = gain(llt, JnT[i]);
      double best = gi;
      int bc = -1;
      for (int c = 0; c < N; ++c) {
        if (chosen[c]) continue;
        double g = gain(llt, JnT[c]);
        if (g > best + 1e-9) {
          best = g;
          bc = c;
        }
      }
      if (bc >= 0) {
        chosen[i] = 0;
        chosen[bc] = 1;
        res.selected[s] = bc;
        A = Ai + JnT[bc] * JnT[bc].transpose();
        ++swaps;
      }
      progress.update(K + long(pass) * K + s + 1);
    }
    res.swaps += swaps;
    if (swaps == 0) break;
  }
  progress.finish();
  res.index = identifiability(js, res.selected, scale);
  return res;
}

}  // namespace metrobot::calib
