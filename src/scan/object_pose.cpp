// Global registration of the reference object onto the reconstruction: no
// start pose needed (see fusion.hpp, object_pose_global). Open3D for the
// FPFH features and the k-d trees only; the RANSAC loop is ours so that its
// draws come from a seeded Rng in one thread (Open3D's RANSAC runs its draws
// in OpenMP threads: not reproducible run to run).
#include <algorithm>
#include <cmath>
#include <memory>

#include <fmt/format.h>
#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/Feature.h>

#include "metrobot/core/progress.hpp"
#include "metrobot/scan/fusion.hpp"
#include "metrobot/scan/registration.hpp"
#include "registration_open3d.hpp"

namespace reg = open3d::pipelines::registration;

namespace metrobot::scan {
namespace {

struct Features {
  std::shared_ptr<open3d::geometry::PointCloud> cloud;
  std::shared_ptr<reg::Feature> fpfh;
};

Features features(const Cloud& c, double voxel) {
  Features f;
  f.cloud = to_open3d(c)->VoxelDownSample(voxel);
  f.cloud->EstimateNormals(open3d::geometry::KDTreeSearchParamHybrid(2 * voxel, 30), false);
  // Outward normals (away from the centroid) on both clouds: FPFH depends on their sign.
  const Eigen::Vector3d centroid = f.cloud->GetCenter();
  f.cloud->OrientNormalsTowardsCameraLocation(centroid);
  for (auto& n : f.cloud->normals_) n = -n;
  f.fpfh = reg::ComputeFPFHFeature(*f.cloud, open3d::geometry::KDTreeSearchParamHybrid(5 * voxel, 100));
  return f;
}

std::vector<int> nearest_features(const reg::Feature& from, const reg::Feature& to) {
  open3d::geometry::KDTreeFlann tree(to);
  std::vector<int> idx(1), out(from.Num(), -1);
  std::vector<double> d2(1);
  for (size_t i = 0; i < from.Num(); ++i) {
    const Eigen::VectorXd q = from.data_.col(Eigen::Index(i));
    if (tree.SearchKNN(q, 1, idx, d2) > 0) out[i] = idx[0];
  }
  return out;
}

}  // namespace

ObjectPose object_pose_global(const Cloud& reference, const Cloud& reconstruction, const GlobalPoseOptions& o) {
  quiet_open3d();
  ObjectPose p;
  p.method = "global+icp";
  p.ok = false;
  Vec3 c = Vec3::Zero();
  for (const Vec3& x : reconstruction.points_m) c += x;
  if (!reconstruction.points_m.empty()) p.centroid_m = c / double(reconstruction.points_m.size());
  p.T_base_object = Iso3::Identity();
  if (reconstruction.points_m.size() < 10 || reconstruction.normals.size() != reconstruction.points_m.size()) {
    p.failure = "the reconstruction has too few points (or no normals) to register the reference";
    return p;
  }
  const Features src = features(reference, o.voxel_m), tgt = features(reconstruction, o.voxel_m);
  const std::vector<int> s2t = nearest_features(*src.fpfh, *tgt.fpfh), t2s = nearest_features(*tgt.fpfh, *src.fpfh);
  std::vector<std::pair<int, int>> corr;
  for (size_t i = 0; i < s2t.size(); ++i)
    if (s2t[i] >= 0 && t2s[size_t(s2t[i])] == int(i)) corr.emplace_back(int(i), s2t[i]);
  if (corr.size() < 30)  // too few mutual matches: keep the one-way ones
    for (size_t i = 0; i < s2t.size(); ++i)
      if (s2t[i] >= 0 && t2s[size_t(s2t[i])] != int(i)) corr.emplace_back(int(i), s2t[i]);
  if (corr.size() < 3) {
    p.failure = fmt::format("global registration: {} feature correspondences (need >= 3)", corr.size());
    return p;
  }
  const auto& S = src.cloud->points_;
  const auto& T = tgt.cloud->points_;
  const double inlier = 1.5 * o.voxel_m;
  Rng rng(o.seed);
  std::uniform_int_distribution<size_t> pick(0, corr.size() - 1);
  Iso3 best = Iso3::Identity();
  int best_count = -1;
  Progress progress("object pose: RANSAC on feature matches", o.ransac_iterations, true, 2.0);
  for (int it = 0; it < o.ransac_iterations; ++it) {
    if (it % 1000 == 0) {
      check_stop(o.stop);
      progress.update(it);
    }
    const auto& a = corr[pick(rng)];
    const auto& b = corr[pick(rng)];
    const auto& d = corr[pick(rng)];
    const std::pair<int, int>* tri[3] = {&a, &b, &d};
    bool similar = true;  // a rigid motion keeps the edge lengths
    for (int u = 0; u < 3 && similar; ++u)
      for (int v = u + 1; v < 3 && similar; ++v) {
        const double ls = (S[size_t(tri[u]->first)] - S[size_t(tri[v]->first)]).norm();
        const double lt = (T[size_t(tri[u]->second)] - T[size_t(tri[v]->second)]).norm();
        similar = ls > 2 * o.voxel_m && lt > 0.9 * ls && lt < ls / 0.9;
      }
    if (!similar) continue;
    std::vector<Vec3> ps, pt;
    for (const auto* q : tri) {
      ps.push_back(S[size_t(q->first)]);
      pt.push_back(T[size_t(q->second)]);
    }
    Iso3 H = Iso3::Identity();
    if (!fit_rigid(ps, pt, H)) continue;
    int count = 0;
    for (const auto& q : corr) count += (H * Vec3(S[size_t(q.first)]) - Vec3(T[size_t(q.second)])).norm() < inlier;
    if (count > best_count) {
      best_count = count;
      best = H;
    }
  }
  progress.finish();
  if (best_count < 3) {
    p.failure = fmt::format("global registration: no consistent hypothesis among {} correspondences", corr.size());
    return p;
  }
  {  // Refit on the hypothesis' inliers.
    std::vector<Vec3> ps, pt;
    for (const auto& q : corr)
      if ((best * Vec3(S[size_t(q.first)]) - Vec3(T[size_t(q.second)])).norm() < inlier) {
        ps.push_back(S[size_t(q.first)]);
        pt.push_back(T[size_t(q.second)]);
      }
    Iso3 H = best;
    if (ps.size() >= 3 && fit_rigid(ps, pt, H)) best = H;
  }
  ObjectPose icp = object_pose_from_reference(reference, reconstruction, best, o.max_correspondence_m);
  icp.method = p.method;
  icp.ok = icp.fitness >= o.min_fitness && icp.inlier_rmse_m <= o.max_correspondence_m / 2;
  if (!icp.ok)
    icp.failure = fmt::format(
        "the reference does not fit the reconstruction: ICP fitness {:.3f} (need >= {:.2f}), "
        "inlier RMSE {:.3f} mm (need <= {:.3f}) after global registration ({} of {} feature "
        "matches consistent)",
        icp.fitness, o.min_fitness, 1e3 * icp.inlier_rmse_m, 1e3 * o.max_correspondence_m / 2, best_count, corr.size());
  return icp;
}

}  // namespace metrobot::scan
