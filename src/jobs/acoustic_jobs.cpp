#include "metrobot/jobs/acoustic_jobs.hpp"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <map>
#include <optional>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/acoustics/bem.hpp"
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

/// `acoustic predict --method bem-cl|bem-sl`.
nlohmann::json run_bem_predict(const AcousticPredictJob& job, const ReconstructionOptions& opt) {
  if (job.mesh.empty())
    throw InputError("", 0, "--mesh", std::string("method ") + to_string(opt.method) +
                                          " needs the measurement mesh (the BEM surface)");
  if (!(std::isfinite(job.match_tolerance_m) && job.match_tolerance_m > 0))
    throw InputError("", 0, "--match-tolerance", "must be positive (m)", fmt::format("{}", job.match_tolerance_m));
  BemProblemOptions po;
  if (!job.elements.empty()) po.elements = parse_element_kind(job.elements);
  po.geometry = parse_bem_geometry(job.geometry);
  BemSolveOptions so;
  so.formulation = opt.method == ReconstructionMethod::BemSingle ? BemFormulation::Single : BemFormulation::Combined;
  so.eta = job.eta;
  so.tikhonov_lambda = job.tikhonov;
  so.quadrature_tolerance = job.quadrature_tolerance;
  so.gmres_tolerance = job.gmres_tolerance;
  so.lu_max_unknowns = job.lu_max_unknowns;
  so.threads = job.threads;
  so.medium = opt.medium;
  if (job.eta == 0) throw InputError("", 0, "--eta", "must not be 0 (the combined layer needs eta != 0)", "0");
  if (!(job.eta < 0 || job.eta > 0)) throw InputError("", 0, "--eta", "must be finite", fmt::format("{}", job.eta));
  if (so.eta < 0) so.eta = -1;
  so.validate();

  std::optional<ElementKind> declared;
  const TriMesh mesh = read_mesh(job.mesh, &declared);
  if (job.elements.empty() && declared) po.elements = *declared;  // what the mesh was made for
  BemProblem problem = bem_problem(mesh, po, job.mesh);
  const std::string meas_text = read_text_file(job.measurements);
  const auto rows = parse_measurements_csv(meas_text, job.measurements);
  const CsvTable meas_table = parse_csv(meas_text, job.measurements);
  const std::string target_text = read_text_file(job.targets);
  const auto targets = parse_targets_csv(target_text, job.targets);
  const CsvTable target_table = parse_csv(target_text, job.targets);
  if (rows.empty()) throw InputError(job.measurements, 0, "", "no measurement rows");
  if (targets.empty()) throw InputError(job.targets, 0, "", "no target rows");

  // Measurement rows -> collocation points.
  std::vector<Vec3> pos;
  for (const auto& r : rows) pos.push_back(r.x_m);
  auto match = match_collocation_points(problem, pos, job.match_tolerance_m);
  const auto all_matched = [](const std::vector<int>& m) {
    return std::all_of(m.begin(), m.end(), [](int c) { return c >= 0; });
  };
  std::string geometry_rule = po.geometry == BemGeometry::Auto ? "auto" : "given (--geometry)";
  if (po.geometry == BemGeometry::Auto && problem.elements == ElementKind::P0 && !all_matched(match)) {
    // A mesh tool (or FreeFEM) puts P0 data at the centroids of the flat
    // triangles, not on the exact / curved surface: collocate there.
    BemProblemOptions flat = po;
    flat.geometry = BemGeometry::Flat;
    BemProblem pf = bem_problem(mesh, flat, job.mesh);
    auto mf = match_collocation_points(pf, pos, job.match_tolerance_m);
    if (all_matched(mf)) {
      spdlog::warn("--geometry auto: the measurements lie at the centroids of the flat triangles of {}, not on the {} "
                   "surface: using the flat geometry (--geometry flat says so explicitly)",
                   job.mesh, to_string(problem.geometry));
      geometry_rule = fmt::format("auto: measurements at flat centroids (the {} surface's do not match)",
                                  to_string(problem.geometry));
      problem = std::move(pf);
      match = std::move(mf);
    }
  }
  const int n = problem.unknowns();
  const std::string where = problem.elements == ElementKind::P0
                                ? fmt::format("element centroids on the {} surface", to_string(problem.geometry))
                                : std::string("mesh vertices");
  for (size_t i = 0; i < rows.size(); ++i)
    if (match[i] < 0)
      throw InputError(job.measurements, meas_table.line_of_row[i], "x,y,z",
                       fmt::format("measurement point ({}, {}, {}) m is off the mesh {}: no {} collocation point ({}) "
                                   "within --match-tolerance {} m (--geometry flat|sphere|curved chooses the surface "
                                   "whose centroids are the collocation points, --elements P0|P1 centroids or "
                                   "vertices)",
                                   rows[i].x_m.x(), rows[i].x_m.y(), rows[i].x_m.z(), job.mesh,
                                   to_string(problem.elements), where, job.match_tolerance_m));
  std::map<double, std::vector<size_t>> by_freq;
  for (size_t i = 0; i < rows.size(); ++i) by_freq[rows[i].frequency_hz].push_back(i);
  std::vector<std::vector<cd>> data;
  for (const auto& [f, idx] : by_freq) {
    std::vector<cd> p(n, cd(0));
    std::vector<int> line(n, 0);
    for (size_t i : idx) {
      const int c = match[i];
      if (line[c] != 0)
        throw InputError(job.measurements, meas_table.line_of_row[i], "x,y,z",
                         fmt::format("second measurement of collocation point {} at {} Hz (the first is on line {})",
                                     c + 1, f, line[c]));
      line[c] = meas_table.line_of_row[i];
      p[c] = rows[i].pressure_pa;
    }
    for (int c = 0; c < n; ++c)
      if (line[c] == 0) {
        const Vec3& x = problem.collocation_m[c];
        throw InputError(job.measurements, meas_table.line_of_row[idx.front()], "x,y,z",
                         fmt::format("no measurement at {} Hz (rows from this line on) for collocation point {} at "
                                     "({:.6f}, {:.6f}, {:.6f}) m of {} ({} {}): every point needs one row per "
                                     "frequency",
                                     f, c + 1, x.x(), x.y(), x.z(), job.mesh, to_string(problem.elements), where));
      }
    data.push_back(std::move(p));
  }
  // The representation is the exterior field: targets inside (or on) the
  // closed surface get the interior field of the layer potentials, not the field.
  std::vector<char> valid(targets.size(), 1);
  for (size_t t = 0; t < targets.size(); ++t)
    valid[t] = problem.geometry == BemGeometry::Sphere
                   ? (targets[t] - problem.sphere_center_m).norm() > problem.sphere_radius_m * (1 + 1e-9)
                   : !inside_closed_mesh(mesh, targets[t]);
  std::vector<std::vector<cd>> predicted(targets.size());
  nlohmann::json per = nlohmann::json::array();
  size_t fi = 0;
  for (const auto& [f, idx] : by_freq) {
    const BemSolution sol = bem_solve(problem, data[fi++], f, so);
    const auto t0 = std::chrono::steady_clock::now();
    const auto q = bem_predict(problem, sol, targets, so);
    const double predict_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (size_t t = 0; t < targets.size(); ++t) predicted[t].push_back(q[t]);
    nlohmann::json e;
    e["frequency_hz"] = f;
    e["method"] = to_string(opt.method);
    e["measurements"] = idx.size();
    e["unknowns"] = n;
    e["wavenumber_rad_m"] = sol.wavenumber;
    if (so.formulation == BemFormulation::Combined) e["eta_1_m"] = sol.eta;
    e["solver"] = sol.solver;
    e["iterations"] = sol.iterations;
    e["converged"] = sol.converged;
    e["residual_relative"] = sol.residual_rel;
    e["condition_number"] = std::isfinite(sol.condition_estimate) ? nlohmann::json(sol.condition_estimate)
                                                                   : nlohmann::json(nullptr);
    e["assembly_s"] = sol.assembly_s;
    e["solve_s"] = sol.solve_s;
    e["predict_s"] = predict_s;
    e["kernel_evaluations"] = sol.kernel_evaluations;
    e["matrix_bytes"] = sol.matrix_bytes;
    if (problem.geometry == BemGeometry::Sphere) e["ka"] = sol.wavenumber * problem.sphere_radius_m;
    per.push_back(e);
  }
  const std::vector<PressureSample> out = prediction_rows(targets, by_freq, predicted);
  nlohmann::json j = prediction_sidecar(job, opt.method);
  j["representation"] = so.formulation == BemFormulation::Single
                            ? "u = S sigma, collocation S sigma = p (first kind)"
                            : "u = D sigma + i eta S sigma, collocation (1/2 I + K + i eta S) sigma = p (Brakhage-Werner)";
  j["mesh"] = job.mesh;
  j["elements"] = to_string(problem.elements);
  j["geometry"] = to_string(problem.geometry);
  j["geometry_rule"] = geometry_rule;
  if (problem.geometry == BemGeometry::Sphere) {
    j["sphere_center_m"] = {problem.sphere_center_m.x(), problem.sphere_center_m.y(), problem.sphere_center_m.z()};
    j["sphere_radius_m"] = problem.sphere_radius_m;
  }
  j["unknowns"] = n;
  j["match_tolerance_m"] = job.match_tolerance_m;
  j["quadrature_tolerance"] = so.quadrature_tolerance;
  j["gmres_tolerance"] = so.gmres_tolerance;
  j["lu_max_unknowns"] = so.lu_max_unknowns;
  j["tikhonov_lambda"] = so.tikhonov_lambda;
  j["threads"] = so.threads;
  std::vector<std::string> issues;
  for (const auto& e : per)
    if (!e["converged"].get<bool>())
      issues.push_back(fmt::format("{:g} Hz: the solver did not converge (residual {:.3e})",
                                   e["frequency_hz"].get<double>(), e["residual_relative"].get<double>()));
  mark_validity(j, targets, target_table.line_of_row, job.targets, valid,
                problem.geometry == BemGeometry::Sphere
                    ? fmt::format("the BEM predicts the exterior field only, outside the measurement sphere of radius "
                                  "{:.4f} m",
                                  problem.sphere_radius_m)
                    : "the BEM predicts the exterior field only, outside the mesh " + job.mesh,
                issues);
  return finish_prediction(job, opt.medium, per, out, std::move(j));
}

}  // namespace

