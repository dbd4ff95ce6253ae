#include "metrobot/scan/reconstruct.hpp"

#include <chrono>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"

namespace metrobot::scan {

void ReconstructOptions::validate() const {
  registration.validate();
  fusion.validate();
  if (reference_samples < 100)
    throw InputError("", 0, "reconstruction.reference_samples", "must be >= 100", std::to_string(reference_samples));
  if (!(reference_icp_distance_m > 0))
    throw InputError("", 0, "reconstruction.reference_icp_distance_m", "must be > 0",
                     fmt::format("{}", reference_icp_distance_m));
}

nlohmann::json ReconstructOptions::to_json() const {
  const auto& r = registration;
  const auto& f = fusion;
  return {{"registration",
           {{"method", to_string(r.method)},
            {"preprocess",
             {{"voxel_m", r.preprocess.voxel_m},
              {"outlier_neighbours", r.preprocess.outlier_neighbours},
              {"outlier_std_ratio", r.preprocess.outlier_std_ratio},
              {"normal_radius_m", r.preprocess.normal_radius_m},
              {"normal_max_neighbours", r.preprocess.normal_max_neighbours}}},
            {"icp",
             {{"max_correspondence_m", r.icp.max_correspondence_m},
              {"coarse_factor", r.icp.coarse_factor},
              {"tukey_k_m", r.icp.tukey_k_m},
              {"max_iterations", r.icp.max_iterations}}},
            {"prior_sigma_translation_m", r.prior_sigma_translation_m},
            {"prior_sigma_rotation_rad", r.prior_sigma_rotation_rad},
            {"max_view_angle_rad", r.max_view_angle_rad},
            {"min_fitness", r.min_fitness},
            {"max_correction_sigmas", r.max_correction_sigmas}}},
          {"fusion",
           {{"voxel_m", f.voxel_m},
            {"truncation_m", f.truncation_m},
            {"volume_unit_resolution", f.volume_unit_resolution},
            {"edge_threshold_m", f.edge_threshold_m},
            {"edge_relative", f.edge_relative},
            {"min_component_fraction", f.min_component_fraction},
            {"cloud_voxel_m", f.cloud_voxel_m}}},
          {"reference_samples", reference_samples},
          {"reference_icp_distance_m", reference_icp_distance_m},
          {"seed", seed}};
}

Reconstruction reconstruct(const std::vector<DepthFrame>& frames, const Iso3& T_flange_camera,
                           const ReconstructOptions& o, const TriMesh* reference, const Iso3* T_base_object_init) {
  o.validate();
  const auto t0 = std::chrono::steady_clock::now();
  if (frames.empty()) throw InputError("", 0, "frames", "no depth frames");
  std::vector<Cloud> clouds;
  std::vector<Iso3> prior;
  size_t points = 0;
  for (const DepthFrame& f : frames) {
    clouds.push_back(back_project(f));
    points += clouds.back().points_m.size();
    prior.push_back(f.T_base_flange * T_flange_camera);
  }
  if (points == 0) throw InputError("", 0, "frames", "empty cloud: no frame has a valid depth pixel");
  Reconstruction r;
  RegistrationOptions ro = o.registration;
  ro.stop = o.stop;
  FusionOptions fo = o.fusion;
  fo.stop = o.stop;
  if (o.registered_T_base_camera && o.registered_T_base_camera->size() == clouds.size()) {
    // Kept from before a pause: only the (deterministic) preprocessing is redone.
    RegistrationOptions keep = ro;
    keep.method = RegistrationMethod::None;
    r.registration = register_frames(clouds, prior, keep);
    r.registration.method = ro.method;
    r.registration.T_base_camera = *o.registered_T_base_camera;
    r.registration.reused = true;
    for (size_t k = 0; k < clouds.size(); ++k) {
      const Iso3 D = r.registration.T_base_camera[k] * prior[k].inverse();
      r.registration.correction_translation_m[k] = D.translation().norm();
      r.registration.correction_rotation_rad[k] = rotation_log(D.linear()).norm();
    }
  } else {
    r.registration = register_frames(clouds, prior, ro);
    if (o.on_registered) o.on_registered(r.registration);
  }
  check_stop(o.stop);
  r.fusion = fuse(frames, r.registration.clouds, r.registration.T_base_camera, fo);
  check_stop(o.stop);
  if (reference) {
    Rng rng(o.seed);
    const Cloud ref = sample_surface_points(*reference, o.reference_samples, rng);
    if (T_base_object_init) {
      // ICP from the user's start; a fit that fails is reported as a failure, not as the start.
      r.object = object_pose_from_reference(ref, r.fusion.cloud, *T_base_object_init, o.reference_icp_distance_m);
      GlobalPoseOptions g;
      r.object.ok = r.object.fitness >= g.min_fitness && r.object.inlier_rmse_m <= o.reference_icp_distance_m / 2;
      if (!r.object.ok)
        r.object.failure = fmt::format(
            "reference ICP from the given start: fitness {:.3f} (need >= {:.2f}), inlier "
            "RMSE {:.3f} mm (need <= {:.3f})",
            r.object.fitness, g.min_fitness, 1e3 * r.object.inlier_rmse_m, 0.5e3 * o.reference_icp_distance_m);
    } else {
      GlobalPoseOptions g;
      g.max_correspondence_m = o.reference_icp_distance_m;
      g.seed = o.seed;
      g.stop = o.stop;
      r.object = object_pose_global(ref, r.fusion.cloud, g);
    }
  } else {
    r.object = object_pose_principal_axes(r.fusion.cloud);
  }
  r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string Reconstruction::brief_report() const {
  std::string s = registration.brief_report() + "\n";
  s += fmt::format(
      "fusion: {} frames, TSDF mesh {} vertices / {} triangles, fused cloud {} points ({} edge pixels "
      "dropped), {:.2f} s\n",
      fusion.frames_integrated, fusion.mesh.vertices_m.size(), fusion.mesh.triangles.size(),
      fusion.cloud.points_m.size(), fusion.pixels_dropped_at_edges, fusion.time_s);
  const Vec3 t = object.T_base_object.translation();
  s += fmt::format("object pose ({}): t = [{:.5f}, {:.5f}, {:.5f}] m", object.method, t.x(), t.y(), t.z());
  if (object.method != "principal-axes")
    s += fmt::format(", fitness {:.3f}, RMSE {:.3f} mm", object.fitness, object.inlier_rmse_m * 1e3);
  if (!object.ok) s += " FAILED: " + object.failure;
  s += fmt::format("; total {:.2f} s", time_s);
  return s;
}

std::string poses_to_csv(const std::vector<Iso3>& poses) {
  std::string s = "x,y,z,qx,qy,qz,qw\n";
  for (const Iso3& T : poses) {
    Eigen::Quaterniond q(T.linear());
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    const Vec3 t = T.translation();
    s += fmt::format("{},{},{},{},{},{},{}\n", t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  }
  return s;
}

}  // namespace metrobot::scan
