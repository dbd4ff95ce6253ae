// TSDF fusion, fused cloud and object pose (Open3D, narrow headers; see fusion.hpp).
#include "metrobot/scan/fusion.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>

#include <fmt/format.h>
#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/pipelines/integration/ScalableTSDFVolume.h>
#include <Eigen/Eigenvalues>

#include "metrobot/core/error.hpp"
#include "metrobot/core/mesh_io.hpp"
#include "metrobot/core/progress.hpp"
#include "metrobot/scan/registration.hpp"
#include "registration_open3d.hpp"

namespace metrobot::scan {
namespace {

void require(bool ok, const std::string& field, const std::string& msg, double v) {
  if (!ok) throw InputError("", 0, field, msg, fmt::format("{}", v));
}

}  // namespace

void FusionOptions::validate() const {
  require(voxel_m > 0, "fusion.voxel_m", "must be > 0", voxel_m);
  require(truncation_m >= 2 * voxel_m, "fusion.truncation_m", "must be >= 2 voxels", truncation_m);
  require(volume_unit_resolution >= 4, "fusion.volume_unit_resolution", "must be >= 4", volume_unit_resolution);
  require(depth_sampling_stride >= 1, "fusion.depth_sampling_stride", "must be >= 1", depth_sampling_stride);
  require(edge_threshold_m >= 0, "fusion.edge_threshold_m", "must be >= 0", edge_threshold_m);
  require(edge_relative >= 0, "fusion.edge_relative", "must be >= 0", edge_relative);
  require(min_component_fraction >= 0 && min_component_fraction < 1, "fusion.min_component_fraction",
          "must be in [0, 1)", min_component_fraction);
  require(cloud_voxel_m >= 0, "fusion.cloud_voxel_m", "must be >= 0", cloud_voxel_m);
  require(cloud_outlier_neighbours >= 0, "fusion.cloud_outlier_neighbours", "must be >= 0", cloud_outlier_neighbours);
  require(cloud_outlier_std_ratio > 0, "fusion.cloud_outlier_std_ratio", "must be > 0", cloud_outlier_std_ratio);
}

DepthFrame drop_depth_edges(const DepthFrame& frame, const FusionOptions& o, long* dropped) {
  DepthFrame out = frame;
  long n = 0;
  if (o.edge_threshold_m > 0 || o.edge_relative > 0) {
    const int w = frame.intrinsics.width, h = frame.intrinsics.height;
    const auto& d = frame.depth_m;
    auto at = [&](int u, int v) { return d[size_t(v) * w + u]; };
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        const float z = at(u, v);
        if (z <= 0) continue;
        const double lim = o.edge_threshold_m + o.edge_relative * z;
        bool edge = false;
        const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
        for (int k = 0; k < 4 && !edge; ++k) {
          const int uu = u + du[k], vv = v + dv[k];
          if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
          const float zn = at(uu, vv);
          if (zn > 0 && std::abs(double(zn) - z) > lim) edge = true;
        }
        if (edge) {
          out.depth_m[size_t(v) * w + u] = 0;
          ++n;
        }
      }
    }
  }
  if (dropped) *dropped = n;
  return out;
}

