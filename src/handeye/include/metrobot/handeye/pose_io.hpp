#pragma once
// Pose CSV files for hand-eye calibration.
//
// Header exactly `x,y,z,qx,qy,qz,qw`, one row per pose: translation in metres,
// rotation as a Hamilton unit quaternion, scalar last. Robot files hold
// T_base_flange (flange in base), camera files T_camera_target (target in
// camera). A quaternion whose norm is off 1 by more than 1e-3 is an error;
// smaller deviations are normalised. NaN / empty cells are errors (a pose is
// observed whole or not listed). Every error names file, line and field.
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"
#include "metrobot/handeye/handeye.hpp"

namespace metrobot::handeye {

/// Tolerance on | |q| - 1 | before a quaternion is rejected.
inline constexpr double kQuaternionNormTolerance = 1e-3;

struct PoseFile {
  std::vector<Iso3> poses;
  std::vector<int> lines;  ///< 1-based source line of each pose
};

/// Parses CSV text (`source` names it in messages).
PoseFile parse_pose_csv(const std::string& text, const std::string& source);
PoseFile read_pose_csv(const std::string& path);
/// CSV text with the header above (17 significant digits).
std::string format_pose_csv(const std::vector<Iso3>& poses);

/// Reads both files and checks they have the same number of rows; an empty
/// path is an InputError naming its parameter (robot_csv, camera_csv).
PoseData read_pose_data(const std::string& robot_csv, const std::string& camera_csv);

}  // namespace metrobot::handeye
