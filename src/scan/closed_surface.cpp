// Closed surface of an object on a support plane (see closed_surface.hpp).
// Open3D only here (UniformTSDFVolume: integration and marching cubes).
#include "metrobot/scan/closed_surface.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>

#include <fmt/format.h>

#include <open3d/geometry/TriangleMesh.h>
#include <open3d/pipelines/integration/UniformTSDFVolume.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/timing.hpp"
#include "metrobot/scan/fusion.hpp"
#include "registration_open3d.hpp"

namespace metrobot::scan {
namespace {

void require(bool ok, const char* field, const std::string& what, double value) {
  if (!ok) throw InputError("", 0, field, what, fmt::format("{}", value));
}

/// The grid: a cube of n^3 voxels of edge h in the support's frame (z along
/// the support normal, the plane at z = 0, the region's centre at x = y = 0).
struct Grid {
  int n = 0;
  double h = 0;
  Vec3 origin_local = Vec3::Zero();
  Iso3 T_base_local = Iso3::Identity();
  long size() const { return long(n) * n * n; }
  long index(int i, int j, int k) const { return (long(i) * n + j) * n + k; }
  double z_of(int k) const { return origin_local.z() + (k + 0.5) * h; }
};

Grid make_grid(const ClosedSurfaceOptions& o) {
  Grid g;
  g.h = o.voxel_m;
  const Vec3 nrm = o.support_normal.normalized();
  const Vec3 c = o.region_center_m - nrm * nrm.dot(o.region_center_m - o.support_point_m);
  g.T_base_local = look_frame(c, nrm, any_orthogonal(nrm));
  const double below = 2 * g.h;  // two voxels under the plane close the bottom
  const double length = std::max(2 * o.region_radius_m, o.region_height_m + below);
  g.n = int(std::ceil(length / g.h)) + 2;
  if (double(g.n) * g.n * g.n > double(o.max_voxels))
    throw InputError("", 0, "voxel_m",
                     fmt::format("a {:.3f} m region at {:.4f} m voxels needs {}^3 voxels, more than max_voxels = {}",
                                 length, g.h, g.n, o.max_voxels),
                     fmt::format("{}", g.h));
  g.origin_local = Vec3(-0.5 * g.n * g.h, -0.5 * g.n * g.h, -below);
  return g;
}

/// Integrates every frame; returns how many had a valid pixel.
int integrate(open3d::pipelines::integration::UniformTSDFVolume& volume, const Grid& g,
              const std::vector<DepthFrame>& frames, const std::vector<Iso3>& T_base_camera,
              const ClosedSurfaceOptions& o, const std::string& source) {
  FusionOptions edges;
  edges.edge_threshold_m = o.edge_threshold_m;
  edges.edge_relative = o.edge_relative;
  int integrated = 0;
  for (size_t f = 0; f < frames.size(); ++f) {
    long valid = 0;
    const auto rgbd = to_open3d_depth(drop_depth_edges(frames[f], edges), f, &valid, source);
    if (valid == 0) continue;
    volume.Integrate(*rgbd, to_open3d_intrinsic(frames[f].intrinsics),
                     (T_base_camera[f].inverse() * g.T_base_local).matrix());
    ++integrated;
  }
  return integrated;
}

enum : unsigned char { kFree = 0, kWall = 1, kOutside = 2 };

/// Walls (seen behind a surface, above the layer), dilated; then the flood
/// from the sides and the top. Returns the labels (kOutside or not).
std::vector<unsigned char> flood_outside(const std::vector<open3d::geometry::TSDFVoxel>& vox, const Grid& g,
                                         int k_layer, int dilation, double radius_m, double height_m,
                                         const std::string& source) {
  const int n = g.n;
  std::vector<unsigned char> s(size_t(g.size()), kFree);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = k_layer; k < n; ++k) {
        const auto& v = vox[size_t(g.index(i, j, k))];
        if (v.weight_ > 0 && v.tsdf_ < 0) s[size_t(g.index(i, j, k))] = kWall;
      }
  const int di[6] = {1, -1, 0, 0, 0, 0}, dj[6] = {0, 0, 1, -1, 0, 0}, dk[6] = {0, 0, 0, 0, 1, -1};
  for (int it = 0; it < dilation; ++it) {
    std::vector<unsigned char> next = s;
    for (int i = 1; i < n - 1; ++i)
      for (int j = 1; j < n - 1; ++j)
        for (int k = std::max(k_layer, 1); k < n - 1; ++k) {
          if (s[size_t(g.index(i, j, k))] != kWall) continue;
          for (int d = 0; d < 6; ++d)
            if (k + dk[d] >= k_layer) next[size_t(g.index(i + di[d], j + dj[d], k + dk[d]))] = kWall;
        }
    s.swap(next);
  }
  std::deque<long> queue;
  auto seed = [&](int i, int j, int k) {
    const long id = g.index(i, j, k);
    if (s[size_t(id)] == kWall)
      throw InputError(source, 0, "region_radius_m",
                       "the object reaches the side or the top of the region: give a larger region_radius_m "
                       "or region_height_m");
    if (s[size_t(id)] == kFree) {
      s[size_t(id)] = kOutside;
      queue.push_back(id);
    }
  };
  // Seeds: the grid's sides and top, and every voxel outside the region
  // (the grid is a cube, so it is wider than the region or taller).
  auto outside_region = [&](int i, int j, int k) {
    const double x = g.origin_local.x() + (i + 0.5) * g.h, y = g.origin_local.y() + (j + 0.5) * g.h;
    return std::abs(x) > radius_m || std::abs(y) > radius_m || g.z_of(k) > height_m;
  };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = k_layer; k < n; ++k)
        if (i == 0 || j == 0 || i == n - 1 || j == n - 1 || k == n - 1 || outside_region(i, j, k)) seed(i, j, k);
  while (!queue.empty()) {
    const long id = queue.front();
    queue.pop_front();
    const int i = int(id / (long(n) * n)), j = int((id / n) % n), k = int(id % n);
    for (int d = 0; d < 6; ++d) {
      const int a = i + di[d], b = j + dj[d], c = k + dk[d];
      if (a < 0 || b < 0 || c < k_layer || a >= n || b >= n || c >= n) continue;
      const long nid = g.index(a, b, c);
      if (s[size_t(nid)] == kFree) {
        s[size_t(nid)] = kOutside;
        queue.push_back(nid);
      }
    }
  }
  return s;
}

