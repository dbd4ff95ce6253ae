#include "metrobot/jobs/scan_evaluate.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include <fmt/format.h>

#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/rotation.hpp"
#include "metrobot/core/strings.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/scan/camera.hpp"
#include "metrobot/scan/metrics.hpp"
#include "metrobot/scan/objects.hpp"

namespace fs = std::filesystem;

namespace metrobot::jobs {

using namespace metrobot::scan;

namespace {

Iso3 pose_from(const double* v, const std::string& file, int line, const std::string& field) {
  for (int k = 0; k < 7; ++k)
    if (!std::isfinite(v[k])) throw InputError(file, line, field, "missing or not finite");
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-3)
    throw InputError(file, line, field, "quaternion is not unit (Hamilton, scalar last)", fmt::format("norm {}", q.norm()));
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(v[0], v[1], v[2]);
  T.linear() = q.normalized().toRotationMatrix();
  return T;
}

std::vector<Iso3> read_views(const std::string& path) {
  const std::string ext = lower(fs::path(path).extension().string());
  std::vector<Iso3> out;
  if (ext == ".json") {
    const std::string text = read_text_file(path);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
      const size_t b = std::min<size_t>(e.byte, text.size());
      throw InputError(path, 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(b), '\n')), "",
                       std::string("not valid JSON: ") + e.what());
    }
    const nlohmann::json* list = &j;
    if (j.is_object()) {
      if (!j.contains("T_base_camera")) throw InputError(path, 0, "T_base_camera", "missing (a list of 4x4 row-major matrices)");
      list = &j["T_base_camera"];
    }
    if (!list->is_array()) throw InputError(path, 0, "T_base_camera", "expected a list of 4x4 row-major matrices");
    for (size_t i = 0; i < list->size(); ++i) {
      const auto& m = (*list)[i];
      const std::string f = fmt::format("T_base_camera[{}]", i);
      if (!m.is_array() || m.size() != 4) throw InputError(path, 0, f, "expected 4 rows of 4 numbers");
      Eigen::Matrix4d M;
      for (int r = 0; r < 4; ++r) {
        if (!m[r].is_array() || m[r].size() != 4) throw InputError(path, 0, f, "expected 4 rows of 4 numbers");
        for (int c = 0; c < 4; ++c) {
          if (!m[r][c].is_number()) throw InputError(path, 0, f, "expected numbers", m[r][c].dump());
          M(r, c) = m[r][c].get<double>();
        }
      }
      const Mat3 R = M.topLeftCorner<3, 3>();
      if (!M.allFinite() || !is_rotation(R) ||
          (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
        throw InputError(path, 0, f, "not a rigid transform (orthonormal rotation, last row 0 0 0 1)");
      Iso3 T = Iso3::Identity();
      T.matrix() = M;
      out.push_back(T);
    }
  } else {
    const CsvTable t = read_csv(path);
    std::vector<int> c;
    for (const char* n : {"x", "y", "z", "qx", "qy", "qz", "qw"}) c.push_back(t.require_column(n));
    for (size_t r = 0; r < t.rows.size(); ++r) {
      double v[7];
      for (int k = 0; k < 7; ++k) v[k] = t.rows[r][c[k]];
      out.push_back(pose_from(v, path, t.line_of_row[r], "x,y,z,qx,qy,qz,qw"));
    }
  }
  if (out.empty()) throw InputError(path, 0, "--views", "no camera poses");
  return out;
}

nlohmann::json metrics_json(const QualityMetrics& q) {
  auto stats = [](const DistanceStats& s) {
    return nlohmann::json{{"count", s.count},   {"mean_m", s.mean_m}, {"median_m", s.median_m},
                          {"p95_m", s.p95_m},   {"max_m", s.max_m},   {"rms_m", s.rms_m}};
  };
  nlohmann::json f = nlohmann::json::array();
  for (const auto& x : q.fscores)
    f.push_back({{"threshold_m", x.threshold_m}, {"precision", x.precision}, {"recall", x.recall}, {"fscore", x.fscore}});
  return {{"accuracy", stats(q.accuracy)},
          {"completeness", stats(q.completeness)},
          {"chamfer_m", q.chamfer_m},
          {"hausdorff95_m", q.hausdorff95_m},
          {"fscore", f}};
}

}  // namespace