nlohmann::json run_acoustic_predict(const AcousticPredictJob& job) {
  ReconstructionOptions opt;
  opt.method = parse_method(job.method);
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
  if (opt.method == ReconstructionMethod::BemCombined || opt.method == ReconstructionMethod::BemSingle)
    return run_bem_predict(job, opt);
  const auto rows = read_measurements_csv(job.measurements);
  const std::string target_text = read_text_file(job.targets);
  const auto targets = parse_targets_csv(target_text, job.targets);
  const CsvTable target_table = parse_csv(target_text, job.targets);
  if (rows.empty()) throw InputError(job.measurements, 0, "", "no measurement rows");
  if (targets.empty()) throw InputError(job.targets, 0, "", "no target rows");

  std::map<double, std::vector<size_t>> by_freq;
  for (size_t i = 0; i < rows.size(); ++i) by_freq[rows[i].frequency_hz].push_back(i);

  std::string center_rule = "given";
  if (job.center.empty()) {
    std::vector<Vec3> pts;
    for (const auto& r : rows) pts.push_back(r.x_m);
    Vec3 c;
    double rad = 0;
    if (pts.size() >= 4 && fit_sphere(pts, c, rad, 1e-3)) {
      opt.center_m = c;
      center_rule = "centre of the sphere through the measurement points";
    } else {
      c = Vec3::Zero();
      for (const auto& p : pts) c += p;
      opt.center_m = c / static_cast<double>(pts.size());
      center_rule = "mean of the measurement points";
    }
  }
  for (const auto& t : targets)
    if (opt.method == ReconstructionMethod::Expansion && (t - opt.center_m).norm() < 1e-9)
      throw InputError(job.targets, 0, "x,y,z", "a target lies at the expansion centre (the outgoing expansion is singular there)");

  std::vector<std::vector<cd>> predicted(targets.size());
  nlohmann::json per = nlohmann::json::array();
  std::vector<char> valid(targets.size(), 1);
  std::vector<std::string> issues;
  double region_radius = 0;
  for (const auto& [f, idx] : by_freq) {
    std::vector<Vec3> x;
    std::vector<cd> p;
    for (size_t i : idx) {
      x.push_back(rows[i].x_m);
      p.push_back(rows[i].pressure_pa);
    }
    const FieldModel model = reconstruct(x, p, f, opt);
    const auto q = predict(model, targets);
    for (size_t t = 0; t < targets.size(); ++t) predicted[t].push_back(q[t]);
    nlohmann::json e;
    e["frequency_hz"] = f;
    e["measurements"] = idx.size();
    e["unknowns"] = model.coefficients.size();
    if (opt.method == ReconstructionMethod::Expansion) e["order"] = model.order;
    e["lambda"] = model.solve.lambda;
    e["gcv"] = std::isfinite(model.solve.gcv) ? nlohmann::json(model.solve.gcv) : nlohmann::json(nullptr);
    e["effective_dof"] = model.solve.dof;
    e["residual_relative"] = model.solve.residual_rel;
    e["condition_number"] = model.solve.condition;
    double rmax = 0;
    for (const auto& xi : x) rmax = std::max(rmax, (xi - opt.center_m).norm());
    e["ka_max"] = model.wavenumber * rmax;
    e["source_radius_m"] = model.source_radius_m;
    e["source_radius_rule"] = model.source_radius_estimated
                                  ? (opt.method == ReconstructionMethod::Expansion && opt.order >= 0
                                         ? "(order - 3) / k from the given --order"
                                         : "estimated: smallest order ceil(k r) + 3 within 5 % of the least-squares "
                                           "GCV minimum, r = (order - 3) / k")
                                  : "given (--source-radius)";
    if (!model.order_candidates.empty()) {
      e["order_candidates"] = model.order_candidates;
      e["order_gcv"] = model.order_gcv;
    }
    if (opt.method == ReconstructionMethod::EquivalentSources) {
      double rs_min = std::numeric_limits<double>::infinity(), rs_max = 0;
      for (const auto& y : model.sources_m) {
        rs_min = std::min(rs_min, (y - opt.center_m).norm());
        rs_max = std::max(rs_max, (y - opt.center_m).norm());
      }
      e["source_shell_radii_m"] = {rs_min, rs_max};
    }
    const double vr = validity_radius(model);
    region_radius = std::max(region_radius, vr);
    e["validity_radius_m"] = vr;
    const auto inval = invalid_targets(model, targets);
    for (size_t t : inval) valid[t] = 0;
    e["invalid_targets"] = inval.size();
    e["lambda_at_search_border"] = model.solve.at_upper_border;
    e["reliable"] = model.reliable;
    e["reliability_issues"] = model.reliability_issues;
    for (const auto& s : model.reliability_issues) issues.push_back(s);
    per.push_back(e);
  }
  const std::vector<PressureSample> out = prediction_rows(targets, by_freq, predicted);
  nlohmann::json j = prediction_sidecar(job, opt.method);
  mark_validity(j, targets, target_table.line_of_row, job.targets, valid,
                fmt::format("{} only outside {}, radius {:.4f} m about ({:.4f}, {:.4f}, {:.4f}); give --source-radius "
                            "if the region is known",
                            opt.method == ReconstructionMethod::Expansion ? "the expansion is valid"
                                                                          : "equivalent sources represent the field",
                            opt.method == ReconstructionMethod::Expansion ? "the source sphere"
                                                                          : "their surface",
                            region_radius, opt.center_m.x(), opt.center_m.y(), opt.center_m.z()),
                issues);
  j["regularisation"] = to_string(opt.regularisation);
  j["lambda_definition"] = "Tikhonov on unit-norm columns, lambda relative to the largest singular value";
  j["center_m"] = {opt.center_m.x(), opt.center_m.y(), opt.center_m.z()};
  j["center_rule"] = center_rule;
  if (opt.method == ReconstructionMethod::EquivalentSources)
    j["retraction"] = opt.retraction > 0 ? nlohmann::json(opt.retraction) : nlohmann::json("auto: two shells at N/k and 0.8 N/k");
  j["order_option"] = opt.order;
  j["source_radius_option_m"] = opt.source_radius_m;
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
