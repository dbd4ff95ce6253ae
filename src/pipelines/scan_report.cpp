// The HTML report of `scan run`.
#include <cmath>

#include <fmt/format.h>

#include "metrobot/pipelines/scan_summary.hpp"
#include "metrobot/report/html.hpp"
#include "metrobot/report/scan_mesh_view.hpp"

namespace metrobot::pipelines {
namespace {

// The reconstructed mesh coloured by its distance to the reference (robot
// frame), seen from the robot's side; "" without a mesh. Vertex clustering
// on a 2.5 mm grid keeps the picture light; a cluster's error is the mean of
// its vertices' exact distances to the reference.
std::string error_picture(const ScanWorld& world, const scan::TriMesh& mesh) {
  if (mesh.triangles.empty()) return "";
  std::vector<double> err_mm;
  err_mm.reserve(mesh.vertices_m.size());
  for (const Vec3& p : mesh.vertices_m) err_mm.push_back(world.scene->closest_point(p).distance_m * 1e3);
  report::MeshViewOptions mv;
  mv.title = "Distance to the reference (robot frame)";
  mv.value_label = "distance (mm)";
  mv.vmin = 0;
  mv.vmax = 1.0;
  const Vec3 c = world.T_base_object.translation();
  const Vec3 robot_dir = (Vec3::Zero() - c).normalized();  // seen from the robot's side
  mv.view_azimuth_rad = std::atan2(robot_dir.y(), robot_dir.x()) + 0.5;
  mv.view_elevation_rad = 0.5;
  return report::mesh_view(report::clustered_facets(mesh, err_mm, 2.5e-3), mv);
}

std::vector<std::string> he_row(const std::string& name, const handeye::PoseError& e) {
  return {name, fmt::format("{:.3f}", e.translation_m * 1e3), fmt::format("{:.3f}", e.rotation_rad * 1e3)};
}

std::vector<std::string> quality_row(const std::string& name, const scan::QualityMetrics& q) {
  return {name,
          fmt::format("{:.3f}", q.accuracy.mean_m * 1e3),
          fmt::format("{:.3f}", q.completeness.mean_m * 1e3),
          fmt::format("{:.3f}", q.chamfer_m * 1e3),
          fmt::format("{:.3f}", fscore_at(q, 0.5e-3)),
          fmt::format("{:.3f}", fscore_at(q, 1e-3)),
          fmt::format("{:.3f}", q.hausdorff95_m * 1e3)};
}

}  // namespace

std::string scan_report_html(const ScanRunSummary& s, const ScanWorld& world, const scan::Reconstruction& rec,
                             size_t frames) {
  const ScanRunConfig& cfg = s.config;
  report::HtmlReport html("metrobot scan: " + cfg.id);
  const std::string error_svg = error_picture(world, rec.fusion.mesh);
  html.paragraph(fmt::format(
      "Simulated {} scan of {} ({:.0f} mm) with a {} camera, {} views ({}), seed {}.", to_string(cfg.trajectory),
      cfg.object, cfg.object_size_m * 1e3, world.camera.name, frames,
      cfg.placement == ScanPlacement::Runner ? "Panda on the campaign runner" : "direct flange placement", cfg.seed));
  html.heading("Hand-eye");
  std::vector<std::vector<std::string>> he_rows = {he_row("initial (vs truth)", s.initial_error),
                                                   he_row("used (vs truth)", s.used_error)};
  if (s.has_model_equivalent)
    he_rows.push_back(he_row("used (vs E X, the truth the believed model can hold)", s.used_error_vs_model_equivalent));
  html.table({"hand-eye transform", "translation error (mm)", "rotation error (mrad)"}, he_rows);
  if (!error_svg.empty())
    html.figure(error_svg,
                "Each facet of the fused mesh coloured by its distance to the reference surface in the "
                "robot base frame (absolute accuracy: hand-eye and kinematic errors show as a colour "
                "shift, noise as speckle); scale 0-1 mm.");
  if (s.kinematics && !s.kinematics->true_urdf.empty()) {
    const ScanKinematics& k = *s.kinematics;
    html.paragraph(fmt::format(
        "Kinematics: the software believes {}; the simulated arm that moves is {} (its base located in the cell by a "
        "simulated tracker survey of a flange marker body at 16 configurations, fit residual {:.3f} mm RMS). The "
        "believed model puts the camera {:.3f} mm RMS (max {:.3f} mm) away from where it really is at the {} views; "
        "the hand-eye calibration absorbs part of that locally.",
        k.believed_urdf, k.true_urdf, 1e3 * k.rms_residual_m, 1e3 * k.view_error_rms_m, 1e3 * k.view_error_max_m,
        frames));
  }
  html.heading("Reconstruction");
  html.paragraph(rec.brief_report());
  html.heading("Quality in the robot frame (observed part)");
  const scan::EvaluationResult& ev = s.evaluation.mesh;
  std::vector<std::vector<std::string>> rows = {quality_row("absolute", ev.absolute)};
  if (ev.has_aligned) rows.push_back(quality_row("aligned (shape only)", ev.aligned));
  html.table({"", "accuracy (mm)", "completeness (mm)", "Chamfer (mm)", "F@0.5mm", "F@1mm", "Hausdorff95 (mm)"}, rows);
  html.note(ev.brief_report());
  return html.str();
}

}  // namespace metrobot::pipelines
