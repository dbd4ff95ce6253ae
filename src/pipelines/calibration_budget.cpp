#include "metrobot/pipelines/calibration_budget.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "metrobot/calibration/selection.hpp"
#include "metrobot/core/error.hpp"

namespace metrobot::pipelines {

void BudgetCurveOptions::validate(int pool_size) const {
  for (int b : budgets)
    if (b < 1 || b > pool_size)
      throw InputError("", 0, "budgets", "each budget must be in [1, the number of candidates]", std::to_string(b));
  if (random_draws < 1) throw InputError("", 0, "random_draws", "must be at least 1", std::to_string(random_draws));
  simulation.validate();
  identify.validate();
}

nlohmann::json BudgetCurve::to_json() const {
  nlohmann::json j = nlohmann::json::array();
  for (size_t i = 0; i < budgets.size(); ++i)
    j.push_back({{"configurations", static_cast<int>(budgets[i])},
                 {"selected_rms_mm", selected_mm[i]},
                 {"random_rms_mm", random_mm[i]},
                 {"random_std_mm", random_std_mm[i]}});
  return j;
}

BudgetCurve budget_curve(const calib::CalibrationModel& model, const std::vector<Eigen::VectorXd>& pool,
                         const calib::TrueRobot& truth, const std::vector<calib::Observation>& validation_truth,
                         const BudgetCurveOptions& o, Rng& rng) {
  o.validate(static_cast<int>(pool.size()));
  BudgetCurve curve;
  curve.metric = "validation RMS error vs truth (mm)";
  const auto error_mm = [&](const std::vector<Eigen::VectorXd>& qs) {
    const auto obs = calib::simulate_measurements(truth, qs, o.simulation, rng);
    const auto r = calib::identify(model, obs, o.identify);
    return calib::verify(model, r.T_tracker_base_fit, r.values, validation_truth).overall.rms_mm;
  };
  for (int b : o.budgets) {
    calib::SelectionOptions so;
    so.exchange_passes = 1;
    const auto sb = calib::select_configurations(model, pool, b, so);
    std::vector<Eigen::VectorXd> qs;
    for (int i : sb.selected) qs.push_back(pool[i]);
    double es = 0;
    for (int d = 0; d < o.random_draws; ++d) es += error_mm(qs) / o.random_draws;
    double sum = 0, sum2 = 0;
    for (int d = 0; d < o.random_draws; ++d) {
      std::vector<int> idx(pool.size());
      std::iota(idx.begin(), idx.end(), 0);
      std::shuffle(idx.begin(), idx.end(), rng);
      std::vector<Eigen::VectorXd> qr;
      for (int k = 0; k < b; ++k) qr.push_back(pool[idx[k]]);
      const double er = error_mm(qr);
      sum += er;
      sum2 += er * er;
    }
    const double mean = sum / o.random_draws;
    curve.budgets.push_back(b);
    curve.selected_mm.push_back(es);
    curve.random_mm.push_back(mean);
    curve.random_std_mm.push_back(std::sqrt(std::max(0.0, sum2 / o.random_draws - mean * mean)));
  }
  return curve;
}

}  // namespace metrobot::pipelines
