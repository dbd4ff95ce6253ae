#include "metrobot/pipelines/scan_evaluate.hpp"

#include <algorithm>

#include "metrobot/scan/objects.hpp"

using nlohmann::json;

namespace metrobot::pipelines {
namespace {

json metrics_json(const scan::QualityMetrics& q) {
  auto stats = [](const scan::DistanceStats& s) {
    return json{{"count", s.count}, {"mean_m", s.mean_m}, {"median_m", s.median_m},
                {"p95_m", s.p95_m}, {"max_m", s.max_m},   {"rms_m", s.rms_m}};
  };
  json f = json::array();
  for (const auto& x : q.fscores)
    f.push_back(
        {{"threshold_m", x.threshold_m}, {"precision", x.precision}, {"recall", x.recall}, {"fscore", x.fscore}});
  return {{"accuracy", stats(q.accuracy)},
          {"completeness", stats(q.completeness)},
          {"chamfer_m", q.chamfer_m},
          {"hausdorff95_m", q.hausdorff95_m},
          {"fscore", f}};
}

}  // namespace

ScanEvaluateSummary evaluate_scan_files(ScanEvaluateInput in) {
  ScanEvaluateSummary s;
  std::vector<Vec3> pts;
  s.reconstruction_vertices = in.reconstruction.vertices_m.size();
  s.reconstruction_triangles = in.reconstruction.triangles.size();
  if (!in.reconstruction.triangles.empty()) {
    Rng rng(in.options.seed + 1);
    const int n = std::max<int>(in.samples, static_cast<int>(in.reconstruction.vertices_m.size()));
    pts = scan::sample_surface(in.reconstruction, n, rng).points_m;
    s.kind = "mesh (surface sampled uniformly)";
  } else {
    pts = std::move(in.reconstruction.vertices_m);
    s.kind = "point cloud";
  }
  s.points = pts.size();
  scan::ViewSet views;
  views.intrinsics = in.intrinsics;
  views.T_base_camera = in.views;
  s.result = scan::evaluate_reconstruction(pts, in.reference, in.options, in.views.empty() ? nullptr : &views);
  in.reconstruction = {};
  s.input = std::move(in);
  return s;
}

json ScanEvaluateSummary::to_json() const {
  const ScanEvaluateInput& in = input;
  const scan::EvaluationResult& r = result;
  const bool masked = !in.views.empty();
  const scan::MeshStats rs = scan::mesh_stats(in.reference);
  json j;
  j["reconstruction"] = {{"file", in.reconstruction_file},
                         {"kind", kind},
                         {"points", points},
                         {"vertices", reconstruction_vertices},
                         {"triangles", reconstruction_triangles}};
  j["reference"] = {{"spec", in.reference_spec},
                    {"T_base_object", to_rows(in.T_base_object)},
                    {"scale", in.scale > 0 ? in.scale : 1.0},
                    {"size_m", in.size_m > 0 ? json(in.size_m) : json(nullptr)},
                    {"triangles", in.reference.triangles.size()},
                    {"area_m2", rs.area_m2},
                    {"closed", rs.closed},
                    {"bounds_min_m", {rs.lo.x(), rs.lo.y(), rs.lo.z()}},
                    {"bounds_max_m", {rs.hi.x(), rs.hi.y(), rs.hi.z()}}};
  j["mask"] = {{"used", r.masked},
               {"views", in.views.size()},
               {"views_file", in.views_file},
               {"camera", masked ? in.camera : ""},
               {"reference_samples", r.reference_samples},
               {"observed_samples", r.observed_samples},
               {"observed_fraction", double(r.observed_samples) / std::max<size_t>(1, r.reference_samples)},
               {"max_incidence_rad", in.options.max_incidence_rad},
               {"rule",
                "a sample counts when some view sees it: inside the image, within range, incidence below the "
                "limit, not occluded (ray cast)"}};
  j["absolute"] = metrics_json(r.absolute);
  if (r.has_aligned) {
    j["aligned"] = metrics_json(r.aligned);
    j["alignment"] = {
        {"T_reference_reconstruction", to_rows(r.T_reference_reconstruction)},
        {"translation_m", r.T_reference_reconstruction.translation().norm()},
        {"rotation_rad", Eigen::AngleAxisd(r.T_reference_reconstruction.linear()).angle()},
        {"iterations", r.alignment_iterations},
        {"rmse_m", r.alignment_rmse_m},
        {"method", "point-to-plane ICP onto the reference surface (exact closest points), from the given pose"}};
  }
  j["definitions"] = {
      {"accuracy", "distance of each reconstruction point to the reference surface"},
      {"completeness", "distance of each (observable) reference sample to the nearest reconstruction point"},
      {"chamfer_m", "(mean accuracy + mean completeness) / 2"},
      {"fscore", "2 P R / (P + R), P = share of accuracy < threshold, R = share of completeness < threshold"},
      {"hausdorff95_m", "max(95th percentile of accuracy, 95th percentile of completeness)"}};
  j["frame"] = "robot base frame, metres";
  j["seed"] = in.options.seed;
  j["version"] = version;
  j["report"] = r.brief_report();
  return j;
}

}  // namespace metrobot::pipelines
