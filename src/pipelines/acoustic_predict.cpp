// `acoustic predict` as a stage.
#include "metrobot/pipelines/acoustic_predict.hpp"

#include <map>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

namespace metrobot::pipelines {

using namespace metrobot::acoustics;

FieldPrediction predict_field(FieldReconstructor& rec, const std::vector<PressureSample>& rows,
                              const std::vector<Vec3>& targets) {
  std::map<double, std::vector<size_t>> by_freq;
  for (size_t i = 0; i < rows.size(); ++i) by_freq[rows[i].frequency_hz].push_back(i);
  FieldPrediction out;
  std::vector<std::vector<cd>> predicted(targets.size());
  out.valid.assign(targets.size(), 1);
  for (const auto& [f, idx] : by_freq) {
    std::vector<Vec3> x;
    std::vector<cd> p;
    for (size_t i : idx) {
      x.push_back(rows[i].x_m);
      p.push_back(rows[i].pressure_pa);
    }
    const FitReport& fit = rec.fit(x, p, f);
    for (const auto& s : fit.reliability_issues) out.issues.push_back(s);
    const auto q = rec.predict(targets);
    for (size_t t = 0; t < targets.size(); ++t) predicted[t].push_back(q[t]);
    const std::vector<char> v = rec.valid_targets(targets);
    for (size_t t = 0; t < targets.size(); ++t)
      if (!v[t]) out.valid[t] = 0;
    out.frequencies_hz.push_back(f);
    out.fits.push_back(fit);
    out.fit_records.push_back(rec.fit_json(targets));
  }
  out.rows.reserve(targets.size() * by_freq.size());
  for (size_t t = 0; t < targets.size(); ++t)
    for (size_t k = 0; k < out.frequencies_hz.size(); ++k)
      out.rows.push_back({targets[t], out.frequencies_hz[k], predicted[t][k]});
  return out;
}

ValidityVerdict validity_verdict(const std::vector<Vec3>& targets, const std::vector<int>& target_lines,
                                 const std::string& targets_file, const std::vector<char>& valid,
                                 const std::string& region, std::vector<std::string> issues) {
  ValidityVerdict v;
  v.targets_valid.assign(valid.begin(), valid.end());
  std::string names;
  size_t count = 0;
  for (size_t t = 0; t < targets.size(); ++t) {
    if (valid[t]) continue;
    const int line = t < target_lines.size() ? target_lines[t] : 0;
    v.invalid_targets.push_back({t, line, targets[t]});
    if (++count <= 5)
      names += fmt::format("{}{}:{} ({:.4f}, {:.4f}, {:.4f}) m", names.empty() ? "" : ", ", targets_file, line,
                           targets[t].x(), targets[t].y(), targets[t].z());
  }
  if (count > 0) {
    if (count > 5) names += fmt::format(" and {} more", count - 5);
    const std::string msg =
        fmt::format("{} of {} targets lie where the method is not valid ({}): {}; their predictions are not the field",
                    count, targets.size(), region, names);
    spdlog::warn("{}", msg);
    issues.insert(issues.begin(), msg);
  }
  for (size_t i = count > 0 ? 1 : 0; i < issues.size(); ++i) spdlog::warn("{}", issues[i]);
  v.reliability_issues = std::move(issues);
  return v;
}

}  // namespace metrobot::pipelines
