#include "metrobot/pipelines/characterize_report.hpp"

#include <cmath>

#include <fmt/format.h>

#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/report/html.hpp"
#include "metrobot/report/surface.hpp"
#include "metrobot/report/svg.hpp"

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

report::P3 p3(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

/// |v_n| (mm/s) per triangle of the reconstructed surface (P0: its own; P1: its corners' mean).
std::vector<report::Facet> velocity_facets(const acoustics::TriMesh& m, const std::vector<cd>& v) {
  std::vector<report::Facet> out;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    report::Facet f;
    for (int c = 0; c < 3; ++c) f.corners[size_t(c)] = p3(m.vertices_m[size_t(m.triangles[t][size_t(c)])]);
    if (v.size() == m.triangles.size())
      f.value = 1e3 * std::abs(v[t]);
    else if (v.size() == m.vertices_m.size())
      for (int c = 0; c < 3; ++c) f.value += 1e3 * std::abs(v[size_t(m.triangles[t][size_t(c)])]) / 3;
    out.push_back(f);
  }
  return out;
}

std::vector<double> figure_of(const ojson& fs, const char* method, const char* key) {
  std::vector<double> y;
  for (const auto& f : fs) {
    const ojson e = method ? errors_of(f, method) : f.value("band", ojson::object());
    y.push_back(e.contains(key) && e[key].is_number() ? e[key].get<double>() : NAN);
  }
  return y;
}

}  // namespace

std::vector<CharacterizeFigure> characterize_acoustic_figures(const CharacterizeAcousticsResult& r,
                                                              const CharacterizeSummary& sum) {
  std::vector<CharacterizeFigure> out;
  const ojson fs = sum.acoustics.value("frequencies", ojson::array());
  std::vector<double> x;
  for (const auto& f : fs) x.push_back(f.value("frequency_hz", 0.0));
  // Errors and bands over frequency.
  std::vector<report::Series> series;
  auto add = [&](const char* name, std::vector<double> y, bool line) {
    bool any = false;
    for (double v : y) any = any || std::isfinite(v);
    if (!any) return;
    report::Series se;
    se.name = name;
    se.x = x;
    se.y = std::move(y);
    se.line = line;
    series.push_back(std::move(se));
  };
  const std::string far_at = fmt::format("far ({:g} m)", r.options.far_radius_m),
                    near_at = fmt::format("near ({:g} cm)", 100 * r.options.near_distance_m);
  add(("holography, " + far_at).c_str(), figure_of(fs, "holography", "far"), true);
  add("stated band p90, far", figure_of(fs, nullptr, "far_p90"), false);
  add(("holography, " + near_at).c_str(), figure_of(fs, "holography", "near"), true);
  add("stated band p90, near", figure_of(fs, nullptr, "near_p90"), false);
  add("holography, surface velocity", figure_of(fs, "holography", "velocity"), true);
  add("equivalent sources, far", figure_of(fs, "equivalent_sources", "far"), true);
  add("PU Kirchhoff, far", figure_of(fs, "kirchhoff", "far"), true);
  if (sum.angle0_only.contains("frequencies")) {
    std::vector<double> y;
    for (const auto& f : sum.angle0_only["frequencies"]) y.push_back(f.value("far", NAN));
    add("angle 0 alone, far", y, true);
  }
  if (!series.empty()) {
    report::ChartOptions co;
    co.title = "Relative L2 error against the simulated truth, and the stated band";
    co.x_label = "frequency (Hz)";
    co.y_label = "relative L2 error";
    co.log_y = true;
    co.y_from_zero = false;
    out.push_back({"acoustics", report::line_chart(series, co),
                   "Errors over frequency of every reconstruction (lines) and the band the software states "
                   "(points: its 90 % quantile)."});
  }
  // Per frequency: the surface velocity and the far field's directivity
  // (the holography's prediction on a finer sphere than the band's targets).
  acoustics::GeodesicSphereOptions unit;
  unit.diameter_m = 2;
  unit.target_edge_m = 0.15;
  const acoustics::TriMesh sphere = acoustics::geodesic_sphere(unit);
  std::vector<Vec3> dirs_at_r;
  for (const Vec3& d : sphere.vertices_m) dirs_at_r.push_back(r.far_center_m + r.options.far_radius_m * d.normalized());
  for (const auto& f : r.frequencies) {
    const auto facets = velocity_facets(f.holography->model->problem.mesh, f.holography->normal_velocity);
    report::MeshViewOptions mo;
    mo.value_label = "|v_n| (mm/s)";
    mo.width = 460;
    mo.title = fmt::format("{:g} Hz, seen from +x+y", f.frequency_hz);
    const std::string a = report::mesh_view(facets, mo);
    mo.view_azimuth_rad += M_PI;
    mo.title = fmt::format("{:g} Hz, seen from -x-y", f.frequency_hz);
    const std::string b = report::mesh_view(facets, mo);
    out.push_back({"acoustics", report::side_by_side(a, b, mo.width, mo.height),
                   fmt::format("Reconstructed outward normal velocity on the scanned surface at {:g} Hz (magnitude; "
                               "holography), two opposite views.",
                               f.frequency_hz)});
    {
      const std::vector<cd> p = acoustics::holography_predict(*f.holography, dirs_at_r, r.holography_options);
      std::vector<report::Facet> bf;
      for (const auto& t : sphere.triangles) {
        report::Facet fc;
        for (int c = 0; c < 3; ++c) {
          fc.corners[size_t(c)] = p3(sphere.vertices_m[size_t(t[size_t(c)])].normalized());
          fc.value += std::abs(p[size_t(t[size_t(c)])]) / 3;
        }
        bf.push_back(fc);
      }
      report::BalloonOptions bo;
      bo.title = fmt::format("{:g} Hz", f.frequency_hz);
      bo.value_label = fmt::format("|p| (Pa) at {:g} m", r.options.far_radius_m);
      out.push_back({"acoustics", report::balloon(bf, bo),
                     fmt::format("Far-field directivity at {:g} Hz predicted by the holography ({:.1f} m sphere "
                                 "about the object's centre).",
                                 f.frequency_hz, r.options.far_radius_m)});
    }
  }
  return out;
}

