#include "metrobot/pipelines/characterize_report.hpp"

#include <cmath>

#include <fmt/format.h>

#include "metrobot/report/html.hpp"

namespace metrobot::pipelines {

using ojson = nlohmann::ordered_json;

namespace {

std::string num(const ojson& j, const char* key, const char* fmtspec = "{:.2e}") {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return "-";
  return fmt::format(fmt::runtime(fmtspec), j[key].get<double>());
}

ojson errors_of(const ojson& f, const char* method) {
  if (!f.contains("errors") || !f["errors"].contains(method)) return ojson::object();
  return f["errors"][method];
}

}  // namespace

std::string characterize_report_html(const CharacterizeSummary& s, const std::string& coverage_svg) {
  report::HtmlReport h("metrobot characterize");
  h.paragraph(
      fmt::format("Configuration {}, seed {}. Every figure is in the robot base frame with the turntable at "
                  "angle 0. Errors are relative L2 against the simulated truth, which the estimators never "
                  "read; the bands are what the software predicts from the stated noise.",
                  s.config_path, s.seed));
  for (const auto& why : s.reliability_issues) h.note("NOT RELIABLE: " + why);

  h.heading("Geometry: the scanned object");
  const ojson g = s.geometry_truth;
  h.table(
      {"Chamfer (full)", "Chamfer (acoustic mesh)", "accuracy", "completeness", "volume ratio", "seen by the cameras"},
      {{num(g, "chamfer_m", "{:.2e} m"), num(g, "chamfer_decimated_m", "{:.2e} m"), num(g, "accuracy_m", "{:.2e} m"),
        num(g, "completeness_m", "{:.2e} m"), num(g, "volume_ratio", "{:.4f}"), num(g, "coverage", "{:.3f}")}});

  h.heading("Coverage of the measurement surface");
  h.paragraph(s.coverage_brief);
  std::vector<std::vector<std::string>> rows;
  for (size_t j = 0; j < s.setups.size(); ++j) {
    const auto& x = s.setups[j];
    rows.push_back({std::to_string(j), fmt::format("{:.1f}", x.angle_rad * 180 / M_PI), std::to_string(x.points),
                    std::to_string(x.measured), std::to_string(x.skipped), std::to_string(x.failed), x.journal_dir});
  }
  h.table({"set-up", "angle (deg)", "assigned", "measured", "skipped", "failed", "journal"}, rows);
  h.figure(coverage_svg, "Measurement points by the set-up that measures them (unreachable in red), top and side.");

  h.heading("Acoustics: reconstruction on the scanned surface");
  rows.clear();
  for (const auto& f : s.acoustics.value("frequencies", ojson::array())) {
    const ojson ho = errors_of(f, "holography"), eq = errors_of(f, "equivalent_sources"),
                ex = errors_of(f, "expansion"), ki = errors_of(f, "kirchhoff");
    const ojson band = f.value("band", ojson::object());
    rows.push_back({num(f, "frequency_hz", "{:g}"), num(ho, "far"), num(band, "far_p90"), num(ho, "near"),
                    num(band, "near_p90"), num(ho, "velocity", "{:.3f}"), num(band, "velocity_p90", "{:.3f}"),
                    num(eq, "far"), num(eq, "near"), num(ex, "far"), num(ex, "near"), num(ki, "far")});
  }
  h.table({"f (Hz)", "holography far", "band p90", "near (2.5 cm)", "band p90", "velocity", "band p90",
           "equiv. sources far", "near", "expansion far", "near", "PU Kirchhoff far"},
          rows);
  if (s.acoustics.contains("kirchhoff_note")) h.note(s.acoustics["kirchhoff_note"].get<std::string>());

  h.heading("What the turntable adds: the angle-0 set-up alone");
  const ojson& a0 = s.angle0_only;
  if (a0.contains("frequencies")) {
    h.paragraph(
        fmt::format("The same data restricted to the points the arm reaches with the table at 0: coverage {} "
                    "against {} with the turntable.",
                    num(a0, "coverage", "{:.3f}"), fmt::format("{:.3f}", s.coverage_measured)));
    rows.clear();
    const auto fs = s.acoustics.value("frequencies", ojson::array());
    for (size_t i = 0; i < a0["frequencies"].size(); ++i) {
      const ojson& o = a0["frequencies"][i];
      const ojson t = i < fs.size() ? errors_of(fs[i], "holography") : ojson::object();
      rows.push_back({num(o, "frequency_hz", "{:g}"), num(t, "far"), num(o, "far"), num(t, "near"), num(o, "near"),
                      num(t, "velocity", "{:.3f}"), num(o, "velocity", "{:.3f}")});
    }
    h.table({"f (Hz)", "far (turntable)", "far (angle 0 only)", "near (turntable)", "near (angle 0 only)",
             "velocity (turntable)", "velocity (angle 0 only)"},
            rows);
  } else {
    h.paragraph(a0.value("note", std::string("not computed")));
  }

  h.heading("Timings");
  rows.clear();
  for (const auto& [name, sec] : s.times.entries()) rows.push_back({name, fmt::format("{:.1f} s", sec)});
  h.table({"stage", "wall-clock"}, rows);
  return h.str();
}

}  // namespace metrobot::pipelines