TriMesh fuse_tsdf(const std::vector<DepthFrame>& frames, const std::vector<Iso3>& T_base_camera, const FusionOptions& o,
                  FusionResult* stats) {
  o.validate();
  quiet_open3d();
  MB_EXPECT(frames.size() == T_base_camera.size(),
            fmt::format("{} frames but {} poses", frames.size(), T_base_camera.size()));
  const auto t0 = std::chrono::steady_clock::now();
  open3d::pipelines::integration::ScalableTSDFVolume volume(
      o.voxel_m, o.truncation_m, open3d::pipelines::integration::TSDFVolumeColorType::NoColor, o.volume_unit_resolution,
      o.depth_sampling_stride);
  int integrated = 0;
  long pixels = 0, dropped_total = 0;
  Progress progress("fusion: TSDF integration", long(frames.size()), true, 2.0);
  for (size_t k = 0; k < frames.size(); ++k) {
    check_stop(o.stop);
    progress.update(long(k));
    long dropped = 0;
    const DepthFrame f = drop_depth_edges(frames[k], o, &dropped);
    dropped_total += dropped;
    long valid = 0;
    const auto rgbd = to_open3d_depth(f, k, &valid);
    if (valid == 0) continue;
    const Eigen::Matrix4d extrinsic = T_base_camera[k].inverse().matrix();  // T_camera_base
    volume.Integrate(*rgbd, to_open3d_intrinsic(f.intrinsics), extrinsic);
    ++integrated;
    pixels += valid;
  }
  progress.finish();
  if (integrated == 0) throw InputError("", 0, "frames", "no frame has a valid depth pixel: nothing to fuse");
  check_stop(o.stop);
  auto mesh = volume.ExtractTriangleMesh();
  if (o.min_component_fraction > 0 && !mesh->triangles_.empty()) {
    const TrianglePieces pieces = triangle_pieces(*mesh);
    const long largest = *std::max_element(pieces.triangles_per_piece.begin(), pieces.triangles_per_piece.end());
    std::vector<bool> remove(mesh->triangles_.size(), false);
    for (size_t t = 0; t < mesh->triangles_.size(); ++t)
      remove[t] = double(pieces.triangles_per_piece[size_t(pieces.piece_of_triangle[t])]) <
                  o.min_component_fraction * double(largest);
    mesh->RemoveTrianglesByMask(remove);
    mesh->RemoveUnreferencedVertices();
  }
  mesh->ComputeVertexNormals(true);
  TriMesh out;
  out.vertices_m.assign(mesh->vertices_.begin(), mesh->vertices_.end());
  out.triangles.reserve(mesh->triangles_.size());
  for (const Eigen::Vector3i& t : mesh->triangles_) out.triangles.push_back({t[0], t[1], t[2]});
  if (stats) {
    stats->mesh = out;
    stats->mesh_normals.assign(mesh->vertex_normals_.begin(), mesh->vertex_normals_.end());
    stats->frames_integrated = integrated;
    stats->pixels_integrated = pixels;
    stats->pixels_dropped_at_edges = dropped_total;
    stats->time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return out;
}

Cloud fuse_clouds(const std::vector<Cloud>& camera_clouds, const std::vector<Iso3>& T_base_camera,
                  const FusionOptions& o) {
  quiet_open3d();
  MB_EXPECT(camera_clouds.size() == T_base_camera.size(),
            fmt::format("{} clouds but {} poses", camera_clouds.size(), T_base_camera.size()));
  Cloud all;
  bool normals = true;
  for (size_t k = 0; k < camera_clouds.size(); ++k) {
    const Cloud c = transform_cloud(camera_clouds[k], T_base_camera[k]);
    all.points_m.insert(all.points_m.end(), c.points_m.begin(), c.points_m.end());
    normals = normals && c.normals.size() == c.points_m.size();
    all.normals.insert(all.normals.end(), c.normals.begin(), c.normals.end());
  }
  if (!normals) all.normals.clear();
  if (all.points_m.empty()) return all;
  auto pc = to_open3d(all);
  if (o.cloud_voxel_m > 0) pc = pc->VoxelDownSample(o.cloud_voxel_m);
  if (o.cloud_outlier_neighbours > 0 && pc->points_.size() > size_t(o.cloud_outlier_neighbours) + 1)
    pc = std::get<0>(pc->RemoveStatisticalOutliers(size_t(o.cloud_outlier_neighbours), o.cloud_outlier_std_ratio));
  return from_open3d(*pc);
}

FusionResult fuse(const std::vector<DepthFrame>& frames, const std::vector<Cloud>& camera_clouds,
                  const std::vector<Iso3>& T_base_camera, const FusionOptions& options) {
  FusionResult r;
  fuse_tsdf(frames, T_base_camera, options, &r);
  const double t_mesh = r.time_s;
  const auto t0 = std::chrono::steady_clock::now();
  check_stop(options.stop);
  r.cloud = fuse_clouds(camera_clouds, T_base_camera, options);
  r.time_s = t_mesh + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

ObjectPose object_pose_from_reference(const Cloud& reference_object, const Cloud& reconstruction,
                                      const Iso3& T_base_object_init, double max_correspondence_m) {
  ObjectPose p;
  p.method = "reference-icp";
  p.T_base_object = T_base_object_init;
  Vec3 c = Vec3::Zero();
  for (const Vec3& x : reconstruction.points_m) c += x;
  if (!reconstruction.points_m.empty()) p.centroid_m = c / double(reconstruction.points_m.size());
  if (reconstruction.normals.size() != reconstruction.points_m.size() || reconstruction.points_m.size() < 3) return p;
  IcpOptions o;
  o.max_correspondence_m = max_correspondence_m;
  o.coarse_factor = 3.0;
  o.max_iterations = 60;
  const IcpResult r = icp_point_to_plane(reference_object, reconstruction, T_base_object_init, o);
  p.T_base_object = r.T_target_source;
  p.fitness = r.fitness;
  p.inlier_rmse_m = r.inlier_rmse_m;
  return p;
}

ObjectPose object_pose_principal_axes(const Cloud& rec) {
  ObjectPose p;
  p.method = "principal-axes";
  if (rec.points_m.empty()) return p;
  Vec3 c = Vec3::Zero();
  for (const Vec3& x : rec.points_m) c += x;
  c /= double(rec.points_m.size());
  Mat3 C = Mat3::Zero();
  for (const Vec3& x : rec.points_m) C += (x - c) * (x - c).transpose();
  C /= double(rec.points_m.size());
  Eigen::SelfAdjointEigenSolver<Mat3> es(C);
  Mat3 R;
  for (int k = 0; k < 3; ++k) R.col(k) = es.eigenvectors().col(2 - k);  // descending spread
  if (R.determinant() < 0) R.col(2) = -R.col(2);
  p.centroid_m = c;
  p.T_base_object = Iso3::Identity();
  p.T_base_object.linear() = R;
  p.T_base_object.translation() = c;
  for (int k = 0; k < 3; ++k) p.extent_m[k] = 2.0 * std::sqrt(std::max(0.0, es.eigenvalues()[2 - k]));
  return p;
}

namespace {
/// Binary little-endian PLY, double coordinates, float normals (when there is one per vertex).
std::string binary_ply(const TriMesh& mesh, const std::vector<Vec3>& normals, const std::string& comment) {
  MeshWriteOptions o;
  o.binary = true;
  o.comments = {comment};
  if (normals.size() == mesh.vertices_m.size()) o.normals = normals;
  o.float_normals = true;
  return format_mesh(mesh, MeshFormat::Ply, o);
}
}  // namespace

std::string mesh_to_ply(const TriMesh& mesh, const std::vector<Vec3>& normals) {
  return binary_ply(mesh, normals, "metrobot scan reconstruction, metres, robot base frame");
}

std::string cloud_to_ply(const Cloud& cloud) {
  return binary_ply(TriMesh{cloud.points_m, {}}, cloud.normals, "metrobot scan fused cloud, metres, robot base frame");
}

Cloud sample_surface_points(const TriMesh& mesh, int count, Rng& rng) {
  Cloud out;
  if (mesh.triangles.empty() || count <= 0) return out;
  std::vector<double> cum(mesh.triangles.size());
  double total = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tr = mesh.triangles[t];
    const Vec3 a = mesh.vertices_m[size_t(tr[0])], b = mesh.vertices_m[size_t(tr[1])],
               c = mesh.vertices_m[size_t(tr[2])];
    total += 0.5 * (b - a).cross(c - a).norm();
    cum[t] = total;
  }
  if (total <= 0) return out;
  std::uniform_real_distribution<double> U(0.0, 1.0);
  out.points_m.reserve(size_t(count));
  out.normals.reserve(size_t(count));
  for (int i = 0; i < count; ++i) {
    const double r = U(rng) * total;
    const size_t t = size_t(std::lower_bound(cum.begin(), cum.end(), r) - cum.begin());
    const auto& tr = mesh.triangles[std::min(t, cum.size() - 1)];
    const Vec3 a = mesh.vertices_m[size_t(tr[0])], b = mesh.vertices_m[size_t(tr[1])],
               c = mesh.vertices_m[size_t(tr[2])];
    double u = U(rng), v = U(rng);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    out.points_m.push_back(a + u * (b - a) + v * (c - a));
    Vec3 n = (b - a).cross(c - a);
    const double len = n.norm();
    out.normals.push_back(len > 0 ? Vec3(n / len) : Vec3::UnitZ());
  }
  return out;
}

}  // namespace metrobot::scan
