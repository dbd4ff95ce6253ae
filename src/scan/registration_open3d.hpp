#pragma once
// Private to the scan module: conversions to Open3D's types (never in public headers).
#include <memory>

#include "metrobot/scan/types.hpp"

namespace open3d::geometry {
class PointCloud;
}

namespace metrobot::scan {

/// Open3D prints progress at Info level; keep it to errors (idempotent).
void quiet_open3d();
std::shared_ptr<open3d::geometry::PointCloud> to_open3d(const Cloud& c);
/// Normals are renormalised (Open3D's voxel downsampling averages them).
Cloud from_open3d(const open3d::geometry::PointCloud& pc);

}  // namespace metrobot::scan
