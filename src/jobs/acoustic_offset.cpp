// `metrobot acoustic mesh offset`.
#include "metrobot/jobs/acoustic_offset.hpp"

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/offset_mesh.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/planning/environment.hpp"

namespace metrobot::jobs {

using namespace metrobot::acoustics;

nlohmann::json run_acoustic_mesh_offset(const AcousticMeshOffsetJob& job) {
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
  std::vector<Vec3> xyz;
  for (const auto& p : pts) xyz.push_back(p.position_m);
  const std::string points_path = job.output + ".points.csv";
  write_file_atomic(job.output, format_mesh_for_path(r.mesh, job.output, kind));
  write_file_atomic(points_path, format_targets_csv(xyz));
  nlohmann::json j;
  j["mesh"] = job.output;
  j["points_file"] = points_path;
  j["object"] = job.object;
  j["distance_m"] = o.distance_m;
  j["elements"] = to_string(kind);
  j["vertices"] = r.mesh.vertices_m.size();
  j["triangles"] = r.mesh.triangles.size();
  j["points"] = pts.size();
  j["edge_mean_m"] = r.edges.mean_m;
  j["edge_min_m"] = r.edges.min_m;
  j["edge_max_m"] = r.edges.max_m;
  j["min_angle_deg"] = r.min_angle_deg;
  j["max_level_error_m"] = r.max_level_error_m;
  j["center_m"] = {r.center_m.x(), r.center_m.y(), r.center_m.z()};
  return j;
}

}  // namespace metrobot::jobs
