// Conversions between the scan module's own types and Open3D's (private).
#include <cmath>

#include <fmt/format.h>
#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/utility/Logging.h>

#include "registration_open3d.hpp"

#include "metrobot/core/error.hpp"

namespace metrobot::scan {

void quiet_open3d() {
  static const bool once = [] {
    open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);
    return true;
  }();
  (void)once;
}

std::shared_ptr<open3d::geometry::PointCloud> to_open3d(const Cloud& c) {
  auto pc = std::make_shared<open3d::geometry::PointCloud>();
  pc->points_.assign(c.points_m.begin(), c.points_m.end());
  if (c.normals.size() == c.points_m.size()) pc->normals_.assign(c.normals.begin(), c.normals.end());
  return pc;
}

Cloud from_open3d(const open3d::geometry::PointCloud& pc) {
  Cloud c;
  c.points_m.assign(pc.points_.begin(), pc.points_.end());
  if (pc.normals_.size() == pc.points_.size()) {
    c.normals.reserve(pc.normals_.size());
    for (const Eigen::Vector3d& n : pc.normals_) {
      const double len = n.norm();
      c.normals.push_back(len > 0 ? Eigen::Vector3d(n / len) : n);
    }
  }
  return c;
}

std::shared_ptr<open3d::geometry::RGBDImage> to_open3d_depth(const DepthFrame& f, size_t index, long* valid,
                                                             const std::string& source) {
  const auto& K = f.intrinsics;
  if (K.width <= 0 || K.height <= 0 || f.depth_m.size() != size_t(K.width) * size_t(K.height))
    throw InputError(source, 0, fmt::format("frames[{}].depth", index), "image size does not match the intrinsics");
  auto rgbd = std::make_shared<open3d::geometry::RGBDImage>();
  rgbd->depth_.Prepare(K.width, K.height, 1, 4);
  long n = 0;
  float* dst = rgbd->depth_.PointerAs<float>();
  for (size_t i = 0; i < f.depth_m.size(); ++i) {
    const float z = f.depth_m[i];
    const bool ok = std::isfinite(z) && z > 0;
    dst[i] = ok ? z : 0.0f;
    n += ok;
  }
  // Open3D only reads the colour image when the volume has colour; give it a matching dummy.
  rgbd->color_.Prepare(K.width, K.height, 1, 4);
  *valid = n;
  return rgbd;
}

open3d::camera::PinholeCameraIntrinsic to_open3d_intrinsic(const DepthIntrinsics& K) {
  return open3d::camera::PinholeCameraIntrinsic(K.width, K.height, K.fx, K.fy, K.cx, K.cy);
}

TrianglePieces triangle_pieces(const open3d::geometry::TriangleMesh& m) {
  std::vector<int> parent(m.vertices_.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = int(i);
  auto find = [&](int x) {
    while (parent[size_t(x)] != x) {
      parent[size_t(x)] = parent[size_t(parent[size_t(x)])];
      x = parent[size_t(x)];
    }
    return x;
  };
  for (const Eigen::Vector3i& t : m.triangles_) {
    const int a = find(t[0]);
    for (int k = 1; k < 3; ++k) {
      const int b = find(t[k]);
      if (a != b) parent[size_t(b)] = a;
    }
  }
  TrianglePieces out;
  std::vector<int> number(parent.size(), -1);
  for (const Eigen::Vector3i& t : m.triangles_) {
    int& id = number[size_t(find(t[0]))];
    if (id < 0) {
      id = int(out.triangles_per_piece.size());
      out.triangles_per_piece.push_back(0);
    }
    out.piece_of_triangle.push_back(id);
    ++out.triangles_per_piece[size_t(id)];
  }
  return out;
}

}  // namespace metrobot::scan