nlohmann::json run_scan_evaluate(const ScanEvaluateJob& job) {
  if (job.reconstruction.empty()) throw InputError("", 0, "--reconstruction", "a reconstruction PLY is required");
  if (job.reference.empty()) throw InputError("", 0, "--reference", "a reference mesh is required");
  if (job.scale != 0 && job.size_m != 0) throw InputError("", 0, "--scale", "give --scale or --size-m, not both");
  if (job.scale != 0 && !(job.scale > 0 && std::isfinite(job.scale)))
    throw InputError("", 0, "--scale", "must be positive", fmt::format("{}", job.scale));
  if (job.size_m != 0 && !(job.size_m > 0 && job.size_m < 100))
    throw InputError("", 0, "--size-m", "must be a positive length in metres", fmt::format("{}", job.size_m));
  MetricsOptions opt;
  opt.reference_samples = job.samples;
  opt.seed = job.seed;
  opt.align = job.align;
  opt.align_max_distance_m = job.align_max_distance_m;
  try {
    opt.validate();
  } catch (const InputError& e) {
    throw InputError("", 0, e.field() == "reference_samples" ? "--samples" : e.field(), e.message(), e.value());
  }
  const DepthCameraModel cam = DepthCameraModel::preset(job.camera, "--camera");
  const Iso3 T_base_object = job.reference_pose.empty() ? Iso3::Identity() : parse_pose_arg(job.reference_pose, "--reference-pose");

  // Reference, in the base frame.
  std::string bunny;
  if (job.reference == "bunny") bunny = find_data_file("objects/bunny.ply");
  TriMesh ref = reference_object(job.reference, "--reference", bunny);
  if (job.scale > 0) ref = scaled(ref, job.scale);
  if (job.size_m > 0) ref = scaled_to_size(ref, job.size_m);
  ref = transformed(ref, T_base_object);
  check_mesh(ref, job.reference, "--reference");

  // Reconstruction.
  const PlyData rec = read_ply(job.reconstruction);
  std::vector<Vec3> pts;
  std::string rec_kind;
  if (rec.mesh.vertices_m.empty()) throw InputError(job.reconstruction, 0, "vertex", "the reconstruction has no points");
  if (!rec.mesh.triangles.empty()) {
    check_mesh(rec.mesh, job.reconstruction, "--reconstruction");
    Rng rng(job.seed + 1);
    pts = sample_surface(rec.mesh, std::max<int>(job.samples, static_cast<int>(rec.mesh.vertices_m.size())), rng).points_m;
    rec_kind = "mesh (surface sampled uniformly)";
  } else {
    pts = rec.mesh.vertices_m;
    rec_kind = "point cloud";
  }

  ViewSet views;
  const bool masked = !job.views.empty();
  if (masked) {
    views.intrinsics = cam.intrinsics;
    views.T_base_camera = read_views(job.views);
  }
  EvaluationResult r;
  try {
    r = evaluate_reconstruction(pts, ref, opt, masked ? &views : nullptr);
  } catch (const InputError& e) {
    const std::string file = e.field() == "reconstruction" ? job.reconstruction : e.field() == "--views" ? job.views : "";
    throw InputError(file, e.line(), e.field(), e.message(), e.value());
  }

  const MeshStats rs = mesh_stats(ref);
  nlohmann::json j;
  j["reconstruction"] = {{"file", job.reconstruction}, {"kind", rec_kind}, {"points", pts.size()},
                         {"vertices", rec.mesh.vertices_m.size()}, {"triangles", rec.mesh.triangles.size()}};
  j["reference"] = {{"spec", job.reference},
                    {"T_base_object", to_rows(T_base_object)},
                    {"scale", job.scale > 0 ? job.scale : 1.0},
                    {"size_m", job.size_m > 0 ? nlohmann::json(job.size_m) : nlohmann::json(nullptr)},
                    {"triangles", ref.triangles.size()},
                    {"area_m2", rs.area_m2},
                    {"closed", rs.closed},
                    {"bounds_min_m", {rs.lo.x(), rs.lo.y(), rs.lo.z()}},
                    {"bounds_max_m", {rs.hi.x(), rs.hi.y(), rs.hi.z()}}};
  j["mask"] = {{"used", r.masked},
               {"views", masked ? views.T_base_camera.size() : 0},
               {"views_file", job.views},
               {"camera", masked ? job.camera : ""},
               {"reference_samples", r.reference_samples},
               {"observed_samples", r.observed_samples},
               {"observed_fraction", double(r.observed_samples) / std::max<size_t>(1, r.reference_samples)},
               {"max_incidence_rad", opt.max_incidence_rad},
               {"rule", "a sample counts when some view sees it: inside the image, within range, incidence below the "
                        "limit, not occluded (ray cast)"}};
  j["absolute"] = metrics_json(r.absolute);
  if (r.has_aligned) {
    j["aligned"] = metrics_json(r.aligned);
    j["alignment"] = {{"T_reference_reconstruction", to_rows(r.T_reference_reconstruction)},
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
  j["seed"] = job.seed;
  j["version"] = version_string();
  j["report"] = r.brief_report();
  if (!job.output.empty()) write_file_atomic(job.output, j.dump(2) + "\n");
  return j;
}

}  // namespace metrobot::jobs
