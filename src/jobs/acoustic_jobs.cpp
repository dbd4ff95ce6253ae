#include "metrobot/jobs/acoustic_jobs.hpp"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <map>
#include <memory>
#include <optional>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/acoustics/bem.hpp"
#include "metrobot/acoustics/field_reconstructor.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/microphone.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/common.hpp"

namespace metrobot::jobs {

using namespace metrobot::acoustics;

nlohmann::json run_acoustic_mesh_sphere(const AcousticMeshSphereJob& job) {
  if (job.output.empty()) throw InputError("", 0, "--output", "an output mesh path is required");
  GeodesicSphereOptions o;
  o.diameter_m = job.diameter_m;
  o.target_edge_m = job.resolution_m;
  o.center_m = parse_point(job.center, "--center");
  const ElementKind kind = parse_element_kind(job.elements);
  (void)format_mesh_for_path(TriMesh{}, job.output);  // InputError on an unknown extension, before any work
  int nu = 0;
  const TriMesh mesh = geodesic_sphere(o, &nu);
  check_mesh(mesh, "geodesic sphere");
  const auto pts = measurement_points(mesh, kind);
  std::vector<Vec3> xyz;
  for (const auto& p : pts) xyz.push_back(p.position_m);
  const EdgeStats e = edge_statistics(mesh);
  const std::string points_path = job.output + ".points.csv";
  // Everything computed: write.
  write_file_atomic(job.output, format_mesh_for_path(mesh, job.output, kind));
  write_file_atomic(points_path, format_targets_csv(xyz));
  nlohmann::json j;
  j["mesh"] = job.output;
  j["points_file"] = points_path;
  j["elements"] = to_string(kind);
  j["diameter_m"] = o.diameter_m;
  j["center_m"] = {o.center_m.x(), o.center_m.y(), o.center_m.z()};
  j["frequency"] = nu;
  j["vertices"] = mesh.vertices_m.size();
  j["triangles"] = mesh.triangles.size();
  j["points"] = pts.size();
  j["edge_mean_m"] = e.mean_m;
  j["edge_min_m"] = e.min_m;
  j["edge_max_m"] = e.max_m;
  j["frame"] = "robot base frame, metres";
  return j;
}

nlohmann::json run_acoustic_simulate(const AcousticSimulateJob& job) {
  if (job.output.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  if (job.mesh.empty() && job.points.empty())
    throw InputError("", 0, "--mesh", "a mesh file (or --points CSV x,y,z) is required");
  if (!job.mesh.empty() && !job.points.empty())
    throw InputError("", 0, "--points", "give either --mesh or --points, not both", job.points);
  Medium medium{job.sound_speed_m_s, job.density_kg_m3};
  medium.validate();
  MicrophoneOptions mic;
  mic.sigma_position_m = job.sigma_position_m;
  mic.sigma_measure = job.sigma_measure;
  mic.biased = job.biased_noise;
  mic.biased_phase_sigma_rad = job.biased_phase_sigma_rad;
  mic.validate();
  std::optional<ElementKind> given;
  if (!job.elements.empty()) given = parse_element_kind(job.elements);
  if (job.source.empty()) throw InputError("", 0, "--source", "a source spec is required");
  const auto sources = parse_source_spec(job.source);
  const auto freqs = parse_frequency_list(job.frequencies);
  ElementKind kind = given.value_or(ElementKind::P0);
  std::string elements_rule = given ? "given (--elements)" : "default (P0)";
  std::vector<Vec3> commanded;
  if (!job.points.empty()) {
    commanded = read_targets_csv(job.points);
    if (commanded.empty()) throw InputError(job.points, 0, "--points", "no points");
    elements_rule = "points file (no mesh)";
  } else {
    std::optional<ElementKind> declared;
    const TriMesh mesh = read_mesh(job.mesh, &declared);
    if (!given && declared) {
      kind = *declared;
      elements_rule = "from the mesh file";
    } else if (given && declared && *given != *declared) {
      spdlog::warn("--elements {} overrides the {} the mesh file {} was made for", to_string(*given),
                   to_string(*declared), job.mesh);
    }
    for (const auto& p : measurement_points(mesh, kind)) commanded.push_back(p.position_m);
  }

  Rng rng(job.seed);
  const auto actual = perturb_positions(commanded, mic.sigma_position_m, rng);
  for (size_t i = 0; i < actual.size(); ++i)
    for (size_t s = 0; s < sources.size(); ++s)
      if (!(clearance(sources[s], actual[i]) > 1e-9))
        throw InputError("", 0, "--source",
                         fmt::format("measurement point {} ({:.4f}, {:.4f}, {:.4f}) m lies on or inside source {}", i + 1,
                                     actual[i].x(), actual[i].y(), actual[i].z(), s + 1),
                         job.source);
  std::vector<PressureSample> samples;
  samples.reserve(commanded.size() * freqs.size());
  for (size_t i = 0; i < commanded.size(); ++i)
    for (double f : freqs) {
      const cd p = pressure(sources, actual[i], f, medium);
      samples.push_back({commanded[i], f, add_measurement_noise(p, mic, rng)});
    }

  nlohmann::json j;
  j["convention"] = kConvention;
  j["units"] = {{"position", "m"}, {"frequency", "Hz"}, {"pressure", "Pa"}};
  j["frame"] = "robot base frame";
  j["csv"] = job.output;
  if (!job.mesh.empty()) {
    j["mesh"] = job.mesh;
    j["elements"] = to_string(kind);
    j["elements_rule"] = elements_rule;
  } else {
    j["points_file"] = job.points;
  }
  j["source"] = job.source;
  j["source_canonical"] = format_source_spec(sources);
  j["frequencies_hz"] = freqs;
  j["points"] = commanded.size();
  j["rows"] = samples.size();
  j["row_order"] = job.points.empty()
                       ? "point-major: every frequency of a point (visiting order), then the next point"
                       : "point-major: every frequency of a point (points file order), then the next point";
  j["seed"] = job.seed;
  j["sound_speed_m_s"] = medium.sound_speed_m_s;
  j["density_kg_m3"] = medium.density_kg_m3;
  j["noise"] = {{"sigma_position_m", mic.sigma_position_m},
                {"sigma_measure_relative", mic.sigma_measure},
                {"model", mic.biased ? "biased: P (1 + e_a) exp(i e_phi), e_a ~ N(0, s^2), e_phi ~ N(0, s_phi^2)"
                                     : "unbiased: P + s |P| (n1 + i n2)/sqrt(2) (complex circular Gaussian)"},
                {"phase_sigma_rad", mic.biased ? mic.phase_sigma() : 0.0},
                {"mean_factor", mic.mean_factor()},
                {"positions_in_csv", "commanded (noise-free); pressure taken at the perturbed position"}};
  j["version"] = version_string();
  write_file_atomic(job.output, format_measurements_csv(samples));
  write_file_atomic(sidecar_path(job.output), j.dump(2) + "\n");
  return j;
}

namespace {

/// Prediction rows target-major (all frequencies of a target, then the next).
std::vector<PressureSample> prediction_rows(const std::vector<Vec3>& targets,
                                            const std::map<double, std::vector<size_t>>& by_freq,
                                            const std::vector<std::vector<cd>>& predicted) {
  std::vector<PressureSample> out;
  out.reserve(targets.size() * by_freq.size());
  for (size_t t = 0; t < targets.size(); ++t) {
    size_t k = 0;
    for (const auto& fq : by_freq) out.push_back({targets[t], fq.first, predicted[t][k++]});
  }
  return out;
}

/// Writes the prediction CSV and its sidecar (common fields added) atomically.
nlohmann::json finish_prediction(const AcousticPredictJob& job, const Medium& medium, const nlohmann::json& per,
                                 const std::vector<PressureSample>& out, nlohmann::json j) {
  j["sound_speed_m_s"] = medium.sound_speed_m_s;
  j["density_kg_m3"] = medium.density_kg_m3;
  j["frequencies"] = per;
  j["rows"] = out.size();
  j["row_order"] = "target-major: every frequency of a target, then the next target";
  j["version"] = version_string();
  write_file_atomic(job.output, format_measurements_csv(out));
  write_file_atomic(sidecar_path(job.output), j.dump(2) + "\n");
  return j;
}

/// Sidecar fields every prediction carries.
nlohmann::json prediction_sidecar(const AcousticPredictJob& job, ReconstructionMethod method) {
  nlohmann::json j;
  j["convention"] = kConvention;
  j["units"] = {{"position", "m"}, {"frequency", "Hz"}, {"pressure", "Pa"}};
  j["frame"] = "robot base frame";
  j["csv"] = job.output;
  j["measurements"] = job.measurements;
  j["targets"] = job.targets;
  j["method"] = to_string(method);
  return j;
}


/// Per-target validity and the reliability verdict of a prediction: the
/// `targets_valid` list (one flag per target, in file order), the invalid
/// targets with their file line, a warning naming them, and `reliable` /
/// `reliability_issues`.
void mark_validity(nlohmann::json& j, const std::vector<Vec3>& targets, const std::vector<int>& target_lines,
                   const std::string& targets_file, const std::vector<char>& valid, const std::string& region,
                   std::vector<std::string> issues) {
  std::vector<bool> flags(valid.begin(), valid.end());
  j["targets_valid"] = flags;
  nlohmann::json bad = nlohmann::json::array();
  std::string names;
  size_t count = 0;
  for (size_t t = 0; t < targets.size(); ++t) {
    if (valid[t]) continue;
    const int line = t < target_lines.size() ? target_lines[t] : 0;
    bad.push_back({{"index", t}, {"line", line}, {"x_m", {targets[t].x(), targets[t].y(), targets[t].z()}}});
    if (++count <= 5) names += fmt::format("{}{}:{} ({:.4f}, {:.4f}, {:.4f}) m", names.empty() ? "" : ", ", targets_file,
                                           line, targets[t].x(), targets[t].y(), targets[t].z());
  }
  j["invalid_targets"] = bad;
  if (count > 0) {
    if (count > 5) names += fmt::format(" and {} more", count - 5);
    const std::string msg =
        fmt::format("{} of {} targets lie where the method is not valid ({}): {}; their predictions are not the field",
                    count, targets.size(), region, names);
    spdlog::warn("{}", msg);
    issues.insert(issues.begin(), msg);
  }
  for (size_t i = count > 0 ? 1 : 0; i < issues.size(); ++i) spdlog::warn("{}", issues[i]);
  j["reliable"] = issues.empty();
  j["reliability_issues"] = issues;
}

/// The acoustics library names the fields of its option structs; the CLI's flags for them.
[[noreturn]] void rethrow_with_flag(const InputError& e) {
  static const std::map<std::string, std::string> flags = {
      {"method", "--method"},           {"mesh_path", "--mesh"},
      {"match_tolerance_m", "--match-tolerance"}, {"geometry", "--geometry"},
      {"elements", "--elements"},       {"eta", "--eta"},
      {"tikhonov_lambda", "--tikhonov"}, {"quadrature_tolerance", "--quadrature-tolerance"},
      {"gmres_tolerance", "--gmres-tolerance"}, {"lu_max_unknowns", "--lu-max-unknowns"},
      {"threads", "--threads"}};
  const auto it = flags.find(e.field());
  if (it == flags.end()) throw e;
  throw InputError(e.file(), e.line(), it->second, e.message(), e.value());
}

/// The reconstructor the job asks for (options validated, the BEM's mesh read).
std::unique_ptr<FieldReconstructor> predict_reconstructor(const AcousticPredictJob& job, ReconstructionOptions opt) {
  FieldReconstructorOptions fo;
  fo.reconstruction = opt;
  fo.estimate_center = job.center.empty();
  try {
    if (needs_complete_surface(opt.method)) {
      BemReconstructionOptions& b = fo.bem;
      b.mesh_path = job.mesh;
      if (!job.elements.empty()) b.elements = parse_element_kind(job.elements);
      b.geometry = bem_geometry_from_string(job.geometry, "--geometry");
      b.match_tolerance_m = job.match_tolerance_m;
      b.solve.eta = job.eta;
      b.solve.tikhonov_lambda = job.tikhonov;
      b.solve.quadrature_tolerance = job.quadrature_tolerance;
      b.solve.gmres_tolerance = job.gmres_tolerance;
      b.solve.lu_max_unknowns = job.lu_max_unknowns;
      b.solve.threads = job.threads;
    }
    return make_field_reconstructor(fo);
  } catch (const InputError& e) {
    rethrow_with_flag(e);
  }
}

}  // namespace

nlohmann::json run_acoustic_predict(const AcousticPredictJob& job) {
  ReconstructionOptions opt;
  opt.method = reconstruction_method_from_string(job.method, "--method");
  opt.order = job.order;
  opt.source_radius_m = job.source_radius_m;
  opt.retraction = job.retraction;
  opt.regularisation = parse_regularisation(job.regularisation);
  opt.medium = Medium{job.sound_speed_m_s, job.density_kg_m3};
  if (!job.center.empty()) opt.center_m = parse_point(job.center, "--center");
  opt.validate();
  if (job.output.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  if (job.measurements.empty()) throw InputError("", 0, "--measurements", "a measurement CSV is required");
  if (job.targets.empty()) throw InputError("", 0, "--targets", "a target CSV is required");
  const std::unique_ptr<FieldReconstructor> rec = predict_reconstructor(job, opt);
  const std::string meas_text = read_text_file(job.measurements);
  const auto rows = parse_measurements_csv(meas_text, job.measurements);
  const CsvTable meas_table = parse_csv(meas_text, job.measurements);
  const std::string target_text = read_text_file(job.targets);
  const auto targets = parse_targets_csv(target_text, job.targets);
  const CsvTable target_table = parse_csv(target_text, job.targets);
  if (rows.empty()) throw InputError(job.measurements, 0, "", "no measurement rows");
  if (targets.empty()) throw InputError(job.targets, 0, "", "no target rows");

  std::vector<Vec3> pos;
  std::vector<double> freqs;
  for (const auto& r : rows) {
    pos.push_back(r.x_m);
    freqs.push_back(r.frequency_hz);
  }
  for (const auto& note : rec->prepare(pos, freqs, MeasurementOrigin{job.measurements, meas_table.line_of_row}))
    spdlog::warn("{}", note);
  rec->check_targets(targets, job.targets);
  std::map<double, std::vector<size_t>> by_freq;
  for (size_t i = 0; i < rows.size(); ++i) by_freq[rows[i].frequency_hz].push_back(i);

  std::vector<std::vector<cd>> predicted(targets.size());
  nlohmann::json per = nlohmann::json::array();
  std::vector<char> valid(targets.size(), 1);
  std::vector<std::string> issues;
  for (const auto& [f, idx] : by_freq) {
    std::vector<Vec3> x;
    std::vector<cd> p;
    for (size_t i : idx) {
      x.push_back(rows[i].x_m);
      p.push_back(rows[i].pressure_pa);
    }
    const FitReport& fit = rec->fit(x, p, f);
    for (const auto& s : fit.reliability_issues) issues.push_back(s);
    const auto q = rec->predict(targets);
    for (size_t t = 0; t < targets.size(); ++t) predicted[t].push_back(q[t]);
    const std::vector<char> v = rec->valid_targets(targets);
    for (size_t t = 0; t < targets.size(); ++t)
      if (!v[t]) valid[t] = 0;
    per.push_back(rec->fit_json(targets));
  }
  const std::vector<PressureSample> out = prediction_rows(targets, by_freq, predicted);
  nlohmann::json j = prediction_sidecar(job, opt.method);
  j.update(rec->setup_json());
  mark_validity(j, targets, target_table.line_of_row, job.targets, valid, rec->validity_region(), issues);
  return finish_prediction(job, opt.medium, per, out, std::move(j));
}

nlohmann::json run_acoustic_evaluate(const AcousticEvaluateJob& job) {
  if (job.predicted.empty()) throw InputError("", 0, "--predicted", "a predicted CSV is required");
  if (job.reference.empty()) throw InputError("", 0, "--reference", "a reference CSV is required");
  if (!(job.tolerance_m > 0 && std::isfinite(job.tolerance_m)))
    throw InputError("", 0, "--tolerance", "must be positive", fmt::format("{}", job.tolerance_m));
  const std::string ref_text = read_text_file(job.reference);
  const auto pred = read_measurements_csv(job.predicted);
  const auto ref = parse_measurements_csv(ref_text, job.reference);
  const CsvTable ref_table = parse_csv(ref_text, job.reference);  // line numbers of the rows
  // Predicted rows sorted by (frequency, x) for range look-ups.
  std::vector<size_t> order(pred.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return pred[a].frequency_hz != pred[b].frequency_hz ? pred[a].frequency_hz < pred[b].frequency_hz
                                                        : pred[a].x_m.x() < pred[b].x_m.x();
  });
  struct Acc {
    double num = 0, den = 0, max_err = 0, max_ref = 0;
    size_t n = 0;
  };
  std::map<double, Acc> acc;
  for (size_t r = 0; r < ref.size(); ++r) {
    const auto& q = ref[r];
    const double ftol = 1e-9 * q.frequency_hz;
    auto lo = std::lower_bound(order.begin(), order.end(), 0, [&](size_t a, int) {
      return pred[a].frequency_hz < q.frequency_hz - ftol ||
             (std::abs(pred[a].frequency_hz - q.frequency_hz) <= ftol && pred[a].x_m.x() < q.x_m.x() - job.tolerance_m);
    });
    const PressureSample* hit = nullptr;
    for (auto it = lo; it != order.end(); ++it) {
      const auto& p = pred[*it];
      if (p.frequency_hz > q.frequency_hz + ftol) break;
      if (std::abs(p.frequency_hz - q.frequency_hz) <= ftol && p.x_m.x() > q.x_m.x() + job.tolerance_m) break;
      if (std::abs(p.frequency_hz - q.frequency_hz) <= ftol && (p.x_m - q.x_m).norm() <= job.tolerance_m) {
        hit = &p;
        break;
      }
    }
    if (!hit)
      throw InputError(job.reference, ref_table.line_of_row[r], "x,y,z,frequency",
                       fmt::format("no row of {} at ({}, {}, {}) m, {} Hz within {} m", job.predicted, q.x_m.x(),
                                   q.x_m.y(), q.x_m.z(), q.frequency_hz, job.tolerance_m));
    Acc& a = acc[q.frequency_hz];
    const double e = std::abs(hit->pressure_pa - q.pressure_pa);
    a.num += e * e;
    a.den += std::norm(q.pressure_pa);
    a.max_err = std::max(a.max_err, e);
    a.max_ref = std::max(a.max_ref, std::abs(q.pressure_pa));
    ++a.n;
  }
  if (acc.empty()) throw InputError(job.reference, 0, "", "no reference rows");
  nlohmann::json per = nlohmann::json::array();
  double num = 0, den = 0;
  for (const auto& [f, a] : acc) {
    num += a.num;
    den += a.den;
    per.push_back({{"frequency_hz", f},
                   {"points", a.n},
                   {"relative_l2_error", a.den > 0 ? std::sqrt(a.num / a.den) : std::sqrt(a.num)},
                   {"max_error_pa", a.max_err},
                   {"max_error_relative", a.max_ref > 0 ? a.max_err / a.max_ref : a.max_err}});
  }
  nlohmann::json j;
  j["predicted"] = job.predicted;
  j["reference"] = job.reference;
  j["tolerance_m"] = job.tolerance_m;
  j["frequencies"] = per;
  j["relative_l2_error"] = den > 0 ? std::sqrt(num / den) : std::sqrt(num);
  j["definition"] = "relative L2 = sqrt(sum |p - q|^2 / sum |q|^2); max_error_relative = max |p - q| / max |q|";
  if (!job.output.empty()) write_file_atomic(job.output, j.dump(2) + "\n");
  return j;
}

}  // namespace metrobot::jobs