std::string characterize_report_html(const CharacterizeSummary& s) {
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
  for (const auto& f : s.figures)
    if (f.section == "coverage") h.figure(f.svg, f.caption);

  h.heading("Acoustics: reconstruction on the scanned surface");
  rows.clear();
  for (const auto& f : s.acoustics.value("frequencies", ojson::array())) {
    const ojson ho = errors_of(f, "holography"), eq = errors_of(f, "equivalent_sources"),
                ex = errors_of(f, "expansion"), ki = errors_of(f, "kirchhoff");
    const ojson band = f.value("band", ojson::object());
    rows.push_back({num(f, "frequency_hz", "{:g}"), num(ho, "far"), num(band, "far_p90"), num(ho, "near"),
                    num(band, "near_p90"), num(ho, "velocity", "{:.3f}"), num(band, "velocity_p90", "{:.3f}"),
                    num(band, "velocity_stencil", "{:.3f}"), num(eq, "far"), num(eq, "near"), num(ex, "far"),
                    num(ex, "near"), num(ki, "far")});
  }
  h.table({"f (Hz)", "holography far", "band p90", "near", "band p90", "velocity", "band p90", "of it stencil",
           "equiv. sources far", "near", "expansion far", "near", "PU Kirchhoff far"},
          rows);
  if (s.acoustics.contains("band_note")) h.paragraph("Bands: " + s.acoustics["band_note"].get<std::string>() + ".");
  if (s.acoustics.contains("kirchhoff_note")) h.note(s.acoustics["kirchhoff_note"].get<std::string>());
  for (const auto& f : s.figures)
    if (f.section == "acoustics") h.figure(f.svg, f.caption);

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

std::string characterize_section_html(const CharacterizeSummary& s, const std::string& link) {
  report::HtmlReport h("");
  const ojson ms = s.acoustics.value("measurement_surface", ojson::object()),
              tg = s.acoustics.value("targets", ojson::object());
  h.paragraph(fmt::format(
      "The object stands on a turntable; the arm scans it at {} angle(s), measures on a conformal surface {} m "
      "around the scanned mesh, and the holography reconstructs the field on the scanned surface. Full report: {}.",
      s.setups.size(), num(ms, "distance_m", "{:g}"), link));
  for (const auto& why : s.reliability_issues) h.note("NOT RELIABLE: " + why);
  std::vector<std::vector<std::string>> rows;
  const auto fs = s.acoustics.value("frequencies", ojson::array());
  for (size_t i = 0; i < fs.size(); ++i) {
    const ojson ho = errors_of(fs[i], "holography"), band = fs[i].value("band", ojson::object());
    const ojson a0 = s.angle0_only.contains("frequencies") && i < s.angle0_only["frequencies"].size()
                         ? ojson(s.angle0_only["frequencies"][i])
                         : ojson::object();
    rows.push_back({num(fs[i], "frequency_hz", "{:g}"), num(ho, "far"), num(band, "far_p90"), num(ho, "near"),
                    num(ho, "velocity", "{:.3f}"), num(a0, "far")});
  }
  h.paragraph(fmt::format("Scan Chamfer {} against the true object; {:.1f} % of the measurement surface measured.",
                          num(s.geometry_truth, "chamfer_decimated_m", "{:.2e} m"), 100 * s.coverage_measured));
  h.table({"f (Hz)", "far (" + num(tg, "far_radius_m", "{:g}") + " m)", "band p90",
           "near (" + num(tg, "near_distance_m", "{:g}") + " m)", "velocity", "far, angle 0 alone"},
          rows);
  for (const auto& f : s.figures) h.figure(f.svg, f.caption);
  return h.body();
}

}  // namespace metrobot::pipelines
