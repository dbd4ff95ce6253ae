#include "metrobot/pipelines/calibration_report.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "metrobot/report/html.hpp"
#include "metrobot/report/svg.hpp"

namespace metrobot::pipelines {
namespace {

std::string stats_row(const char* name, const calib::ErrorStats& s) {
  return fmt::format("| {} | {:.4f} | {:.4f} | {:.4f} | {} |\n", name, s.mean_mm, s.rms_mm, s.max_mm, s.count);
}

std::vector<std::string> marker_names(int M) {
  std::vector<std::string> n;
  for (int i = 0; i < M; ++i) n.push_back(fmt::format("m{}", i + 1));
  return n;
}

std::string format_value(const calib::Parameter& p, double v, double sd) {
  if (p.unit == "rad") return fmt::format("{:+.4f} mrad ± {:.4f}", 1e3 * (v - p.nominal), 1e3 * sd);
  return fmt::format("{:+.4f} mm ± {:.4f}", 1e3 * (v - p.nominal), 1e3 * sd);
}

std::string adequacy_sentence(const calib::Adequacy& a) {
  if (!a.tested) return "Model adequacy: not tested (no tracker noise stated).";
  std::string o = fmt::format(
      "Model adequacy: the calibration residual ({:.4f} mm RMS per coordinate) is {:.2f} times what the stated "
      "tracker noise leaves ({:.4f} mm; chi-square {:.4g} on {} degrees of freedom, p {}): {}.",
      a.residual_rms_mm, a.ratio, a.expected_rms_mm, a.chi2, a.dof, calib::format_p_value(a.p_value),
      a.adequate ? "the model explains the data down to the noise"
                 : "NOT ADEQUATE, the rigid kinematic model misses errors of this arm; the parameter uncertainties "
                   "are scaled by the ratio. Joint compliance (gravity bending the joints under the tool's load) "
                   "is the usual cause with a heavy tool");
  return o;
}

std::string predicted_sentence(const IdentifySummary& s) {
  if (s.adequacy.tested && !s.adequacy.adequate)
    return fmt::format(
        "Predicted RMS error of the calibrated model (noise excluded): {:.4f} mm, scaled for the inadequate model "
        "(the covariance alone says {:.4f} mm, which assumes the model right).",
        s.predicted_rms_mm, s.predicted_rms_unscaled_mm);
  return fmt::format("Predicted RMS error of the calibrated model (from the covariance, noise excluded): {:.4f} mm.",
                     s.predicted_rms_mm);
}

}  // namespace

std::string calibration_markdown(const IdentifySummary& s) {
  const auto& m = s.model;
  const auto& r = s.result;
  std::string o = fmt::format("# Kinematic calibration report\n\nRobot `{}`, tool link `{}`, seed {}.\n\n",
                              s.robot_name, s.tool_link, s.seed);
  if (!s.reliable()) {
    o += "## NOT RELIABLE: do not use this calibration\n\n";
    for (const auto& i : s.reliability.issues) o += "- " + i + "\n";
    o += "\n";
  }
  o += fmt::format("- Model: {} parameters in the minimal set (expected 4R+2P+3M = {}), {}.\n", m.n_free(),
                   m.expected_minimal_count(),
                   m.rules_verified() ? "redundancy rules verified numerically" : "chosen by greedy rank elimination");
  o += fmt::format("- Data: {} configurations, {} marker observations.\n", s.n_configurations, r.n_observations);
  o += fmt::format("- Identification: {} iterations, {}, {:.3f} s; residual sigma {:.4f} mm per coordinate.\n",
                   r.iterations, r.converged ? "converged" : "NOT converged", r.time_s, 1e3 * r.sigma_m);
  o += fmt::format("- Calibration-set RMS residual per coordinate: {:.4f} mm before, {:.4f} mm after.\n",
                   r.initial_rms_mm, r.final_rms_mm);
  o += "- " + adequacy_sentence(s.adequacy) + "\n";
  if (const std::string c = compliance_sentence(s.compliance_check, s.compliance_note); !c.empty())
    o += "- " + c + "\n";
  o += "\n";
  if (!r.unidentifiable.empty()) {
    o += "## Parameters the data cannot identify (held at nominal)\n\n";
    for (const auto& h : r.unidentifiable) o += fmt::format("- `{}`: {}\n", m.parameters()[h.index].name, h.reason);
    o += "\n";
  }
  if (s.has_validation) {
    o += "## Validation (fresh configurations), marker position error in mm\n\n| | mean | RMS | max | n "
         "|\n|---|---|---|---|---|\n";
    o += stats_row("before (nominal model), vs measurements", s.before.overall);
    o += stats_row("after (calibrated), vs measurements", s.after.overall);
    if (s.has_truth) {
      o += stats_row("before, vs noise-free truth", s.truth_before.overall);
      o += stats_row("after, vs noise-free truth", s.truth_after.overall);
    }
    const calib::ErrorStats nf = s.noise_floor();
    o += fmt::format(
        "\nErrors vs measurements include the tracker noise: noise alone (sigma {:.4f} mm per axis, {}) "
        "gives mean {:.4f} / RMS {:.4f} mm.\n",
        s.noise_sigma_mm, s.noise_source, nf.mean_mm, nf.rms_mm);
    o += "\n" + predicted_sentence(s) + "\n\n";
    o += "Per marker (after): \n\n| marker | mean | RMS | max | n |\n|---|---|---|---|---|\n";
    for (size_t i = 0; i < s.after.per_marker.size(); ++i)
      o += stats_row(fmt::format("m{}", i + 1).c_str(), s.after.per_marker[i]);
    o += "\n";
  }
  o += "## Parameters (deviation from nominal ± 1 sigma)\n\n| parameter | value | status |\n|---|---|---|\n";
  std::vector<bool> held(m.n_candidates(), false);
  for (const auto& h : r.unidentifiable) held[h.index] = true;
  for (int i : m.free_indices())
    o += fmt::format("| {} | {} | {} |\n", m.parameters()[i].name,
                     format_value(m.parameters()[i], r.values[i], r.stddev[i]), held[i] ? "held" : "estimated");
  o += "\n## Parameters removed by the redundancy rules\n\n";
  for (const auto& p : m.parameters())
    if (!p.free) o += fmt::format("- `{}`: {}\n", p.name, p.reason);
  return o;
}

std::string calibration_html_section(const IdentifySummary& s) {
  const auto& m = s.model;
  const auto& r = s.result;
  report::HtmlReport h("");
  std::string out;
  out += fmt::format(
      "<p>Robot <b>{}</b>, tool link <b>{}</b>: {} parameters (minimal set; expected {}), {} "
      "configurations, {} marker observations. Identification: {} LM iterations in {:.3f} s, "
      "residual σ = {:.4f} mm per coordinate.</p>\n",
      report::escape(s.robot_name), report::escape(s.tool_link), m.n_free(), m.expected_minimal_count(),
      s.n_configurations, r.n_observations, r.iterations, r.time_s, 1e3 * r.sigma_m);
  if (!s.reliable()) {
    out += "<div class=\"note\"><b>NOT RELIABLE: do not use this calibration.</b><ul>";
    for (const auto& i : s.reliability.issues) out += "<li>" + report::escape(i) + "</li>";
    out += "</ul></div>\n";
  }
  out += "<p>" + report::escape(adequacy_sentence(s.adequacy)) + "</p>\n";
  if (const std::string c = compliance_sentence(s.compliance_check, s.compliance_note); !c.empty())
    out += "<p>" + report::escape(c) + "</p>\n";
  if (!r.unidentifiable.empty()) {
    out += "<div class=\"note\"><b>Held at nominal (not identifiable from these data):</b><ul>";
    for (const auto& hh : r.unidentifiable)
      out += "<li>" + report::escape(m.parameters()[hh.index].name + ": " + hh.reason) + "</li>";
    out += "</ul></div>\n";
  }
  if (s.has_validation) {
    auto row = [](const std::string& n, const calib::ErrorStats& e) {
      return std::vector<std::string>{n, fmt::format("{:.4f}", e.mean_mm), fmt::format("{:.4f}", e.rms_mm),
                                      fmt::format("{:.4f}", e.max_mm), std::to_string(e.count)};
    };
    std::vector<std::vector<std::string>> rows = {row("before (nominal), vs measurements", s.before.overall),
                                                  row("after (calibrated), vs measurements", s.after.overall)};
    const calib::ErrorStats nf = s.noise_floor();
    rows.push_back({"tracker noise alone (floor of the two rows above)", fmt::format("{:.4f}", nf.mean_mm),
                    fmt::format("{:.4f}", nf.rms_mm), "", ""});
    if (s.has_truth) {
      rows.push_back(row("before, vs truth", s.truth_before.overall));
      rows.push_back(row("after, vs truth", s.truth_after.overall));
    }
    report::HtmlReport t("");
    t.table({"validation error (mm)", "mean", "RMS", "max", "n"}, rows);
    std::string tab = t.str();
    auto b = tab.find("<table>"), e = tab.find("</table>");
    out += tab.substr(b, e + 8 - b);
    out += "<p>" + report::escape(predicted_sentence(s)) + "</p>\n";
    const calib::Verification& vb = s.has_truth ? s.truth_before : s.before;
    const calib::Verification& va = s.has_truth ? s.truth_after : s.after;
    std::vector<double> mb, ma;
    for (auto& pm : vb.per_marker) mb.push_back(pm.mean_mm);
    for (auto& pm : va.per_marker) ma.push_back(pm.mean_mm);
    report::ChartOptions co;
    co.title = "Mean marker error on validation configurations";
    co.y_label = "mean error (mm)";
    co.log_y = true;
    out += "<figure>" +
           report::bar_chart(marker_names(m.n_markers()), {{"before", {}, mb, "#d62728"}, {"after", {}, ma, "#1f77b4"}},
                             co) +
           "<figcaption>Average positioning error of each marker, nominal vs calibrated model" +
           std::string(s.has_truth ? " (against the simulator's noise-free truth)" : "") + ".</figcaption></figure>\n";
    // Error distribution (sorted errors = empirical CDF).
    auto cdf = [](std::vector<double> e, const std::string& name, const std::string& c) {
      std::sort(e.begin(), e.end());
      report::Series sr{name, {}, {}, c, false, true};
      for (size_t i = 0; i < e.size(); ++i) {
        sr.y.push_back(100.0 * double(i + 1) / double(e.size()));
        sr.x.push_back(e[i]);
      }
      return sr;
    };
    report::ChartOptions cc;
    cc.title = "Distribution of validation errors";
    cc.x_label = "marker position error (mm)";
    cc.y_label = "% of observations below";
    // Two panels would be clearer on very different scales: plot after, then before.
    out += "<figure>" + report::line_chart({cdf(va.errors_mm, "after", "#1f77b4")}, cc) +
           "<figcaption>Cumulative distribution of marker errors after calibration.</figcaption></figure>\n";
    cc.title = "Distribution of validation errors, nominal model";
    out += "<figure>" + report::line_chart({cdf(vb.errors_mm, "before", "#d62728")}, cc) +
           "<figcaption>Cumulative distribution of marker errors with the nominal model.</figcaption></figure>\n";
  }
  return out;
}

std::string budget_curve_svg(const BudgetCurve& c) {
  report::ChartOptions o;
  o.title = "Accuracy versus number of measured configurations";
  o.x_label = "number of configurations";
  o.y_label = c.metric;
  o.log_y = true;
  report::Series sel{"selected (max O1), mean", c.budgets, c.selected_mm, "#1f77b4"};
  report::Series rnd{"random (mean ± std)", c.budgets, c.random_mm, "#d62728"};
  rnd.y_err = c.random_std_mm;
  return report::line_chart({sel, rnd}, o);
}

}  // namespace metrobot::pipelines
