#include "metrobot/jobs/acoustic_jobs.hpp"

#include <fmt/format.h>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/microphone.hpp"
#include "metrobot/acoustics/sources.hpp"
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
  write_file_atomic(job.output, format_mesh_for_path(mesh, job.output));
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
  if (job.mesh.empty()) throw InputError("", 0, "--mesh", "a mesh file is required");
  Medium medium{job.sound_speed_m_s, job.density_kg_m3};
  medium.validate();
  MicrophoneOptions mic;
  mic.sigma_position_m = job.sigma_position_m;
  mic.sigma_measure = job.sigma_measure;
  mic.biased = job.biased_noise;
  mic.biased_phase_sigma_rad = job.biased_phase_sigma_rad;
  mic.validate();
  const ElementKind kind = parse_element_kind(job.elements);
  if (job.source.empty()) throw InputError("", 0, "--source", "a source spec is required");
  const auto sources = parse_source_spec(job.source);
  const auto freqs = parse_frequency_list(job.frequencies);
  const TriMesh mesh = read_mesh(job.mesh);
  const auto pts = measurement_points(mesh, kind);

  Rng rng(job.seed);
  std::vector<Vec3> commanded;
  for (const auto& p : pts) commanded.push_back(p.position_m);
  const auto actual = perturb_positions(commanded, mic.sigma_position_m, rng);
  for (size_t i = 0; i < actual.size(); ++i)
    for (size_t s = 0; s < sources.size(); ++s)
      if (!(clearance(sources[s], actual[i]) > 1e-9))
        throw InputError("", 0, "--source",
                         fmt::format("measurement point {} ({:.4f}, {:.4f}, {:.4f}) m lies on or inside source {}", i + 1,
                                     actual[i].x(), actual[i].y(), actual[i].z(), s + 1),
                         job.source);
  std::vector<PressureSample> samples;
  samples.reserve(pts.size() * freqs.size());
  for (size_t i = 0; i < pts.size(); ++i)
    for (double f : freqs) {
      const cd p = pressure(sources, actual[i], f, medium);
      samples.push_back({commanded[i], f, add_measurement_noise(p, mic, rng)});
    }

  nlohmann::json j;
  j["convention"] = kConvention;
  j["units"] = {{"position", "m"}, {"frequency", "Hz"}, {"pressure", "Pa"}};
  j["frame"] = "robot base frame";
  j["csv"] = job.output;
  j["mesh"] = job.mesh;
  j["elements"] = to_string(kind);
  j["source"] = job.source;
  j["source_canonical"] = format_source_spec(sources);
  j["frequencies_hz"] = freqs;
  j["points"] = pts.size();
  j["rows"] = samples.size();
  j["row_order"] = "point-major: every frequency of a point (visiting order), then the next point";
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

}  // namespace metrobot::jobs
