// `acoustic mesh sphere | offset`, `simulate`, `predict`, `evaluate`: the user's files
// read, the libraries and stages called, the outputs written.
#include "metrobot/jobs/acoustic_jobs.hpp"

#include "metrobot/pipelines/characterize_model.hpp"

#include <cmath>
#include <optional>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "acoustic_flags.hpp"
#include "metrobot/acoustics/field_reconstructor.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/offset_mesh.hpp"
#include "metrobot/core/csv.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/mpi.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/pipelines/acoustic_predict.hpp"
#include "metrobot/planning/environment.hpp"

namespace metrobot::jobs {

using namespace metrobot::acoustics;
using namespace metrobot::pipelines;

namespace {

/// The measurement points of a mesh (visiting order) as CSV x,y,z.
std::string points_csv(const std::vector<MeasurementPoint>& pts) {
  std::vector<Vec3> xyz;
  for (const auto& p : pts) xyz.push_back(p.position_m);
  return format_targets_csv(xyz);
}

pipelines::SphereMeshSummary mesh_sphere(const AcousticMeshSphereJob& job) {
  if (job.output.empty()) throw InputError("", 0, "--output", "an output mesh path is required");
  GeodesicSphereOptions o;
  o.diameter_m = job.diameter_m;
  o.target_edge_m = job.resolution_m;
  o.center_m = parse_point(job.center, "--center");
  const ElementKind kind = parse_element_kind(job.elements);
  (void)format_mesh_for_path(TriMesh{}, job.output);  // InputError on an unknown extension, before any work
  pipelines::SphereMeshSummary s;
  const TriMesh mesh = geodesic_sphere(o, &s.frequency);
  check_mesh(mesh, "geodesic sphere");
  const auto pts = measurement_points(mesh, kind);
  s.mesh = job.output;
  s.points_file = job.output + ".points.csv";
  s.elements = to_string(kind);
  s.vertices = mesh.vertices_m.size();
  s.triangles = mesh.triangles.size();
  s.points = pts.size();
  s.edges = edge_statistics(mesh);
  s.diameter_m = o.diameter_m;
  s.center_m = o.center_m;
  write_file_atomic(job.output, format_mesh_for_path(mesh, job.output, kind));
  write_file_atomic(s.points_file, points_csv(pts));
  return s;
}

pipelines::OffsetMeshSummary mesh_offset(const AcousticMeshOffsetJob& job) {
  if (job.output.empty()) throw InputError("", 0, "--output", "an output mesh path is required");
  if (job.object.empty()) throw InputError("", 0, "--object", "an object mesh is required");
  OffsetMeshOptions o;
  o.distance_m = job.distance_m;
  o.target_edge_m = job.resolution_m;
  o.smoothing_iterations = job.smoothing_iterations;
  o.validate();
  const ElementKind kind = parse_element_kind(job.elements);
  (void)format_mesh_for_path(TriMesh{}, job.output);  // unknown extension: InputError before any work
  // Scanned objects are often open or self-touching: load with welded
  // vertices (plan::load_mesh) rather than the watertight-checking readers.
  const TriMesh object = plan::load_mesh(job.object, "--object");
  const OffsetMeshResult r = offset_mesh(object, o, job.object);
  const auto pts = measurement_points(r.mesh, kind);
  pipelines::OffsetMeshSummary s;
  s.mesh = job.output;
  s.points_file = job.output + ".points.csv";
  s.elements = to_string(kind);
  s.vertices = r.mesh.vertices_m.size();
  s.triangles = r.mesh.triangles.size();
  s.points = pts.size();
  s.edges = r.edges;
  s.object = job.object;
  s.distance_m = o.distance_m;
  s.min_angle_deg = r.min_angle_deg;
  s.max_level_error_m = r.max_level_error_m;
  s.center_m = r.center_m;
  write_file_atomic(job.output, format_mesh_for_path(r.mesh, job.output, kind));
  write_file_atomic(s.points_file, points_csv(pts));
  return s;
}

pipelines::AcousticSimulateSummary simulate(const AcousticSimulateJob& job) {
  if (job.output.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  if (job.mesh.empty() && job.points.empty())
    throw InputError("", 0, "--mesh", "a mesh file (or --points CSV x,y,z) is required");
  if (!job.mesh.empty() && !job.points.empty())
    throw InputError("", 0, "--points", "give either --mesh or --points, not both", job.points);
  pipelines::AcousticSimulateSummary s;
  s.medium = Medium{job.sound_speed_m_s, job.density_kg_m3};
  s.medium.validate();
  MicrophoneOptions& mic = s.microphone;
  mic.sigma_position_m = job.sigma_position_m;
  mic.sigma_measure = job.sigma_measure;
  mic.biased = job.biased_noise;
  mic.biased_phase_sigma_rad = job.biased_phase_sigma_rad;
  mic.validate();
  std::optional<ElementKind> given;
  if (!job.elements.empty()) given = parse_element_kind(job.elements);
  if (job.source.empty()) throw InputError("", 0, "--source", "a source spec is required");
  const auto sources = parse_source_spec(job.source);
  s.frequencies_hz = parse_frequency_list(job.frequencies);
  ElementKind kind = given.value_or(ElementKind::P0);
  s.elements_rule = given ? "given (--elements)" : "default (P0)";
  std::vector<Vec3> commanded;
  if (!job.points.empty()) {
    commanded = read_targets_csv(job.points);
    if (commanded.empty()) throw InputError(job.points, 0, "--points", "no points");
    s.points_file = job.points;
  } else {
    std::optional<ElementKind> declared;
    const TriMesh mesh = read_mesh(job.mesh, &declared);
    if (!given && declared) {
      kind = *declared;
      s.elements_rule = "from the mesh file";
    } else if (given && declared && *given != *declared) {
      spdlog::warn("--elements {} overrides the {} the mesh file {} was made for", to_string(*given),
                   to_string(*declared), job.mesh);
    }
    for (const auto& p : measurement_points(mesh, kind)) commanded.push_back(p.position_m);
    s.mesh = job.mesh;
    s.elements = to_string(kind);
  }
  const SimulatedMeasurements m = simulate_measurements(commanded, sources, s.frequencies_hz, mic, s.medium, job.seed);
  if (m.point_inside >= 0) {
    const Vec3& x = m.position_inside_m;
    throw InputError("", 0, "--source",
                     fmt::format("measurement point {} ({:.4f}, {:.4f}, {:.4f}) m lies on or inside source {}",
                                 m.point_inside + 1, x.x(), x.y(), x.z(), m.source_inside + 1),
                     job.source);
  }
  s.csv = job.output;
  s.source = job.source;
  s.source_canonical = format_source_spec(sources);
  s.points = commanded.size();
  s.rows = m.samples.size();
  s.seed = job.seed;
  s.version = version_string();
  write_file_atomic(job.output, format_measurements_csv(m.samples));
  write_file_atomic(sidecar_path(job.output), s.to_json().dump(2) + "\n");
  return s;
}

/// The reconstructor the job asks for (options validated, the BEM's mesh read).
std::unique_ptr<FieldReconstructor> predict_reconstructor(const AcousticPredictJob& job, ReconstructionOptions opt) {
  FieldReconstructorOptions fo;
  fo.reconstruction = opt;
  fo.estimate_center = job.center.empty();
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
}

/// `--model DIR`: the holography model `characterize` saved, at every frequency it holds.
pipelines::PredictSummary predict_from_model(const AcousticPredictJob& job) {
  if (!job.measurements.empty()) throw InputError("", 0, "--model", "give --model or --measurements, not both");
  if (job.output.empty() || job.targets.empty())
    throw InputError("", 0, job.output.empty() ? "--output" : "--targets", "is required");
  const auto targets = parse_targets_csv(read_text_file(job.targets), job.targets);
  const pipelines::HolographyModelFile m = pipelines::read_holography_model(job.model);
  std::vector<PressureSample> rows;
  try {
    rows = pipelines::predict_holography_model(m, targets);
  } catch (const InputError& e) {
    throw InputError(e.file().empty() ? job.targets : e.file(), e.line(), e.field(), e.message(), e.value());
  }
  pipelines::PredictSummary s;
  if (!mpi::is_root()) return s;  // under mpirun: the ranks shared the frequencies; rank 0 writes
  s.csv = job.output;
  s.measurements = job.model;
  s.targets = job.targets;
  s.method = "holography-model";
  s.setup = {{"model", job.model}, {"layer", to_string(m.options.layer)}, {"frequencies_hz", m.frequencies_hz}};
  s.validity.targets_valid.assign(targets.size(), true);  // every target is outside the object (checked)
  s.medium = m.options.medium;
  s.rows = rows.size();
  s.version = version_string();
  write_file_atomic(job.output, format_measurements_csv(rows));
  write_file_atomic(sidecar_path(job.output), s.to_json().dump(2) + "\n");
  return s;
}

pipelines::PredictSummary predict(const AcousticPredictJob& job) {
  if (!job.model.empty()) return predict_from_model(job);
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
    spdlog::warn("{}", acoustic_flags::words(note));
  rec->check_targets(targets, job.targets);
  const FieldPrediction fp = predict_field_shared(*rec, rows, targets);  // under mpirun: the ranks share frequencies
  pipelines::PredictSummary s;
  if (!mpi::is_root()) return s;  // rank 0 reports and writes
  const ValidityVerdict v =
      validity_verdict(targets, target_table.line_of_row, job.targets, fp.valid, fp.region, fp.issues);
  s.csv = job.output;
  s.measurements = job.measurements;
  s.targets = job.targets;
  s.method = to_string(opt.method);
  s.setup = rec->setup_json();
  s.frequencies = fp.fit_records;
  s.validity = v;
  s.medium = opt.medium;
  s.rows = fp.rows.size();
  s.version = version_string();
  write_file_atomic(job.output, format_measurements_csv(fp.rows));
  write_file_atomic(sidecar_path(job.output), s.to_json().dump(2) + "\n");
  return s;
}

pipelines::EvaluateSummary evaluate(const AcousticEvaluateJob& job) {
  if (job.predicted.empty()) throw InputError("", 0, "--predicted", "a predicted CSV is required");
  if (job.reference.empty()) throw InputError("", 0, "--reference", "a reference CSV is required");
  if (!(job.tolerance_m > 0 && std::isfinite(job.tolerance_m)))
    throw InputError("", 0, "--tolerance", "must be positive", fmt::format("{}", job.tolerance_m));
  const std::string ref_text = read_text_file(job.reference);
  const auto pred = read_measurements_csv(job.predicted);
  const auto ref = parse_measurements_csv(ref_text, job.reference);
  const CsvTable ref_table = parse_csv(ref_text, job.reference);  // line numbers of the rows
  pipelines::EvaluateSummary s{job.predicted, job.reference, job.tolerance_m,
                               evaluate_prediction(pred, ref, job.tolerance_m)};
  if (s.error.unmatched_reference >= 0) {
    const auto r = static_cast<size_t>(s.error.unmatched_reference);
    const auto& q = ref[r];
    throw InputError(job.reference, ref_table.line_of_row[r], "x,y,z,frequency",
                     fmt::format("no row of {} at ({}, {}, {}) m, {} Hz within {} m", job.predicted, q.x_m.x(),
                                 q.x_m.y(), q.x_m.z(), q.frequency_hz, job.tolerance_m));
  }
  if (s.error.frequencies.empty()) throw InputError(job.reference, 0, "", "no reference rows");
  if (!job.output.empty()) write_file_atomic(job.output, s.to_json().dump(2) + "\n");
  return s;
}

}  // namespace

// The libraries name their fields; the user sees the flags.
pipelines::SphereMeshSummary run_acoustic_mesh_sphere(const AcousticMeshSphereJob& job) {
  return acoustic_flags::run([&] { return mesh_sphere(job); });
}
pipelines::OffsetMeshSummary run_acoustic_mesh_offset(const AcousticMeshOffsetJob& job) {
  return acoustic_flags::run([&] { return mesh_offset(job); });
}
pipelines::AcousticSimulateSummary run_acoustic_simulate(const AcousticSimulateJob& job) {
  return acoustic_flags::run([&] { return simulate(job); });
}
pipelines::PredictSummary run_acoustic_predict(const AcousticPredictJob& job) {
  return acoustic_flags::run([&] { return predict(job); });
}
pipelines::EvaluateSummary run_acoustic_evaluate(const AcousticEvaluateJob& job) {
  return acoustic_flags::run([&] { return evaluate(job); });
}

}  // namespace metrobot::jobs
