// Registration with Open3D (narrow headers only; see registration.hpp).
#include "metrobot/scan/registration.hpp"

#include <chrono>
#include <cmath>
#include <memory>

#include <fmt/format.h>
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/GlobalOptimization.h>
#include <open3d/pipelines/registration/GlobalOptimizationConvergenceCriteria.h>
#include <open3d/pipelines/registration/GlobalOptimizationMethod.h>
#include <open3d/pipelines/registration/PoseGraph.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/RobustKernel.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#include <open3d/utility/Logging.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/progress.hpp"
#include "metrobot/core/timing.hpp"
#include "registration_open3d.hpp"

namespace reg = open3d::pipelines::registration;

namespace metrobot::scan {
namespace {

void require(bool ok, const std::string& field, const std::string& msg, double v) {
  if (!ok) throw InputError("", 0, field, msg, fmt::format("{}", v));
}

}  // namespace

void PreprocessOptions::validate() const {
  require(voxel_m >= 0, "registration.preprocess.voxel_m", "must be >= 0", voxel_m);
  require(outlier_neighbours >= 0, "registration.preprocess.outlier_neighbours", "must be >= 0", outlier_neighbours);
  require(outlier_std_ratio > 0, "registration.preprocess.outlier_std_ratio", "must be > 0", outlier_std_ratio);
  require(normal_radius_m > 0, "registration.preprocess.normal_radius_m", "must be > 0", normal_radius_m);
  require(normal_max_neighbours >= 3, "registration.preprocess.normal_max_neighbours", "must be >= 3",
          normal_max_neighbours);
}

void IcpOptions::validate() const {
  require(max_correspondence_m > 0, "registration.icp.max_correspondence_m", "must be > 0", max_correspondence_m);
  require(coarse_factor > 0, "registration.icp.coarse_factor", "must be > 0", coarse_factor);
  require(tukey_k_m >= 0, "registration.icp.tukey_k_m", "must be >= 0", tukey_k_m);
  require(max_iterations >= 1, "registration.icp.max_iterations", "must be >= 1", max_iterations);
  require(relative_fitness >= 0, "registration.icp.relative_fitness", "must be >= 0", relative_fitness);
  require(relative_rmse_m >= 0, "registration.icp.relative_rmse_m", "must be >= 0", relative_rmse_m);
}

void RegistrationOptions::validate() const {
  preprocess.validate();
  icp.validate();
  require(prior_sigma_translation_m > 0, "registration.prior_sigma_translation_m", "must be > 0",
          prior_sigma_translation_m);
  require(prior_sigma_rotation_rad > 0, "registration.prior_sigma_rotation_rad", "must be > 0",
          prior_sigma_rotation_rad);
  require(max_view_angle_rad > 0 && max_view_angle_rad <= M_PI, "registration.max_view_angle_rad", "must be in (0, pi]",
          max_view_angle_rad);
  require(min_fitness >= 0 && min_fitness <= 1, "registration.min_fitness", "must be in [0, 1]", min_fitness);
  require(max_correction_sigmas > 0, "registration.max_correction_sigmas", "must be > 0", max_correction_sigmas);
  require(icp_rmse_floor_m > 0, "registration.icp_rmse_floor_m", "must be > 0", icp_rmse_floor_m);
  require(max_iterations >= 1, "registration.max_iterations", "must be >= 1", max_iterations);
}

const char* to_string(RegistrationMethod m) {
  switch (m) {
    case RegistrationMethod::None:
      return "none";
    case RegistrationMethod::Sequential:
      return "sequential";
    case RegistrationMethod::PoseGraph:
      return "pose-graph";
  }
  return "?";
}

RegistrationMethod registration_method_from_string(const std::string& s, const std::string& field) {
  if (s == "none") return RegistrationMethod::None;
  if (s == "sequential") return RegistrationMethod::Sequential;
  if (s == "pose-graph" || s == "pose_graph") return RegistrationMethod::PoseGraph;
  throw InputError("", 0, field, "unknown registration method (none, sequential, pose-graph)", s);
}

Cloud transform_cloud(const Cloud& c, const Iso3& T) {
  Cloud out;
  out.points_m.reserve(c.points_m.size());
  for (const Vec3& p : c.points_m) out.points_m.push_back(T * p);
  out.normals.reserve(c.normals.size());
  const Mat3 R = T.linear();
  for (const Vec3& n : c.normals) out.normals.push_back(R * n);
  return out;
}

Cloud preprocess_cloud(const Cloud& camera_cloud, const PreprocessOptions& o) {
  quiet_open3d();
  if (camera_cloud.points_m.empty()) return {};
  auto pc = to_open3d(camera_cloud);
  if (o.voxel_m > 0) pc = pc->VoxelDownSample(o.voxel_m);
  if (o.outlier_neighbours > 0 && pc->points_.size() > size_t(o.outlier_neighbours) + 1)
    pc = std::get<0>(pc->RemoveStatisticalOutliers(size_t(o.outlier_neighbours), o.outlier_std_ratio));
  if (pc->points_.size() >= 3) {
    pc->EstimateNormals(open3d::geometry::KDTreeSearchParamHybrid(o.normal_radius_m, o.normal_max_neighbours), false);
    pc->OrientNormalsTowardsCameraLocation(Eigen::Vector3d::Zero());
  }
  return from_open3d(*pc);
}

IcpResult icp_point_to_plane(const Cloud& source, const Cloud& target, const Iso3& init, const IcpOptions& o) {
  quiet_open3d();
  IcpResult r;
  r.T_target_source = init;
  if (source.points_m.size() < 3 || target.points_m.size() < 3 || target.normals.size() != target.points_m.size())
    return r;
  auto src = to_open3d(source);
  auto tgt = to_open3d(target);
  const reg::ICPConvergenceCriteria crit(o.relative_fitness, o.relative_rmse_m, o.max_iterations);
  Eigen::Matrix4d T = init.matrix();
  if (o.coarse_factor > 1) {
    // Coarse stage on a sparser source: wider basin, cheaper.
    const double d = o.max_correspondence_m * o.coarse_factor;
    auto src_coarse = src->VoxelDownSample(d / 2);
    auto coarse = reg::RegistrationICP(*src_coarse, *tgt, d, T, reg::TransformationEstimationPointToPlane(), crit);
    if (coarse.fitness_ > 0) T = coarse.transformation_;
  }
  std::shared_ptr<reg::RobustKernel> kernel;
  if (o.tukey_k_m > 0)
    kernel = std::make_shared<reg::TukeyLoss>(o.tukey_k_m);
  else
    kernel = std::make_shared<reg::L2Loss>();
  auto fine = reg::RegistrationICP(*src, *tgt, o.max_correspondence_m, T,
                                   reg::TransformationEstimationPointToPlane(kernel), crit);
  if (fine.fitness_ <= 0) return r;
  r.T_target_source.matrix() = fine.transformation_;
  r.fitness = fine.fitness_;
  r.inlier_rmse_m = fine.inlier_rmse_;
  r.correspondences = int(fine.correspondence_set_.size());
  if (o.information)
    r.information = reg::GetInformationMatrixFromPointClouds(*src, *tgt, o.max_correspondence_m, fine.transformation_);
  return r;
}

namespace {

void pose_difference(const Iso3& A, const Iso3& B, double& dt, double& dr) {
  const Iso3 D = A * B.inverse();
  dt = D.translation().norm();
  dr = rotation_log(D.linear()).norm();
}

/// ICP between frames i (source) and j (target) from the prior relative pose; fills the report.
IcpResult pair_icp(const std::vector<Cloud>& clouds, const std::vector<Iso3>& prior, int i, int j,
                   const RegistrationOptions& o, EdgeReport& e) {
  e.source = i;
  e.target = j;
  const Iso3 rel_prior = prior[j].inverse() * prior[i];
  IcpResult r = icp_point_to_plane(clouds[i], clouds[j], rel_prior, o.icp);
  e.fitness = r.fitness;
  e.inlier_rmse_m = r.inlier_rmse_m;
  pose_difference(r.T_target_source, rel_prior, e.correction_translation_m, e.correction_rotation_rad);
  const double k = o.max_correction_sigmas * std::sqrt(2.0);
  if (r.fitness < o.min_fitness)
    e.note = fmt::format("fitness {:.3f} < {:.3f}", r.fitness, o.min_fitness);
  else if (e.correction_translation_m > k * o.prior_sigma_translation_m ||
           e.correction_rotation_rad > k * o.prior_sigma_rotation_rad)
    e.note = fmt::format("correction {:.2f} mm / {:.2f} mrad beyond {} prior sigmas", e.correction_translation_m * 1e3,
                         e.correction_rotation_rad * 1e3, o.max_correction_sigmas);
  else
    e.used = true;
  return r;
}

}  // namespace

RegistrationResult register_frames(const std::vector<Cloud>& camera_clouds, const std::vector<Iso3>& prior,
                                   const RegistrationOptions& o) {
  o.validate();
  if (camera_clouds.empty()) throw InputError("", 0, "frames", "no frames to register");
  MB_EXPECT(camera_clouds.size() == prior.size(),
            fmt::format("{} clouds but {} poses", camera_clouds.size(), prior.size()));
  quiet_open3d();
  const auto t0 = std::chrono::steady_clock::now();
  const int n = int(camera_clouds.size());
  RegistrationResult res;
  res.method = o.method;
  res.T_base_camera_prior = prior;
  res.T_base_camera = prior;
  res.clouds.reserve(n);
  {
    Progress progress("registration: preprocessing frames", n, true, 2.0);
    for (const Cloud& c : camera_clouds) {
      check_stop(o.stop);
      res.clouds.push_back(preprocess_cloud(c, o.preprocess));
      progress.update(long(res.clouds.size()));
    }
    progress.finish();
  }

  if (o.method == RegistrationMethod::Sequential) {
    Progress progress("registration: sequential ICP", n - 1, true, 2.0);
    for (int k = 1; k < n; ++k) {
      check_stop(o.stop);
      progress.update(k - 1);
      EdgeReport e;
      IcpResult r = pair_icp(res.clouds, prior, k, k - 1, o, e);
      // Without an edge the chain continues on the kinematic relative pose.
      const Iso3 rel = e.used ? r.T_target_source : Iso3(prior[k - 1].inverse() * prior[k]);
      res.T_base_camera[k] = res.T_base_camera[k - 1] * rel;
      res.edges.push_back(e);
    }
  } else if (o.method == RegistrationMethod::PoseGraph) {
    reg::PoseGraph graph;
    graph.nodes_.emplace_back(Eigen::Matrix4d::Identity());  // node 0: the robot base frame
    for (int k = 0; k < n; ++k) graph.nodes_.emplace_back(prior[k].matrix());
    // Open3D's 6-vector order: rotation (x, y, z), then translation.
    Eigen::Matrix<double, 6, 6> prior_info = Eigen::Matrix<double, 6, 6>::Zero();
    for (int a = 0; a < 3; ++a) {
      prior_info(a, a) = 1.0 / (o.prior_sigma_rotation_rad * o.prior_sigma_rotation_rad);
      prior_info(a + 3, a + 3) = 1.0 / (o.prior_sigma_translation_m * o.prior_sigma_translation_m);
    }
    for (int k = 0; k < n; ++k) graph.edges_.emplace_back(k + 1, 0, prior[k].matrix(), prior_info, false, 1.0);
    const double cos_max = std::cos(o.max_view_angle_rad);
    std::vector<std::pair<int, int>> pairs;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        if (prior[i].linear().col(2).dot(prior[j].linear().col(2)) >= cos_max) pairs.emplace_back(i, j);
    Progress progress(fmt::format("registration: ICP on {} overlapping pairs", pairs.size()), long(pairs.size()), true,
                      2.0);
    for (size_t pk = 0; pk < pairs.size(); ++pk) {
      {
        const int i = pairs[pk].first, j = pairs[pk].second;
        check_stop(o.stop);
        progress.update(long(pk));
        EdgeReport e;
        IcpResult r = pair_icp(res.clouds, prior, j, i, o, e);  // source j onto target i
        const bool ring_neighbour = (j - i == 1) || (i == 0 && j == n - 1 && n > 2);
        e.loop_closure = !ring_neighbour;
        if (e.used) {
          const double rmse = std::max(r.inlier_rmse_m, o.icp_rmse_floor_m);
          const Eigen::Matrix<double, 6, 6> info = r.information / (rmse * rmse);
          graph.edges_.emplace_back(j + 1, i + 1, r.T_target_source.matrix(), info, false, 1.0);
        }
        res.edges.push_back(e);
      }
    }
    progress.finish();
    check_stop(o.stop);
    reg::GlobalOptimizationConvergenceCriteria crit;
    crit.max_iteration_ = o.max_iterations;
    // All edges are certain: false matches were rejected above against the priors,
    // so Open3D's line process (tuned for unscaled information) is not needed.
    reg::GlobalOptimizationOption option(o.icp.max_correspondence_m, 0.25, 1.0, 0);
    reg::GlobalOptimization(graph, reg::GlobalOptimizationLevenbergMarquardt(), crit, option);
    // Re-express relative to the base node (held fixed, but be exact).
    const Eigen::Matrix4d base_inv = Eigen::Matrix4d(graph.nodes_[0].pose_).inverse();
    for (int k = 0; k < n; ++k) {
      Iso3 T;
      T.matrix() = base_inv * Eigen::Matrix4d(graph.nodes_[k + 1].pose_);
      // Re-orthonormalise the rotation against accumulated round-off.
      Eigen::JacobiSVD<Mat3> svd(T.linear(), Eigen::ComputeFullU | Eigen::ComputeFullV);
      T.linear() = svd.matrixU() * svd.matrixV().transpose();
      res.T_base_camera[k] = T;
    }
  }
  for (int k = 0; k < n; ++k) {
    double dt = 0, dr = 0;
    pose_difference(res.T_base_camera[k], prior[k], dt, dr);
    res.correction_translation_m.push_back(dt);
    res.correction_rotation_rad.push_back(dr);
  }
  res.time_s = seconds_since(t0);
  return res;
}

std::string RegistrationResult::brief_report() const {
  int used = 0, loops = 0;
  double fit = 0, rmse = 0;
  for (const auto& e : edges) {
    if (!e.used) continue;
    ++used;
    loops += e.loop_closure;
    fit += e.fitness;
    rmse += e.inlier_rmse_m;
  }
  double max_dt = 0, max_dr = 0;
  for (size_t k = 0; k < correction_translation_m.size(); ++k) {
    max_dt = std::max(max_dt, correction_translation_m[k]);
    max_dr = std::max(max_dr, correction_rotation_rad[k]);
  }
  std::string s = fmt::format("registration ({}): {} frames, {} of {} ICP edges used ({} loop closures)",
                              to_string(method), T_base_camera.size(), used, edges.size(), loops);
  if (used > 0) s += fmt::format(", mean fitness {:.3f}, mean inlier RMSE {:.3f} mm", fit / used, rmse / used * 1e3);
  s += fmt::format("; largest pose correction {:.3f} mm / {:.3f} mrad; {:.2f} s", max_dt * 1e3, max_dr * 1e3, time_s);
  return s;
}

}  // namespace metrobot::scan
