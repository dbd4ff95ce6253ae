// `acoustic predict` as a stage.
#include "metrobot/pipelines/acoustic_predict.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <map>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/mpi.hpp"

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
  out.region = rec.validity_region();
  out.rows.reserve(targets.size() * by_freq.size());
  for (size_t t = 0; t < targets.size(); ++t)
    for (size_t k = 0; k < out.frequencies_hz.size(); ++k)
      out.rows.push_back({targets[t], out.frequencies_hz[k], predicted[t][k]});
  return out;
}

FieldPrediction predict_field_shared(FieldReconstructor& rec, const std::vector<PressureSample>& rows,
                                     const std::vector<Vec3>& targets) {
  if (!mpi::active()) return predict_field(rec, rows, targets);
  std::map<double, std::vector<size_t>> by_freq;
  for (size_t i = 0; i < rows.size(); ++i) by_freq[rows[i].frequency_hz].push_back(i);
  std::vector<double> freqs, cost;
  for (const auto& [f, idx] : by_freq) freqs.push_back(f), cost.push_back(1.0 + f);
  nlohmann::json part = nlohmann::json::array();
  double radius = -1;  // the largest validity radius of this rank's fits: its region is the sweep's if the largest
  for (int k : mpi::share(cost, mpi::size(), mpi::rank())) {
    std::vector<Vec3> x;
    std::vector<cd> p;
    for (size_t i : by_freq.at(freqs[size_t(k)])) x.push_back(rows[i].x_m), p.push_back(rows[i].pressure_pa);
    const FitReport& fit = rec.fit(x, p, freqs[size_t(k)]);
    radius = std::max(radius, fit.validity_radius_m);
    const std::vector<cd> q = rec.predict(targets);
    std::vector<std::uint64_t> re, im;  // the bits: exact, NaN included
    for (const cd& v : q)
      re.push_back(std::bit_cast<std::uint64_t>(v.real())), im.push_back(std::bit_cast<std::uint64_t>(v.imag()));
    const std::vector<char> valid = rec.valid_targets(targets);
    part.push_back({{"k", k},
                    {"record", rec.fit_json(targets)},
                    {"issues", fit.reliability_issues},
                    {"valid", std::vector<int>(valid.begin(), valid.end())},
                    {"re", re},
                    {"im", im}});
  }
  const nlohmann::json mine = {{"items", part}, {"region", rec.validity_region()}, {"radius", radius}};
  const std::vector<std::string> texts = mpi::gather_text(mine.dump());
  FieldPrediction out;
  if (!mpi::is_root()) return out;
  std::vector<nlohmann::json> by_k(freqs.size());
  double widest = -2;
  for (const std::string& t : texts) {
    nlohmann::json r = nlohmann::json::parse(t);
    if (r["radius"].get<double>() > widest) widest = r["radius"].get<double>(), out.region = r["region"];
    for (auto& j : r["items"]) {
      const size_t k = j["k"].get<size_t>();  // before the move: json's operator= takes its argument by value
      by_k[k] = std::move(j);
    }
  }
  out.valid.assign(targets.size(), 1);
  std::vector<std::vector<cd>> predicted(targets.size());
  for (size_t k = 0; k < freqs.size(); ++k) {
    const nlohmann::json& j = by_k[k];
    for (const auto& s : j["issues"]) out.issues.push_back(s.get<std::string>());
    for (size_t t = 0; t < targets.size(); ++t) {
      predicted[t].push_back(cd(std::bit_cast<double>(j["re"][t].get<std::uint64_t>()),
                                std::bit_cast<double>(j["im"][t].get<std::uint64_t>())));
      if (!j["valid"][t].get<int>()) out.valid[t] = 0;
    }
    out.frequencies_hz.push_back(freqs[k]);
    out.fit_records.push_back(j["record"]);
  }
  for (size_t t = 0; t < targets.size(); ++t)
    for (size_t k = 0; k < freqs.size(); ++k) out.rows.push_back({targets[t], freqs[k], predicted[t][k]});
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