/// The field marching cubes sees: observed TSDF where seen, +-1 by the
/// labels elsewhere, the layer extruded from the slice above it, the plane
/// ramp below. Every weight set, so the surface is closed.
void fill_field(std::vector<open3d::geometry::TSDFVoxel>& vox, const std::vector<unsigned char>& s, const Grid& g,
                int k_layer, double truncation_m, ClosedSurfaceResult& r) {
  const int n = g.n;
  auto nonzero = [](double f) { return std::abs(f) < 1e-4 ? (f < 0 ? -1e-4 : 1e-4) : f; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      for (int k = k_layer; k < n; ++k) {
        auto& v = vox[size_t(g.index(i, j, k))];
        const bool inside = s[size_t(g.index(i, j, k))] != kOutside;
        if (inside) {
          ++r.voxels_inside;
          if (v.weight_ <= 0) ++r.voxels_inside_unobserved;
        }
        v.tsdf_ = float(nonzero(v.weight_ > 0 ? double(v.tsdf_) : (inside ? -1.0 : 1.0)));
        v.weight_ = 1.0f;
      }
      const double above = vox[size_t(g.index(i, j, k_layer))].tsdf_;
      for (int k = 0; k < k_layer; ++k) {
        auto& v = vox[size_t(g.index(i, j, k))];
        const double z = g.z_of(k), ramp = std::min(1.0, std::abs(z) / truncation_m);
        v.tsdf_ = float(nonzero(z < 0 ? ramp : std::max(above, -ramp)));
        v.weight_ = 1.0f;
      }
    }
}

/// The largest connected piece (triangles sharing vertices); unused vertices dropped.
TriMesh largest_piece(const open3d::geometry::TriangleMesh& m, const Iso3& T_base_local, int* removed) {
  const TrianglePieces pieces = triangle_pieces(m);
  const auto& count = pieces.triangles_per_piece;
  const int best = count.empty() ? -1 : int(std::max_element(count.begin(), count.end()) - count.begin());
  *removed = int(count.size()) - (best >= 0 ? 1 : 0);
  TriMesh out;
  std::vector<int> map(m.vertices_.size(), -1);
  for (size_t ti = 0; ti < m.triangles_.size(); ++ti) {
    if (pieces.piece_of_triangle[ti] != best) continue;
    const auto& t = m.triangles_[ti];
    std::array<int, 3> tri;
    for (int c = 0; c < 3; ++c) {
      int& id = map[size_t(t[c])];
      if (id < 0) {
        id = int(out.vertices_m.size());
        out.vertices_m.push_back(T_base_local * m.vertices_[size_t(t[c])]);
      }
      tri[c] = id;
    }
    out.triangles.push_back(tri);
  }
  return out;
}

}  // namespace

