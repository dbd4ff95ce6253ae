// Conversions between the scan module's own types and Open3D's (private).
#include <open3d/geometry/PointCloud.h>
#include <open3d/utility/Logging.h>

#include "registration_open3d.hpp"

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

}  // namespace metrobot::scan
