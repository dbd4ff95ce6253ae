// Acoustic campaign -> reconstruction -> report; the noise study.
#include "metrobot/jobs/acoustic_report.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/acoustics/field_reconstructor.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/microphone.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/devices/microphone_device.hpp"
#include "metrobot/jobs/acoustic_campaign.hpp"
#include "metrobot/jobs/campaign_jobs.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/planning/environment.hpp"
#include "metrobot/report/html.hpp"
#include "metrobot/report/surface.hpp"
#include "metrobot/report/svg.hpp"

namespace metrobot::jobs {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace metrobot::acoustics;

namespace {

report::P3 p3(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

std::vector<Vec3> circle_points(const Vec3& c, double r, int n) {
  std::vector<Vec3> pts;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    pts.push_back(c + r * Vec3(std::cos(a), std::sin(a), 0));
  }
  return pts;
}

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

}  // namespace

AcousticCampaignResult run_acoustic_campaign(const AcousticCampaignJob& job) {
  if (job.config.empty()) throw InputError("", 0, "CONFIG", "a campaign YAML is required");
  if (job.output.empty()) throw InputError("", 0, "--output", "an output directory is required");
  if (!(job.circle_radius_m > 0)) throw InputError("", 0, "--circle-radius", "must be positive (m)");
  if (job.circle_points < 8) throw InputError("", 0, "--circle-points", "need at least 8 points");
  ReconstructionOptions ropt;
  ropt.method = reconstruction_method_from_string(job.method, "--method");
  ropt.regularisation = parse_regularisation(job.regularisation);
  if (needs_complete_surface(ropt.method))
    throw InputError("", 0, "--method",
                     "BEM needs every point of the closed mesh; a campaign measures only the reachable ones "
                     "(use expansion or equivalent-sources)",
                     job.method);

  // Everything the report needs from the config, read before the campaign runs.
  YAML::Node root = load_yaml_file(job.config);
  plan::Environment env;
  if (YAML::Node c = root["cell"]) {
    fs::path cp = c.as<std::string>();
    if (cp.is_relative()) cp = fs::path(job.config).parent_path() / cp;
    env = plan::Environment::from_yaml_file(cp.string());
  }
  if (!root["trajectory"] || root["trajectory"]["type"].as<std::string>("") != "acoustic_mesh")
    throw InputError(job.config, root["trajectory"] ? root["trajectory"].Mark().line + 1 : 1, "trajectory.type",
                     "an acoustic campaign needs trajectory type acoustic_mesh");
  const AcousticTrajectory traj = acoustic_trajectory(root["trajectory"], job.config, env);
  const auto mpts = measurement_points(traj.mesh, traj.elements);
  Vec3 center;
  double radius;
  if (!fit_sphere(traj.mesh.vertices_m, center, radius, 1e-3)) {
    center = Vec3::Zero();
    for (const auto& v : traj.mesh.vertices_m) center += v;
    center /= static_cast<double>(traj.mesh.vertices_m.size());
  }
  ropt.center_m = center;
  ropt.medium = Medium{};
  if (job.source_radius_m > 0)
    ropt.source_radius_m = job.source_radius_m;
  else if (env.studied.defined)
    ropt.source_radius_m = 0.5 * env.studied.size.norm();
  else
    ropt.source_radius_m = 0.4 * radius;

  const fs::path out = job.output;
  const fs::path jdir = out / "journal";
  const auto t0 = std::chrono::steady_clock::now();
  CampaignRunResult cr;
  if (fs::exists(jdir / "campaign.json")) {
    spdlog::info("acoustic campaign: resuming {}", jdir.string());
    cr = campaign_resume(jdir.string(), job.stop_flag);
  } else {
    spdlog::info("acoustic campaign: {} points on the measurement mesh", mpts.size());
    cr = campaign_run(job.config, jdir.string(), job.stop_flag);
  }
  const double campaign_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (cr.exit_status != kCampaignFinished && cr.exit_status != kCampaignFinishedFailed) {
    AcousticCampaignResult r;
    r.summary = {{"exit_status", cr.exit_status}, {"journal", jdir.string()}, {"status", cr.status}};
    return r;
  }
  const CollectedMeasurements col = collect_acoustic_campaign(jdir.string());
  if (col.samples.empty()) throw InputError(jdir.string(), 0, "--journal", "no point of the mesh could be measured");
  const metrobot::dev::MicrophoneDeviceOptions dev = metrobot::dev::MicrophoneDeviceOptions::from_json(col.campaign["definition"]["options"]["device"], job.config);
  const auto sources = parse_source_spec(dev.source, "device.source");
  ropt.medium = dev.medium;
  ropt.validate();

  // Per frequency: measured points, fit, prediction on the circle, error.
  std::map<double, std::vector<const PressureSample*>> by_f;
  for (const auto& s : col.samples) by_f[s.frequency_hz].push_back(&s);
  const auto circle = circle_points(center, job.circle_radius_m, job.circle_points);
  std::vector<PressureSample> predicted_rows;
  std::vector<std::string> reliability_issues;
  json per_f = json::array();
  std::vector<double> fs_hz, err, lambdas;
  std::vector<std::unique_ptr<FieldReconstructor>> models;
  FieldReconstructorOptions fopt;
  fopt.reconstruction = ropt;
  std::vector<std::vector<cd>> pred_c, ref_c;
  for (const auto& [f, rows] : by_f) {
    std::vector<Vec3> x;
    std::vector<cd> p;
    for (const auto* r : rows) {
      x.push_back(r->x_m);
      p.push_back(r->pressure_pa);
    }
    std::unique_ptr<FieldReconstructor> m = make_field_reconstructor(fopt);
    const FitReport& fit = m->fit(x, p, f);
    // What the tool can tell is wrong is said, not hidden in a small figure:
    // prediction points inside the region where the method is valid, and a
    // fit the reconstruction itself marks unreliable (issue 17.4).
    const std::vector<char> valid = m->valid_targets(circle);
    const size_t inside = static_cast<size_t>(std::count(valid.begin(), valid.end(), 0));
    if (inside > 0) {
      const std::string why = fmt::format(
          "{:g} Hz: {} of {} prediction points lie within {:.3f} m of the centre, inside the region where the {} is "
          "not valid (the field there is not the radiated field); use a larger --circle-radius",
          f, inside, circle.size(), fit.validity_radius_m, job.method);
      spdlog::warn("acoustic campaign: {}", why);
      reliability_issues.push_back(why);
    }
    for (const auto& why : fit.reliability_issues) {
      spdlog::warn("acoustic campaign: {:g} Hz: {}", f, why);
      reliability_issues.push_back(fmt::format("{:g} Hz: {}", f, why));
    }
    std::vector<cd> pc = m->predict(circle);
    std::vector<cd> rc;
    for (const auto& c : circle) rc.push_back(pressure(sources, c, f, dev.medium));
    const double e = relative_l2_error(pc, rc);
    const RegularisationReport& reg = fit.regularisation;
    fs_hz.push_back(f);
    err.push_back(e);
    lambdas.push_back(reg.lambda);
    for (size_t i = 0; i < circle.size(); ++i) predicted_rows.push_back({circle[i], f, pc[i]});
    per_f.push_back({{"frequency_hz", f}, {"points", x.size()}, {"relative_l2_error", e},
                     {"lambda", reg.lambda}, {"condition", reg.condition}, {"residual_rel", reg.residual_rel},
                     {"order", fit.order}});
    models.push_back(std::move(m));
    pred_c.push_back(std::move(pc));
    ref_c.push_back(std::move(rc));
  }
  // Pictures at the middle frequency.
  const size_t mid = fs_hz.size() / 2;
  const double fm = fs_hz[mid];
  std::map<std::pair<long, long>, size_t> index_of;  // mesh point lookup by rounded position
  auto key = [](const Vec3& v) { return std::make_pair(std::lround(v.x() * 1e5) * 100000L + std::lround(v.y() * 1e5), std::lround(v.z() * 1e5)); };
  for (size_t i = 0; i < mpts.size(); ++i) index_of[key(mpts[i].position_m)] = i;
  std::vector<double> amp(mpts.size(), NAN), phase(mpts.size(), NAN);
  double pmax = 0;
  for (const auto* r : by_f[fm]) pmax = std::max(pmax, std::abs(r->pressure_pa));
  for (const auto* r : by_f[fm]) {
    auto it = index_of.find(key(r->x_m));
    if (it == index_of.end()) continue;
    amp[it->second] = 20 * std::log10(std::abs(r->pressure_pa) / pmax);
    phase[it->second] = std::arg(r->pressure_pa) * 180 / M_PI;
  }
  std::vector<report::P3> measured_pts;
  for (size_t i = 0; i < mpts.size(); ++i)
    if (std::isfinite(amp[i])) measured_pts.push_back(p3(mpts[i].position_m));
  report::SurfaceMapOptions so;
  so.center = p3(center);
  so.title = fmt::format("Measured amplitude at {:g} Hz ({} of {} points; grey: not reachable)", fm, measured_pts.size(),
                         mpts.size());
  so.value_label = "dB re max";
  const std::string amp_svg = report::surface_map(mesh_facets(traj.mesh, traj.elements, mpts, amp), so);
  so.title = fmt::format("Measured phase at {:g} Hz", fm);
  so.value_label = "phase (deg)";
  so.map = report::ColorMap::Cyclic;
  so.vmin = -180;
  so.vmax = 180;
  const std::string phase_svg = report::surface_map(mesh_facets(traj.mesh, traj.elements, mpts, phase), so);

  std::vector<double> ang, a_pred, a_ref, ph_pred, ph_ref;
  for (size_t i = 0; i < circle.size(); ++i) {
    ang.push_back(360.0 * i / circle.size());
    a_pred.push_back(20 * std::log10(std::abs(pred_c[mid][i]) / 2e-5));
    a_ref.push_back(20 * std::log10(std::abs(ref_c[mid][i]) / 2e-5));
    ph_pred.push_back(wrap_deg(std::arg(pred_c[mid][i]) * 180 / M_PI));
    ph_ref.push_back(wrap_deg(std::arg(ref_c[mid][i]) * 180 / M_PI));
  }
  report::ChartOptions co;
  co.title = fmt::format("Predicted vs analytic on the r = {:g} m circle, {:g} Hz", job.circle_radius_m, fm);
  co.x_label = "azimuth about the source centre (deg)";
  co.y_label = "SPL (dB re 20 µPa)";
  co.y_from_zero = false;
  report::Series sp{"predicted (" + std::string(to_string(ropt.method)) + ")", ang, a_pred, "", false, true};
  report::Series sr{"analytic reference", ang, a_ref, "#222", false, true};
  const std::string circle_svg = report::line_chart({sr, sp}, co);
  co.title = fmt::format("Phase on the circle, {:g} Hz", fm);
  co.y_label = "phase (deg)";
  const std::string circle_phase_svg =
      report::line_chart({report::Series{"analytic reference", ang, ph_ref, "#222", true, false},
                          report::Series{"predicted", ang, ph_pred, "", true, false}},
                         co);
  report::ChartOptions ce;
  ce.title = "Relative L2 error on the circle over frequency";
  ce.x_label = "frequency (Hz)";
  ce.y_label = "relative L2 error";
  ce.log_y = true;
  const std::string err_svg = report::line_chart({report::Series{to_string(ropt.method), fs_hz, err}}, ce);

  // Far-field directivity: |P| r on a large sphere, normalised.
  GeodesicSphereOptions bo;
  bo.diameter_m = 2.0;
  bo.target_edge_m = 0.12;
  const TriMesh unit = geodesic_sphere(bo);
  const double far_r = 50.0;
  std::vector<Vec3> far_pts;
  for (const auto& t : unit.triangles)
    far_pts.push_back(center +
                      far_r * ((unit.vertices_m[t[0]] + unit.vertices_m[t[1]] + unit.vertices_m[t[2]]) / 3.0).normalized());
  const std::vector<cd> far_p = models[mid]->predict(far_pts);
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
  const std::string balloon_svg = report::balloon(bal, bopt);

  // Report.
  const int measured = static_cast<int>(col.measured_waypoints.size());
  std::string body;
  {
    report::HtmlReport frag("");
    frag.paragraph(fmt::format(
        "{} measurement points ({} mesh, {}), {} measured by the simulated robot and microphone on the campaign "
        "runner in {:.1f} s, {} not reachable (reasons in journal/ and measurements.json), {} failed. Source: {}; "
        "noise: position {:g} m per axis, measurement {:g} ({}). Reconstruction: {}, regularisation {}; centre "
        "({:.3f}, {:.3f}, {:.3f}) m, source radius {:.3f} m (expansion order ceil(k r) + 3).",
        mpts.size(), to_string(traj.elements), traj.summary.contains("sphere") ? "geodesic sphere" : "mesh file",
        measured, campaign_s, col.skipped.size(), col.failed.size(), dev.source, dev.microphone.sigma_position_m,
        dev.microphone.sigma_measure, dev.microphone.biased ? "the reference setup's biased model" : "unbiased, complex circular",
        to_string(ropt.method), to_string(ropt.regularisation), center.x(), center.y(), center.z(),
        ropt.source_radius_m));
    std::vector<std::vector<std::string>> rows;
    for (size_t i = 0; i < fs_hz.size(); ++i)
      rows.push_back({fmt::format("{:g}", fs_hz[i]), fmt::format("{}", per_f[i]["points"].get<size_t>()),
                      fmt::format("{:.3e}", err[i]), fmt::format("{:.2e}", lambdas[i]),
                      fmt::format("{:.3g}", per_f[i]["residual_rel"].get<double>())});
    frag.table({"frequency (Hz)", "points", "relative L2 error (circle)", "λ (GCV)", "relative residual"}, rows);
    if (!col.skipped.empty())
      frag.note(fmt::format(
          "{} of {} points could not be reached (mostly the far side of the sphere, behind the source as seen from "
          "the robot, and around the stand): the field there is extrapolated, and the error grows with frequency as "
          "the expansion needs more terms. Measuring the far side too (a second set-up with the source turned, or a "
          "turntable) closes the gap.",
          col.skipped.size(), mpts.size()));
    frag.figure(amp_svg, "Measured pressure amplitude on the measurement mesh (azimuth/elevation about its centre); "
                         "grey elements were not reachable by the robot in this cell.");
    frag.figure(phase_svg, "Measured phase on the mesh (cyclic colour map).");
    frag.figure(circle_svg, "Predicted pressure level over the circle against the analytic field.");
    frag.figure(circle_phase_svg, "Predicted phase over the circle against the analytic field.");
    frag.figure(err_svg, "Relative L2 error of the prediction on the circle, every frequency of the campaign.");
    frag.figure(balloon_svg, "Directivity balloon: radius and colour are the far-field magnitude of the reconstructed "
                             "field.");
    body = frag.body();
  }
  const std::string inner = body;

  report::HtmlReport page("metrobot acoustic campaign");
  json summary = {{"config", job.config},
                  {"journal", jdir.string()},
                  {"points", mpts.size()},
                  {"measured", measured},
                  {"skipped", col.skipped.size()},
                  {"failed", col.failed.size()},
                  {"campaign_time_s", campaign_s},
                  {"method", to_string(ropt.method)},
                  {"regularisation", to_string(ropt.regularisation)},
                  {"source_radius_m", ropt.source_radius_m},
                  {"center_m", {center.x(), center.y(), center.z()}},
                  {"circle_radius_m", job.circle_radius_m},
                  {"frequencies", per_f},
                  {"device", dev.to_json()},
                  {"reliable", reliability_issues.empty()},
                  {"reliability_issues", reliability_issues},
                  {"convention", kConvention}};
  if (!reliability_issues.empty())
    page.note("Not to be trusted as it stands: " + fmt::format("{}", fmt::join(reliability_issues, "; ")));
  page.raw(inner);
  OutputSet os(out.string());
  os.add("measurements.csv", format_measurements_csv(col.samples));
  os.add("prediction.csv", format_measurements_csv(predicted_rows));
  os.add("report.html", page.str());
  os.add("summary.json", summary.dump(2) + "\n");
  os.commit();
  AcousticCampaignResult r;
  r.summary = summary;
  r.html = inner;
  return r;
}

NoiseStudyResult run_noise_study(const NoiseStudyOptions& o) {
  NoiseStudyResult r;
  const Medium medium;
  // A source that is not at the centre: a monopole plus a tilted point dipole.
  std::vector<Source> src(2);
  src[0].kind = SourceKind::Monopole;
  src[0].position_m = Vec3(0.03, -0.02, 0.04);
  src[1].kind = SourceKind::PointDipole;
  src[1].position_m = Vec3(-0.02, 0.03, 0.0);
  src[1].axis = Vec3(1, 0.5, 0.3).normalized();
  src[1].amplitude = 0.05;
  const auto circle = circle_points(Vec3::Zero(), 0.5, 100);
  std::vector<cd> ref;
  for (const auto& c : circle) ref.push_back(pressure(src, c, o.frequency_hz, medium));
  ReconstructionOptions ro;
  ro.method = ReconstructionMethod::Expansion;
  ro.source_radius_m = 0.1;  // the sources lie within 0.06 m of the centre
  // Plain least squares (well posed here: tens of coefficients, >= 92
  // points), so the mean prediction shows the data's bias alone, not a
  // noise-dependent regularisation shrinkage.
  ro.regularisation.kind = RegularisationKind::None;
  FieldReconstructorOptions fro;
  fro.reconstruction = ro;
  MicrophoneOptions unb, bia;
  unb.sigma_measure = o.sigma;
  bia.sigma_measure = o.sigma;
  bia.biased = true;
  bia.biased_phase_sigma_rad = 2 * M_PI * o.sigma;  // the seed's script: phase error 2 pi sigma
  r.expected_biased_gain = bia.mean_factor();
  Rng rng(o.seed);
  for (double h : o.edges_m) {
    GeodesicSphereOptions so;
    so.diameter_m = o.diameter_m;
    so.target_edge_m = h;
    const TriMesh mesh = geodesic_sphere(so);
    const auto pts = measurement_points(mesh, ElementKind::P1);
    std::vector<Vec3> x;
    std::vector<cd> p;
    for (const auto& m : pts) {
      x.push_back(m.position_m);
      p.push_back(pressure(src, m.position_m, o.frequency_hz, medium));
    }
    double eu = 0, eb = 0, gu = 0, gb = 0;
    for (int t = 0; t < o.trials; ++t) {
      for (int which = 0; which < 2; ++which) {
        std::vector<cd> noisy;
        for (const auto& v : p) noisy.push_back(add_measurement_noise(v, which == 0 ? unb : bia, rng));
        const auto rec = make_field_reconstructor(fro);
        rec->fit(x, noisy, o.frequency_hz);
        const auto pred = rec->predict(circle);
        cd num = 0;
        double den = 0;
        for (size_t i = 0; i < pred.size(); ++i) {
          num += pred[i] * std::conj(ref[i]);
          den += std::norm(ref[i]);
        }
        const double e = relative_l2_error(pred, ref), g = num.real() / den;
        (which == 0 ? eu : eb) += e / o.trials;
        (which == 0 ? gu : gb) += g / o.trials;
      }
    }
    r.points.push_back(static_cast<int>(pts.size()));
    r.error_unbiased.push_back(eu);
    r.error_biased.push_back(eb);
    r.gain_unbiased.push_back(gu);
    r.gain_biased.push_back(gb);
  }
  std::vector<double> n(r.points.begin(), r.points.end());
  report::ChartOptions c;
  c.title = fmt::format("{:g} % noise: prediction error vs number of points ({:g} Hz)", 100 * o.sigma, o.frequency_hz);
  c.x_label = "measurement points (P1 sphere, D = 0.5 m)";
  c.y_label = "relative L2 error on the circle";
  c.log_y = true;
  const std::string e_svg = report::line_chart(
      {report::Series{"unbiased (complex circular) noise", n, r.error_unbiased},
       report::Series{"the reference setup's biased model", n, r.error_biased}},
      c);
  report::ChartOptions g;
  g.title = "Mean amplitude of the prediction relative to the truth";
  g.x_label = c.x_label;
  g.y_label = "Re <p, q> / |q|^2";
  g.y_from_zero = false;
  const std::string g_svg = report::line_chart(
      {report::Series{"unbiased noise", n, r.gain_unbiased},
       report::Series{"biased model", n, r.gain_biased},
       report::Series{fmt::format("exp(-σφ²/2) = {:.4f}", r.expected_biased_gain), n,
                      std::vector<double>(n.size(), r.expected_biased_gain), "#888", false, true}},
      g);
  report::HtmlReport frag("");
  frag.paragraph(fmt::format(
      "Off-centre monopole + point dipole, spherical-wave expansion by least squares, {} noise draws per mesh. With unbiased noise "
      "the error falls from {:.3g} ({} points) to {:.3g} ({} points) and the predicted amplitude stays unbiased "
      "({:.4f}); the reference setup's model P(1+e_a)e^(i e_φ), σφ = 2π σ, shrinks every amplitude by exp(-σφ²/2) = {:.4f} on average "
      "(measured {:.4f} at {} points), a bias that no number of points removes.",
      o.trials, r.error_unbiased.front(), r.points.front(), r.error_unbiased.back(), r.points.back(),
      r.gain_unbiased.back(), r.expected_biased_gain, r.gain_biased.back(), r.points.back()));
  frag.figure(e_svg, "Error of the prediction on the r = 0.5 m circle against the number of measurement points.");
  frag.figure(g_svg, "Amplitude gain of the prediction: the biased model's shrinkage is independent of the number of points.");
  r.html = frag.body();
  return r;
}

}  // namespace metrobot::jobs
