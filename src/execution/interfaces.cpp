#include "metrobot/execution/device.hpp"
#include "metrobot/execution/driver.hpp"

#include <algorithm>

namespace metrobot::exec {

std::vector<Eigen::VectorXd> remaining_path(const std::vector<Eigen::VectorXd>& path, const Eigen::VectorXd& q,
                                            double tolerance) {
  if (path.empty() || path.front().size() != q.size()) return {};
  if ((path.front() - q).cwiseAbs().maxCoeff() <= tolerance) return path;
  // The last segment the arm lies on (joint space, max norm).
  for (size_t k = path.size() - 1; k >= 1; --k) {
    const Eigen::VectorXd d = path[k] - path[k - 1];
    const double len2 = d.squaredNorm();
    const double t = len2 > 0 ? std::clamp((q - path[k - 1]).dot(d) / len2, 0.0, 1.0) : 0.0;
    if ((path[k - 1] + t * d - q).cwiseAbs().maxCoeff() <= tolerance) {
      std::vector<Eigen::VectorXd> rest = {q};
      rest.insert(rest.end(), path.begin() + long(k), path.end());
      return rest;
    }
  }
  return {};
}

const char* to_string(MoveStatus s) {
  switch (s) {
    case MoveStatus::Reached:
      return "reached";
    case MoveStatus::ProtectiveStop:
      return "protective stop";
    case MoveStatus::Timeout:
      return "timeout";
    case MoveStatus::Stopped:
      return "stopped";
    case MoveStatus::Error:
      return "error";
  }
  return "unknown";
}

const char* to_string(MeasureStatus s) {
  switch (s) {
    case MeasureStatus::Ok:
      return "ok";
    case MeasureStatus::Failed:
      return "failed";
    case MeasureStatus::Timeout:
      return "timeout";
    case MeasureStatus::Lost:
      return "lost";
  }
  return "unknown";
}

}  // namespace metrobot::exec
