#pragma once
// `metrobot acoustic mesh offset`: a conformal measurement mesh at a given
// distance from an object's surface (acoustics/offset_mesh.hpp).
#include <string>

#include <nlohmann/json.hpp>

namespace metrobot::jobs {

struct AcousticMeshOffsetJob {
  std::string object;            ///< .ply/.msh/.mesh/.stl/.obj (core/mesh_io.hpp); need not be watertight
  double distance_m = 0.05;
  double resolution_m = 0.02;    ///< target mean edge length
  std::string elements = "P0";
  int smoothing_iterations = 10;
  std::string output;            ///< MESH (.msh, .ply, .mesh); MESH.points.csv beside it
};
/// Writes the offset mesh and its measurement points (visiting order);
/// returns counts, edge statistics, smallest angle and level-set error.
nlohmann::json run_acoustic_mesh_offset(const AcousticMeshOffsetJob& job);

}  // namespace metrobot::jobs
