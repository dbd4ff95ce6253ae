#pragma once
// `metrobot scan evaluate` as a stage: a reconstruction (points, or a mesh
// whose surface is sampled) against a reference mesh in the robot base
// frame, with an optional observability mask; the summary is the JSON report.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/core/geometry.hpp"
#include "metrobot/scan/metrics.hpp"
#include "metrobot/scan/types.hpp"

namespace metrobot::pipelines {

struct ScanEvaluateInput {
  scan::TriMesh reconstruction;  ///< triangles empty: a point cloud (the vertices)
  std::string reconstruction_file;
  scan::TriMesh reference;  ///< base frame (placed and scaled)
  std::string reference_spec;
  Iso3 T_base_object = Iso3::Identity();
  double scale = 0, size_m = 0;  ///< as asked (0: none)
  std::vector<Iso3> views;       ///< T_base_camera of the mask (empty: no mask)
  std::string views_file, camera;
  scan::DepthIntrinsics intrinsics;  ///< of the views
  scan::MetricsOptions options;
  int samples = 100000;  ///< reconstruction-surface samples for a mesh (at least its vertex count)
};

struct ScanEvaluateSummary {
  ScanEvaluateInput input;  ///< without the meshes' contents but their counts
  size_t reconstruction_vertices = 0, reconstruction_triangles = 0, points = 0;
  std::string kind;  ///< "point cloud" or "mesh (surface sampled uniformly)"
  scan::EvaluationResult result;
  std::string version;
  nlohmann::json to_json() const;
  std::string brief_report() const { return result.brief_report(); }
};

/// InputError from the metrics (field "reconstruction": the points; "views").
ScanEvaluateSummary evaluate_scan_files(ScanEvaluateInput in);

}  // namespace metrobot::pipelines
