#include "metrobot/jobs/scan_evaluate.hpp"

#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/scan/camera.hpp"
#include "metrobot/scan/objects.hpp"
#include "metrobot/scan/pose_files.hpp"

namespace metrobot::jobs {

pipelines::ScanEvaluateSummary run_scan_evaluate(const ScanEvaluateJob& job) {
  if (job.reconstruction.empty()) throw InputError("", 0, "--reconstruction", "a reconstruction PLY is required");
  if (job.reference.empty()) throw InputError("", 0, "--reference", "a reference mesh is required");
  if (job.scale != 0 && job.size_m != 0) throw InputError("", 0, "--scale", "give --scale or --size-m, not both");
  if (job.scale != 0 && !(job.scale > 0 && std::isfinite(job.scale)))
    throw InputError("", 0, "--scale", "must be positive", fmt::format("{}", job.scale));
  if (job.size_m != 0 && !(job.size_m > 0 && job.size_m < 100))
    throw InputError("", 0, "--size-m", "must be a positive length in metres", fmt::format("{}", job.size_m));
  pipelines::ScanEvaluateInput in;
  in.options.reference_samples = in.samples = job.samples;
  in.options.seed = job.seed;
  in.options.align = job.align;
  in.options.align_max_distance_m = job.align_max_distance_m;
  with_flag_names([&] { in.options.validate(); }, {{"reference_samples", "--samples"}});
  const scan::DepthCameraModel cam = scan::DepthCameraModel::preset(job.camera, "--camera");
  if (!job.reference_pose.empty()) in.T_base_object = parse_pose_arg(job.reference_pose, "--reference-pose");
  // Reference, in the base frame.
  in.reference = scan::reference_object(job.reference, "--reference",
                                        job.reference == "bunny" ? find_data_file("objects/bunny.ply") : "");
  if (job.scale > 0) in.reference = scan::scaled(in.reference, job.scale);
  if (job.size_m > 0) in.reference = scan::scaled_to_size(in.reference, job.size_m);
  in.reference = scan::transformed(in.reference, in.T_base_object);
  scan::check_mesh(in.reference, job.reference, "--reference");
  in.reference_spec = job.reference;
  in.scale = job.scale;
  in.size_m = job.size_m;
  in.reconstruction = scan::read_ply(job.reconstruction).mesh;
  in.reconstruction_file = job.reconstruction;
  if (in.reconstruction.vertices_m.empty())
    throw InputError(job.reconstruction, 0, "vertex", "the reconstruction has no points");
  if (!in.reconstruction.triangles.empty()) scan::check_mesh(in.reconstruction, job.reconstruction, "--reconstruction");
  in.views_file = job.views;
  in.camera = job.camera;
  if (!job.views.empty()) {
    in.intrinsics = cam.intrinsics;
    in.views = scan::read_camera_poses(job.views, "--views");
  }
  pipelines::ScanEvaluateSummary s;
  try {
    s = pipelines::evaluate_scan_files(std::move(in));
  } catch (const InputError& e) {
    // The metrics name the views (the --views file) or the reconstruction's points.
    const std::string file = e.field() == "reconstruction" ? job.reconstruction : e.field() == "views" ? job.views : "";
    throw InputError(file, e.line(), e.field() == "views" ? "--views" : e.field(), e.message(), e.value());
  }
  s.version = version_string();
  if (!job.output.empty()) write_file_atomic(job.output, s.to_json().dump(2) + "\n");
  return s;
}

}  // namespace metrobot::jobs
