#include "metrobot/pipelines/calibration_select.hpp"

#include <algorithm>
#include <numeric>

#include <fmt/format.h>

#include "metrobot/calibration/identification.hpp"
#include "metrobot/pipelines/calibration_identify.hpp"

namespace metrobot::pipelines {

using nlohmann::json;

calib::Identifiability random_subset_index(const std::vector<Eigen::MatrixXd>& js, int k, Rng& rng) {
  std::vector<int> idx(js.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::shuffle(idx.begin(), idx.end(), rng);
  idx.resize(k);
  return calib::identifiability(js, idx, calib::column_scale(js));
}

SelectSummary select_calibration_configurations(const calib::CalibrationModel& model, const RobotModel& robot,
                                                const KinematicChain& chain, const std::vector<Vec3>& markers,
                                                int candidates, int select, const calib::SamplingOptions& sampling,
                                                const calib::SelectionOptions& selection, Rng& rng) {
  SelectSummary s;
  s.candidates = candidates;
  s.selected = select;
  s.sampling_options = sampling;
  s.n_parameters = model.n_free();
  s.min_configurations = calib::min_configurations(model);
  const auto pool = calib::sample_configurations(robot, chain, markers, candidates, sampling, rng);
  s.sampling = pool.summary();
  const auto sel = calib::select_configurations(model, pool.configurations, select, selection);
  s.swaps = sel.swaps;
  s.selected_index = sel.index;
  s.pool_index = sel.pool_index;
  // Reference: a random subset of the same size.
  const auto js = calib::candidate_jacobians(model, pool.configurations);
  s.random_subset_index = random_subset_index(js, select, rng);
  std::vector<Eigen::MatrixXd> js_sel;
  for (int i : sel.selected) js_sel.push_back(js[i]);
  std::vector<int> all_sel(js_sel.size());
  for (size_t i = 0; i < all_sel.size(); ++i) all_sel[i] = static_cast<int>(i);
  s.condition_own_scaling = calib::identifiability(js_sel, all_sel, calib::column_scale(js_sel)).condition;
  for (int i : sel.selected) s.configurations.push_back(pool.configurations[i]);
  return s;
}

json SelectSummary::to_json() const {
  const auto& so = sampling_options;
  return {{"metrobot", metrobot},
          {"comment", comment},
          {"seed", seed},
          {"candidates", candidates},
          {"selected", selected},
          {"sampler", calib::to_string(so.sampler)},
          {"n_parameters", n_parameters},
          {"sampling", sampling},
          {"swaps", swaps},
          {"selected_index", identifiability_json(selected_index)},
          {"random_subset_index", identifiability_json(random_subset_index)},
          {"pool_index", identifiability_json(pool_index)},
          {"condition_own_scaling", condition_own_scaling},
          {"min_configurations", min_configurations},
          {"sampling_options",
           {{"table_height_m", so.table_height_m},
            {"clearance_m", so.clearance_m},
            {"scan_center_m", {so.scan_center_m.x(), so.scan_center_m.y(), so.scan_center_m.z()}},
            {"scan_radius_m", so.scan_radius_m}}},
          {"reliable", reliable()},
          {"reliability_issues", reliability_issues}};
}

std::string SelectSummary::brief_report() const {
  std::string o = fmt::format("selected {} of {} candidates ({} sampler, seed {}), {} parameters\n", selected,
                              candidates, calib::to_string(sampling_options.sampler), seed, n_parameters);
  o += fmt::format("  {:<16} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}\n", "", "O1", "O2", "O3", "O4", "O5",
                   "condition");
  for (auto [name, x] : {std::pair{"selected", &selected_index}, std::pair{"random subset", &random_subset_index}})
    o += fmt::format("  {:<16} {:12.5g} {:12.5g} {:12.5g} {:12.5g} {:12.5g} {:12.5g}\n", name, x->O1, x->O2, x->O3,
                     x->O4, x->O5, x->condition);
  return o;
}

}  // namespace metrobot::pipelines
