#pragma once
// Private to the scan module: conversions to Open3D's types (never in public headers).
#include <memory>
#include <string>
#include <vector>

#include "metrobot/scan/types.hpp"

namespace open3d::geometry {
class PointCloud;
class RGBDImage;
class TriangleMesh;
}  // namespace open3d::geometry
namespace open3d::camera {
class PinholeCameraIntrinsic;
}

namespace metrobot::scan {

/// Open3D prints progress at Info level; keep it to errors (idempotent).
void quiet_open3d();
std::shared_ptr<open3d::geometry::PointCloud> to_open3d(const Cloud& c);
/// Normals are renormalised (Open3D's voxel downsampling averages them).
Cloud from_open3d(const open3d::geometry::PointCloud& pc);

/// A depth frame as Open3D's depth-only RGBD image for TSDF integration
/// (non-finite or non-positive depths become 0, a dummy colour image of the
/// same size) and its intrinsics; `valid` gets the count of usable pixels.
/// InputError naming frames[index].depth when the image does not match the intrinsics.
std::shared_ptr<open3d::geometry::RGBDImage> to_open3d_depth(const DepthFrame& frame, size_t index, long* valid,
                                                             const std::string& source = "");
open3d::camera::PinholeCameraIntrinsic to_open3d_intrinsic(const DepthIntrinsics& K);

/// Connected pieces of a triangle mesh (triangles sharing a vertex), by
/// union-find (Open3D's ClusterConnectedTriangles is several times slower):
/// the piece of every triangle, pieces numbered 0.., and their triangle counts.
struct TrianglePieces {
  std::vector<int> piece_of_triangle;
  std::vector<long> triangles_per_piece;
};
TrianglePieces triangle_pieces(const open3d::geometry::TriangleMesh& mesh);

}  // namespace metrobot::scan
