// The turntable scan against the simulated truth (turntable_scan.hpp).
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "metrobot/core/error.hpp"
#include "metrobot/pipelines/turntable_scan.hpp"
#include "metrobot/scan/metrics.hpp"
#include "metrobot/scan/raycast.hpp"

namespace metrobot::pipelines {
namespace {

/// Mean distance of `n` area-uniform samples of `from` to the surface of `to`.
double mean_distance(const scan::TriMesh& from, const scan::MeshBvh& to, int n, Rng& rng) {
  const scan::SurfaceSamples s = scan::sample_surface(from, n, rng);
  double sum = 0;
  for (const Vec3& p : s.points_m) sum += to.closest_point(p).distance_m;
  return s.points_m.empty() ? 0 : sum / double(s.points_m.size());
}

/// Points hashed in cubes of edge `h`: is there one within h of a query?
class PointHash {
 public:
  PointHash(const std::vector<Vec3>& points, double h) : h_(h) {
    for (const Vec3& p : points) cells_[key(cell(p))].push_back(p);
  }
  bool near(const Vec3& q) const {
    const Eigen::Vector3i c = cell(q);
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j)
        for (int k = -1; k <= 1; ++k) {
          const auto it = cells_.find(key(c + Eigen::Vector3i(i, j, k)));
          if (it == cells_.end()) continue;
          for (const Vec3& p : it->second)
            if ((p - q).squaredNorm() <= h_ * h_) return true;
        }
    return false;
  }

 private:
  Eigen::Vector3i cell(const Vec3& p) const { return (p / h_).array().floor().cast<int>(); }
  static std::uint64_t key(const Eigen::Vector3i& c) {
    return (std::uint64_t(std::uint32_t(c.x()) & 0x1fffff) << 42) |
           (std::uint64_t(std::uint32_t(c.y()) & 0x1fffff) << 21) | std::uint64_t(std::uint32_t(c.z()) & 0x1fffff);
  }
  double h_;
  std::unordered_map<std::uint64_t, std::vector<Vec3>> cells_;
};

/// Fraction of the true surface off the table (normals not pointing down
/// the axis) within `tol` of a measured point.
double measured_coverage(const TurntableScanConfig& cfg, const TurntableWorld& world, const TurntableScanResult& r,
                         int n, double tol, Rng& rng) {
  std::vector<Vec3> points;
  for (const auto& s : r.sets)
    for (size_t i = 0; i < s.clouds.size() && i < s.T_base0_camera.size(); ++i)
      for (const Vec3& p : s.clouds[i].points_m) points.push_back(s.T_base0_camera[i] * p);
  const PointHash hash(points, tol);
  const scan::SurfaceSamples truth = scan::sample_surface(world.object_base, n, rng);
  int off_table = 0, seen = 0;
  for (size_t i = 0; i < truth.points_m.size(); ++i) {
    if (truth.normals[i].dot(cfg.turntable.axis) < -0.99) continue;  // the bottom face: on the table
    ++off_table;
    seen += hash.near(truth.points_m[i]);
  }
  return off_table ? double(seen) / off_table : 0;
}

}  // namespace

TurntableEvaluation evaluate_turntable_scan(const TurntableScanConfig& cfg, const TurntableWorld& world,
                                            const TurntableScanResult& r, int samples) {
  MB_EXPECT(samples > 0 && !r.surface.mesh.triangles.empty(), "evaluating a turntable scan needs its surface");
  TurntableEvaluation e;
  Rng rng(cfg.scan.seed * 7 + 17);
  const scan::MeshBvh truth(world.object_base), full(r.surface.mesh), decimated(r.decimated.mesh);
  e.accuracy_m = mean_distance(r.surface.mesh, truth, samples, rng);
  e.completeness_m = mean_distance(world.object_base, full, samples, rng);
  e.chamfer_m = 0.5 * (e.accuracy_m + e.completeness_m);
  e.chamfer_decimated_m = 0.5 * (mean_distance(r.decimated.mesh, truth, samples, rng) +
                                 mean_distance(world.object_base, decimated, samples, rng));
  const double v_true = enclosed_volume(world.object_base);
  e.volume_ratio = enclosed_volume(r.surface.mesh) / v_true;
  e.volume_ratio_decimated = enclosed_volume(r.decimated.mesh) / v_true;
  e.coverage = measured_coverage(cfg, world, r, samples, e.coverage_tolerance_m, rng);
  // The ideal correction of set k undoes its turn error: rotation(commanded - true).
  for (size_t k = 0; k < r.sets.size() && k < world.true_angles_rad.size(); ++k) {
    const double err = world.true_angles_rad[k] - r.sets[k].commanded_rad;
    const Iso3 residual = r.sets[k].correction * cfg.turntable.rotation(err);
    e.angle_error_rad.push_back(err);
    e.residual_angle_rad.push_back(Eigen::AngleAxisd(residual.linear()).angle());
    e.residual_translation_m.push_back((residual * world.aim_m - world.aim_m).norm());
  }
  return e;
}

nlohmann::json TurntableEvaluation::to_json() const {
  return {{"chamfer_m", chamfer_m},
          {"accuracy_m", accuracy_m},
          {"completeness_m", completeness_m},
          {"chamfer_decimated_m", chamfer_decimated_m},
          {"volume_ratio", volume_ratio},
          {"volume_ratio_decimated", volume_ratio_decimated},
          {"coverage", coverage},
          {"coverage_tolerance_m", coverage_tolerance_m},
          {"angle_error_rad", angle_error_rad},
          {"residual_angle_rad", residual_angle_rad},
          {"residual_translation_m", residual_translation_m}};
}

}  // namespace metrobot::pipelines
