// The acoustic commands' summaries: their JSON and their printed text.
#include "metrobot/pipelines/acoustic_summaries.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/exit_codes.hpp"

namespace metrobot::pipelines {

using json = nlohmann::json;
using namespace metrobot::acoustics;

namespace {
json xyz(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
json finite_or_null(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(std::isfinite(x) ? json(x) : json(nullptr));
  return a;
}
const json kUnits = {{"position", "m"}, {"frequency", "Hz"}, {"pressure", "Pa"}};
}  // namespace

json SphereMeshSummary::to_json() const {
  return {{"mesh", mesh},
          {"points_file", points_file},
          {"elements", elements},
          {"diameter_m", diameter_m},
          {"center_m", xyz(center_m)},
          {"frequency", frequency},
          {"vertices", vertices},
          {"triangles", triangles},
          {"points", points},
          {"edge_mean_m", edges.mean_m},
          {"edge_min_m", edges.min_m},
          {"edge_max_m", edges.max_m},
          {"frame", "robot base frame, metres"}};
}
std::string SphereMeshSummary::brief_report() const {
  return fmt::format(
      "geodesic sphere D = {:g} m, frequency {}: {} vertices, {} triangles, edge mean {:.4f} m (min "
      "{:.4f}, max {:.4f}); {} {} measurement points\nwrote {}, {}\n",
      diameter_m, frequency, vertices, triangles, edges.mean_m, edges.min_m, edges.max_m, points, elements, mesh,
      points_file);
}

json OffsetMeshSummary::to_json() const {
  return {{"mesh", mesh},
          {"points_file", points_file},
          {"object", object},
          {"distance_m", distance_m},
          {"elements", elements},
          {"vertices", vertices},
          {"triangles", triangles},
          {"points", points},
          {"edge_mean_m", edges.mean_m},
          {"edge_min_m", edges.min_m},
          {"edge_max_m", edges.max_m},
          {"min_angle_deg", min_angle_deg},
          {"max_level_error_m", max_level_error_m},
          {"center_m", xyz(center_m)}};
}
std::string OffsetMeshSummary::brief_report() const {
  return fmt::format(
      "offset mesh at {:g} m: {} vertices, {} triangles, edge mean {:.4f} m, smallest angle {:.1f} deg, "
      "level-set error {:.2g} m; {} {} points\nwrote {}, {}\n",
      distance_m, vertices, triangles, edges.mean_m, min_angle_deg, max_level_error_m, points, elements, mesh,
      points_file);
}

json AcousticSimulateSummary::to_json() const {
  json j;
  j["convention"] = kConvention;
  j["units"] = kUnits;
  j["frame"] = "robot base frame";
  j["csv"] = csv;
  if (!mesh.empty()) {
    j["mesh"] = mesh;
    j["elements"] = elements;
    j["elements_rule"] = elements_rule;
  } else {
    j["points_file"] = points_file;
  }
  j["source"] = source;
  j["source_canonical"] = source_canonical;
  j["frequencies_hz"] = frequencies_hz;
  j["points"] = points;
  j["rows"] = rows;
  j["row_order"] = mesh.empty() ? "point-major: every frequency of a point (points file order), then the next point"
                                : "point-major: every frequency of a point (visiting order), then the next point";
  j["seed"] = seed;
  j["sound_speed_m_s"] = medium.sound_speed_m_s;
  j["density_kg_m3"] = medium.density_kg_m3;
  const MicrophoneOptions& mic = microphone;
  j["noise"] = {{"sigma_position_m", mic.sigma_position_m},
                {"sigma_measure_relative", mic.sigma_measure},
                {"model", mic.biased ? "biased: P (1 + e_a) exp(i e_phi), e_a ~ N(0, s^2), e_phi ~ N(0, s_phi^2)"
                                     : "unbiased: P + s |P| (n1 + i n2)/sqrt(2) (complex circular Gaussian)"},
                {"phase_sigma_rad", mic.biased ? mic.phase_sigma() : 0.0},
                {"mean_factor", mic.mean_factor()},
                {"positions_in_csv", "commanded (noise-free); pressure taken at the perturbed position"}};
  j["version"] = version;
  return j;
}
std::string AcousticSimulateSummary::brief_report() const {
  return fmt::format(
      "simulated {} points x {} frequencies = {} rows ({}, seed {}, {} noise, mean factor {:.6f}); "
      "wrote {} and its .json\n",
      points, frequencies_hz.size(), rows, mesh.empty() ? std::string("points file") : elements, seed,
      microphone.biased ? "biased" : "unbiased", microphone.mean_factor(), csv);
}

json PredictSummary::to_json() const {
  json j;
  j["convention"] = kConvention;
  j["units"] = kUnits;
  j["frame"] = "robot base frame";
  j["csv"] = csv;
  j["measurements"] = measurements;
  j["targets"] = targets;
  j["method"] = method;
  j.update(setup);
  j["targets_valid"] = validity.targets_valid;
  json bad = json::array();
  for (const auto& b : validity.invalid_targets)
    bad.push_back({{"index", b.index}, {"line", b.line}, {"x_m", xyz(b.x_m)}});
  j["invalid_targets"] = bad;
  j["reliable"] = reliable();
  j["reliability_issues"] = validity.reliability_issues;
  j["sound_speed_m_s"] = medium.sound_speed_m_s;
  j["density_kg_m3"] = medium.density_kg_m3;
  j["frequencies"] = frequencies;
  j["rows"] = rows;
  j["row_order"] = "target-major: every frequency of a target, then the next target";
  j["version"] = version;
  return j;
}
std::string PredictSummary::brief_report() const {
  std::string s;
  for (const auto& e : frequencies) {
    const double cond = e["condition_number"].is_number() ? e["condition_number"].get<double>() : INFINITY;
    if (e.contains("solver"))
      s += fmt::format(
          "{:10.2f} Hz: {} unknowns, {}, {} iterations, residual {:.3e}, cond ~{:.3e}, assembly {:.2f} s, "
          "solve {:.2f} s\n",
          e["frequency_hz"].get<double>(), e["unknowns"].get<size_t>(), e["solver"].get<std::string>(),
          e["iterations"].get<int>(), e["residual_relative"].get<double>(), cond, e["assembly_s"].get<double>(),
          e["solve_s"].get<double>());
    else
      s += fmt::format(
          "{:10.2f} Hz: {} unknowns, source radius {:.3f} m ({}), lambda {:.3e}, dof {:.1f}, residual "
          "{:.3e}, cond {:.3e}\n",
          e["frequency_hz"].get<double>(), e["unknowns"].get<size_t>(), e["source_radius_m"].get<double>(),
          e["source_radius_rule"].get<std::string>().rfind("given", 0) == 0 ? "given" : "estimated",
          e["lambda"].get<double>(), e["effective_dof"].get<double>(), e["residual_relative"].get<double>(), cond);
  }
  return s + fmt::format("{}: wrote {} rows to {} and its .json\n", method, rows, csv);
}

json EvaluateSummary::to_json() const {
  json per = json::array();
  for (const auto& f : error.frequencies)
    per.push_back({{"frequency_hz", f.frequency_hz},
                   {"points", f.points},
                   {"relative_l2_error", f.relative_l2_error},
                   {"max_error_pa", f.max_error_pa},
                   {"max_error_relative", f.max_error_relative}});
  return {{"predicted", predicted},
          {"reference", reference},
          {"tolerance_m", tolerance_m},
          {"frequencies", per},
          {"relative_l2_error", error.relative_l2_error},
          {"definition", "relative L2 = sqrt(sum |p - q|^2 / sum |q|^2); max_error_relative = max |p - q| / max |q|"}};
}
std::string EvaluateSummary::brief_report() const {
  std::string s = fmt::format("{:>12} {:>8} {:>14} {:>14} {:>14}\n", "frequency_hz", "points", "rel_l2_error",
                              "max_error_pa", "max_err_rel");
  for (const auto& f : error.frequencies)
    s += fmt::format("{:12.3f} {:8} {:14.6e} {:14.6e} {:14.6e}\n", f.frequency_hz, f.points, f.relative_l2_error,
                     f.max_error_pa, f.max_error_relative);
  return s + fmt::format("all frequencies: relative L2 error {:.6e}\n", error.relative_l2_error);
}

json CollectSummary::to_json() const {
  json sk = json::array();
  for (const auto& [w, why] : skipped) sk.push_back({{"waypoint", w}, {"reason", why}});
  return {{"convention", kConvention}, {"journal", journal}, {"measured", measured},
          {"samples", samples},        {"skipped", sk},      {"failed", failed},
          {"pending", pending},        {"device", device},   {"campaign_id", campaign_id}};
}
std::string CollectSummary::brief_report() const {
  return fmt::format("collected {} samples from {} measured points ({} skipped, {} failed, {} pending) -> {}\n",
                     samples, measured, skipped.size(), failed, pending, output);
}

json TransferSummary::to_json() const {
  json j;
  j["convention"] = std::string(kConvention) +
                    "; P from X(f) = sum x[n] exp(-i 2 pi f n / fs), time origin at the start of the excitation";
  j["units"] = {{"position", "m"}, {"frequency", "Hz"}, {"pressure", "Pa (per unit drive amplitude)"}};
  j["frame"] = "robot base frame";
  j["csv"] = csv;
  j["recordings"] = recordings;
  j["manifest"] = manifest;
  j["config"] = config.empty() ? json(nullptr) : json(config);
  j["method"] = farina ? "farina" : "welch";
  j["sample_rate_hz"] = sample_rate_hz;
  j["frequencies_hz"] = frequencies_hz;
  j["calibration_pa_per_fs"] = settings.calibration;
  j["reference_calibration"] = settings.reference_calibration;
  j["latency_samples"] = settings.latency_samples;
  if (farina) {
    const auto& s = settings.sweep;
    j["sweep"] = {
        {"f1_hz", s.f1_hz},
        {"f2_hz", s.f2_hz},
        {"duration_requested_s", s.duration_s},
        {"duration_s", s.actual_duration_s()},
        {"rate_L_s", s.rate_s()},
        {"samples", s.samples()},
        {"fade_in_s", s.fade_in_s},
        {"fade_out_s", s.fade_out_s},
        {"amplitude_fs", s.amplitude},
        {"synchronized", s.synchronized},
        {"definition",
         "x(t) = A w(t) sin(2 pi f1 L (exp(t/L) - 1)), Farina 2000; synchronized: f1 L integer (Novak 2010)"}};
    const auto& o = settings.farina;
    j["farina"] = {{"ir_pre_s", o.ir_pre_s},
                   {"ir_length_s", o.ir_length_s},
                   {"ir_fade_out_s", o.ir_fade_out_s},
                   {"regularisation", o.regularisation},
                   {"out_of_band", o.out_of_band},
                   {"band_margin_oct", o.band_margin_oct},
                   {"harmonics", o.harmonics},
                   {"reference", "with a reference channel H = H_mic / H_ref (both deconvolved), else H = H_mic"}};
    j["coherence_definition"] =
        "gamma^2 = |H|^2 / (|H|^2 + N^2), N^2 the power spectrum of a noise-only window of the deconvolution "
        "(third-octave "
        "average); with a reference, the product of both channels'; null if the recording has no room for the noise "
        "window";
  } else {
    const auto& o = settings.welch;
    j["welch"] = {{"segment", o.segment_length},  {"overlap", o.overlap},
                  {"window", "Hann (periodic)"},  {"align_delay", o.align_delay},
                  {"max_delay_s", o.max_delay_s}, {"estimator", "H1 = S_xy / S_xx against the reference channel"}};
    j["coherence_definition"] = "gamma^2 = |S_xy|^2 / (S_xx S_yy), Welch averages, linear interpolation between bins";
  }
  json pts = json::array();
  for (const auto& p : points) {
    const signal::RecordingPoint& r = p.row;
    json pj;
    pj["line"] = r.line;
    pj["x_m"] = {r.x, r.y, r.z};
    pj["file"] = r.file;
    pj["channel"] = r.channel;
    pj["calibration_pa_per_fs"] = p.calibration_pa_per_fs;
    if (!r.reference.empty()) {
      pj["reference"] = r.reference;
      pj["reference_channel"] = r.reference_channel;
    }
    if (farina) {
      if (!r.reference.empty()) pj["reference_peak_time_s"] = p.transfer.reference_peak_time_s;
      pj["peak_time_s"] = p.transfer.peak_time_s;
      json harm = json::array();
      for (const auto& hk : p.transfer.harmonics)
        harm.push_back({{"order", hk.order},
                        {"advance_s", hk.advance_s},
                        {"frequency_hz", hk.frequency_hz},
                        {"level_db_re_linear", hk.level_db_re_linear}});
      pj["harmonics"] = harm;
    } else {
      pj["delay_samples"] = p.transfer.delay_samples;
      pj["segments"] = p.transfer.segments;
    }
    pj["coherence"] = finite_or_null(p.transfer.coherence);
    pts.push_back(pj);
  }
  j["points"] = pts;
  j["rows"] = rows;
  j["row_order"] = "point-major: every frequency of a point (manifest order), then the next point";
  j["version"] = version;
  return j;
}
std::string TransferSummary::brief_report() const {
  double cmin = 1.0;
  bool any = false;
  for (const auto& p : points)
    for (double c : p.transfer.coherence)
      if (std::isfinite(c)) {
        cmin = std::min(cmin, c);
        any = true;
      }
  std::string s = fmt::format("{}: {} points x {} frequencies = {} rows at {:g} Hz", farina ? "farina" : "welch",
                              points.size(), frequencies_hz.size(), rows, sample_rate_hz);
  if (any) s += fmt::format(", lowest coherence {:.4f}", cmin);
  return s + fmt::format("; wrote {} and its .json\n", csv);
}

json AcousticCampaignSummary::to_json() const {
  if (!finished) return {{"exit_status", exit_status}, {"journal", journal}, {"status", status}};
  json per = json::array();
  for (const auto& f : frequencies)
    per.push_back({{"frequency_hz", f.frequency_hz},
                   {"points", f.points},
                   {"relative_l2_error", f.relative_l2_error},
                   {"lambda", f.lambda},
                   {"condition", f.condition},
                   {"residual_rel", f.residual_rel},
                   {"order", f.order}});
  return {{"config", config},
          {"journal", journal},
          {"points", points},
          {"measured", measured},
          {"skipped", skipped},
          {"failed", failed},
          {"campaign_time_s", campaign_time_s},
          {"method", method},
          {"regularisation", regularisation},
          {"source_radius_m", source_radius_m},
          {"center_m", xyz(center_m)},
          {"circle_radius_m", circle_radius_m},
          {"frequencies", per},
          {"device", device},
          {"reliable", reliable()},
          {"reliability_issues", reliability_issues},
          {"convention", kConvention}};
}
std::string AcousticCampaignSummary::brief_report() const {
  if (!finished)
    return exit_status == exit_code::kPaused
               ? fmt::format("paused: resume with `metrobot acoustic campaign {} --output {}`\n", config, output)
               : fmt::format("campaign stopped (exit {}); resume with `metrobot acoustic campaign {} --output {}`\n",
                             exit_status, config, output);
  std::string s = fmt::format("acoustic campaign: {} of {} points measured ({} unreachable, {} failed) in {:.1f} s\n",
                              measured, points, skipped, failed, campaign_time_s);
  for (const auto& f : frequencies)
    s += fmt::format("  {:8.1f} Hz: relative L2 error on the circle {:.3e} (lambda {:.2e})\n", f.frequency_hz,
                     f.relative_l2_error, f.lambda);
  s += fmt::format("report: {}/report.html\n", output);
  for (const auto& why : reliability_issues) s += fmt::format("NOT RELIABLE: {}\n", why);
  return s;
}

}  // namespace metrobot::pipelines