void ClosedSurfaceOptions::validate() const {
  require(support_point_m.allFinite(), "support_point_m", "must be finite (m)", support_point_m.norm());
  require(support_normal.allFinite() && std::abs(support_normal.norm() - 1) < 1e-6, "support_normal",
          "must be a unit vector", support_normal.norm());
  require(region_center_m.allFinite(), "region_center_m", "must be finite (m)", region_center_m.norm());
  require(std::isfinite(voxel_m) && voxel_m > 0, "voxel_m", "must be positive (m)", voxel_m);
  require(std::isfinite(region_radius_m) && region_radius_m > 4 * voxel_m, "region_radius_m",
          "must exceed four voxels (m)", region_radius_m);
  require(std::isfinite(region_height_m) && region_height_m > 4 * voxel_m, "region_height_m",
          "must exceed four voxels (m)", region_height_m);
  require(std::isfinite(truncation_m) && truncation_m >= voxel_m, "truncation_m", "must be at least one voxel (m)",
          truncation_m);
  require(std::isfinite(seal_m) && seal_m >= 0, "seal_m", "must be non-negative (m)", seal_m);
  require(std::isfinite(support_layer_m) && support_layer_m >= 0 && support_layer_m < region_height_m,
          "support_layer_m", "must be non-negative and below region_height_m (m)", support_layer_m);
  require(std::isfinite(edge_threshold_m) && edge_threshold_m >= 0, "edge_threshold_m", "must be non-negative (m)",
          edge_threshold_m);
  require(std::isfinite(edge_relative) && edge_relative >= 0, "edge_relative", "must be non-negative", edge_relative);
  require(max_voxels > 0, "max_voxels", "must be positive", double(max_voxels));
}

ClosedSurfaceResult closed_surface(const std::vector<DepthFrame>& frames, const std::vector<Iso3>& T_base_camera,
                                   const ClosedSurfaceOptions& o, const std::string& source) {
  o.validate();
  MB_EXPECT(frames.size() == T_base_camera.size(),
            fmt::format("{} frames but {} poses", frames.size(), T_base_camera.size()));
  quiet_open3d();
  const auto t0 = std::chrono::steady_clock::now();
  ClosedSurfaceResult r;
  const Grid g = make_grid(o);
  r.grid_resolution = g.n;
  open3d::pipelines::integration::UniformTSDFVolume volume(
      g.n * g.h, g.n, o.truncation_m, open3d::pipelines::integration::TSDFVolumeColorType::NoColor, g.origin_local);
  r.frames_integrated = integrate(volume, g, frames, T_base_camera, o, source);
  if (r.frames_integrated == 0) throw InputError(source, 0, "frames", "no frame has a valid depth pixel");
  int k_layer = 0;
  while (k_layer < g.n && g.z_of(k_layer) < o.support_layer_m) ++k_layer;
  const auto labels = flood_outside(volume.voxels_, g, k_layer, int(std::lround(o.seal_m / g.h)), o.region_radius_m,
                                    o.region_height_m, source);
  fill_field(volume.voxels_, labels, g, k_layer, o.truncation_m, r);
  if (r.voxels_inside == 0)
    throw InputError(source, 0, "frames", "nothing is enclosed: the frames do not see an object in the region");
  const auto mesh = volume.ExtractTriangleMesh();
  r.mesh = largest_piece(*mesh, g.T_base_local, &r.pieces_removed);
  if (enclosed_volume(r.mesh) < 0)
    for (auto& t : r.mesh.triangles) std::swap(t[1], t[2]);
  r.volume_m3 = enclosed_volume(r.mesh);
  for (const auto& t : r.mesh.triangles) {
    const Vec3 &a = r.mesh.vertices_m[size_t(t[0])], &b = r.mesh.vertices_m[size_t(t[1])],
               &c = r.mesh.vertices_m[size_t(t[2])];
    r.area_m2 += 0.5 * (b - a).cross(c - a).norm();
  }
  r.time_s = seconds_since(t0);
  return r;
}

}  // namespace metrobot::scan
