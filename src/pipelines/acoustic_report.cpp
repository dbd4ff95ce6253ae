// The acoustic campaign's report section.
#include "metrobot/pipelines/acoustic_report.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "metrobot/report/html.hpp"
#include "metrobot/report/surface.hpp"
#include "metrobot/report/svg.hpp"

namespace metrobot::pipelines {

using namespace metrobot::acoustics;

namespace {

report::P3 p3(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

/// Facets of a measurement mesh coloured by per-point values (NaN: not measured).
std::vector<report::Facet> mesh_facets(const TriMesh& mesh, ElementKind kind, const std::vector<MeasurementPoint>& pts,
                                       const std::vector<double>& point_values) {
  std::vector<report::Facet> f;
  std::vector<double> per_element(kind == ElementKind::P0 ? mesh.triangles.size() : mesh.vertices_m.size(), NAN);
  for (size_t i = 0; i < pts.size(); ++i) per_element[pts[i].element] = point_values[i];
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    report::Facet x;
    for (int k = 0; k < 3; ++k) x.corners[k] = p3(mesh.vertices_m[mesh.triangles[t][k]]);
    if (kind == ElementKind::P0) {
      x.value = per_element[t];
    } else {
      double s = 0;
      bool all = true;
      for (int k = 0; k < 3; ++k) {
        const double v = per_element[mesh.triangles[t][k]];
        all = all && std::isfinite(v);
        s += v;
      }
      x.value = all ? s / 3 : NAN;
    }
    f.push_back(x);
  }
  return f;
}

double wrap_deg(double a) {
  while (a > 180) a -= 360;
  while (a <= -180) a += 360;
  return a;
}

/// Measured amplitude (dB re the largest) and phase on the mesh at fm.
std::pair<std::string, std::string> measured_maps(const TriMesh& mesh, ElementKind elements, const AcousticSetup& setup,
                                                  const std::vector<PressureSample>& samples, double fm) {
  const auto& mpts = setup.points;
  std::map<std::pair<long, long>, size_t> index_of;  // mesh point lookup by rounded position
  auto key = [](const Vec3& v) {
    return std::make_pair(std::lround(v.x() * 1e5) * 100000L + std::lround(v.y() * 1e5), std::lround(v.z() * 1e5));
  };
  for (size_t i = 0; i < mpts.size(); ++i) index_of[key(mpts[i].position_m)] = i;
  std::vector<double> amp(mpts.size(), NAN), phase(mpts.size(), NAN);
  double pmax = 0;
  for (const auto& r : samples)
    if (r.frequency_hz == fm) pmax = std::max(pmax, std::abs(r.pressure_pa));
  for (const auto& r : samples) {
    if (r.frequency_hz != fm) continue;
    auto it = index_of.find(key(r.x_m));
    if (it == index_of.end()) continue;
    amp[it->second] = 20 * std::log10(std::abs(r.pressure_pa) / pmax);
    phase[it->second] = std::arg(r.pressure_pa) * 180 / M_PI;
  }
  const size_t measured =
      static_cast<size_t>(std::count_if(amp.begin(), amp.end(), [](double v) { return std::isfinite(v); }));
  report::SurfaceMapOptions so;
  so.center = p3(setup.center_m);
  so.title =
      fmt::format("Measured amplitude at {:g} Hz ({} of {} points; grey: not reachable)", fm, measured, mpts.size());
  so.value_label = "dB re max";
  const std::string amp_svg = report::surface_map(mesh_facets(mesh, elements, mpts, amp), so);
  so.title = fmt::format("Measured phase at {:g} Hz", fm);
  so.value_label = "phase (deg)";
  so.map = report::ColorMap::Cyclic;
  so.vmin = -180;
  so.vmax = 180;
  return {amp_svg, report::surface_map(mesh_facets(mesh, elements, mpts, phase), so)};
}

/// Level and phase of the prediction against the analytic field over the circle.
std::pair<std::string, std::string> circle_charts(const FrequencyFit& fit, const FrequencyScore& score,
                                                  double circle_radius_m, ReconstructionMethod method) {
  const double fm = fit.frequency_hz;
  const size_t n = fit.predicted.size();
  std::vector<double> ang, a_pred, a_ref, ph_pred, ph_ref;
  for (size_t i = 0; i < n; ++i) {
    ang.push_back(360.0 * i / n);
    a_pred.push_back(20 * std::log10(std::abs(fit.predicted[i]) / 2e-5));
    a_ref.push_back(20 * std::log10(std::abs(score.reference[i]) / 2e-5));
    ph_pred.push_back(wrap_deg(std::arg(fit.predicted[i]) * 180 / M_PI));
    ph_ref.push_back(wrap_deg(std::arg(score.reference[i]) * 180 / M_PI));
  }
  report::ChartOptions co;
  co.title = fmt::format("Predicted vs analytic on the r = {:g} m circle, {:g} Hz", circle_radius_m, fm);
  co.x_label = "azimuth about the source centre (deg)";
  co.y_label = "SPL (dB re 20 µPa)";
  co.y_from_zero = false;
  report::Series sp{"predicted (" + std::string(to_string(method)) + ")", ang, a_pred, "", false, true};
  report::Series sr{"analytic reference", ang, a_ref, "#222", false, true};
  const std::string level_svg = report::line_chart({sr, sp}, co);
  co.title = fmt::format("Phase on the circle, {:g} Hz", fm);
  co.y_label = "phase (deg)";
  const std::string phase_svg =
      report::line_chart({report::Series{"analytic reference", ang, ph_ref, "#222", true, false},
                          report::Series{"predicted", ang, ph_pred, "", true, false}},
                         co);
  return {level_svg, phase_svg};
}

/// Far-field directivity of the fitted model: |P| r on a 50 m sphere.
std::string directivity_balloon(const FieldReconstructor& model, const Vec3& center, double fm) {
  GeodesicSphereOptions bo;
  bo.diameter_m = 2.0;
  bo.target_edge_m = 0.12;
  const TriMesh unit = geodesic_sphere(bo);
  const double far_r = 50.0;
  std::vector<Vec3> far_pts;
  for (const auto& t : unit.triangles)
    far_pts.push_back(
        center + far_r * ((unit.vertices_m[t[0]] + unit.vertices_m[t[1]] + unit.vertices_m[t[2]]) / 3.0).normalized());
  const std::vector<cd> far_p = model.predict(far_pts);
  std::vector<report::Facet> bal;
  for (size_t t = 0; t < unit.triangles.size(); ++t) {
    report::Facet x;
    for (int k = 0; k < 3; ++k) x.corners[k] = p3(unit.vertices_m[unit.triangles[t][k]]);
    x.value = std::abs(far_p[t]) * far_r;
    bal.push_back(x);
  }
  report::BalloonOptions bopt;
  bopt.title = fmt::format("Far-field directivity at {:g} Hz (reconstructed)", fm);
  bopt.value_label = "|P| r (Pa m)";
  return report::balloon(bal, bopt);
}

/// The opening paragraph: what was measured and how it was reconstructed.
std::string campaign_paragraph(ElementKind elements, const AcousticSetup& setup, const AcousticCampaignFacts& f) {
  const ReconstructionOptions& r = setup.reconstruction;
  const MicrophoneOptions& mic = f.microphone;
  return fmt::format(
      "{} measurement points ({} mesh, {}), {} measured by the simulated robot and microphone on the campaign "
      "runner in {:.1f} s, {} not reachable (reasons in journal/ and measurements.json), {} failed. Source: {}; "
      "noise: position {:g} m per axis, measurement {:g} ({}). Reconstruction: {}, regularisation {}; centre "
      "({:.3f}, {:.3f}, {:.3f}) m, source radius {:.3f} m (expansion order ceil(k r) + 3).",
      setup.points.size(), to_string(elements), f.geodesic_sphere ? "geodesic sphere" : "mesh file", f.measured,
      f.campaign_time_s, f.skipped, f.failed, f.source, mic.sigma_position_m, mic.sigma_measure,
      mic.biased ? "the reference setup's biased model" : "unbiased, complex circular", to_string(r.method),
      to_string(r.regularisation), setup.center_m.x(), setup.center_m.y(), setup.center_m.z(), r.source_radius_m);
}

}  // namespace

std::string acoustic_campaign_section(const TriMesh& mesh, ElementKind elements, const AcousticSetup& setup,
                                      const std::vector<PressureSample>& samples, const std::vector<FrequencyFit>& fits,
                                      const std::vector<FrequencyScore>& scores, const AcousticCampaignFacts& facts) {
  const ReconstructionMethod method = setup.reconstruction.method;
  const size_t mid = fits.size() / 2;
  const double fm = fits[mid].frequency_hz;
  const auto [amp_svg, phase_svg] = measured_maps(mesh, elements, setup, samples, fm);
  const auto [circle_svg, circle_phase_svg] = circle_charts(fits[mid], scores[mid], facts.circle_radius_m, method);
  std::vector<double> fs_hz, err;
  for (size_t i = 0; i < fits.size(); ++i) {
    fs_hz.push_back(fits[i].frequency_hz);
    err.push_back(scores[i].relative_l2_error);
  }
  report::ChartOptions ce;
  ce.title = "Relative L2 error on the circle over frequency";
  ce.x_label = "frequency (Hz)";
  ce.y_label = "relative L2 error";
  ce.log_y = true;
  const std::string err_svg = report::line_chart({report::Series{to_string(method), fs_hz, err}}, ce);
  const std::string balloon_svg = directivity_balloon(*fits[mid].model, setup.center_m, fm);

  report::HtmlReport frag("");
  frag.paragraph(campaign_paragraph(elements, setup, facts));
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < fits.size(); ++i)
    rows.push_back({fmt::format("{:g}", fs_hz[i]), fmt::format("{}", fits[i].points), fmt::format("{:.3e}", err[i]),
                    fmt::format("{:.2e}", fits[i].fit.regularisation.lambda),
                    fmt::format("{:.3g}", fits[i].fit.regularisation.residual_rel)});
  frag.table({"frequency (Hz)", "points", "relative L2 error (circle)", "λ (GCV)", "relative residual"}, rows);
  if (facts.skipped > 0)
    frag.note(fmt::format(
        "{} of {} points could not be reached (mostly the far side of the sphere, behind the source as seen from "
        "the robot, and around the stand): the field there is extrapolated, and the error grows with frequency as "
        "the expansion needs more terms. Measuring the far side too (a second set-up with the source turned, or a "
        "turntable) closes the gap.",
        facts.skipped, setup.points.size()));
  frag.figure(amp_svg,
              "Measured pressure amplitude on the measurement mesh (azimuth/elevation about its centre); "
              "grey elements were not reachable by the robot in this cell.");
  frag.figure(phase_svg, "Measured phase on the mesh (cyclic colour map).");
  frag.figure(circle_svg, "Predicted pressure level over the circle against the analytic field.");
  frag.figure(circle_phase_svg, "Predicted phase over the circle against the analytic field.");
  frag.figure(err_svg, "Relative L2 error of the prediction on the circle, every frequency of the campaign.");
  frag.figure(balloon_svg,
              "Directivity balloon: radius and colour are the far-field magnitude of the reconstructed "
              "field.");
  return frag.body();
}

std::string acoustic_campaign_page(const std::string& section, const std::vector<std::string>& reliability_issues) {
  report::HtmlReport page("metrobot acoustic campaign");
  if (!reliability_issues.empty())
    page.note("Not to be trusted as it stands: " + fmt::format("{}", fmt::join(reliability_issues, "; ")));
  page.raw(section);
  return page.str();
}

}  // namespace metrobot::pipelines
