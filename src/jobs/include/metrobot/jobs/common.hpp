#pragma once
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"

#include "metrobot/robot/robot_model.hpp"

namespace metrobot::jobs {

/// Locates a shipped data file (e.g. "robots/panda.urdf"): $METROBOT_DATA_DIR,
/// then the source tree's data/, then the installed share/metrobot/.
std::string find_data_file(const std::string& relative);

/// Resolves a robot argument: a path to a URDF, or a shipped name ("panda", "ur10e").
std::string resolve_robot(const std::string& arg);

/// A pose given on the command line, one convention for every flag: 6 numbers
/// x,y,z,roll,pitch,yaw (m, rad; fixed-axis roll-pitch-yaw as in URDF) or 7
/// numbers x,y,z,qx,qy,qz,qw (m; Hamilton unit quaternion, scalar last, as in
/// the pose CSVs). InputError naming `flag` on anything else (NaN/inf, a
/// quaternion that is not unit, another count).
Iso3 parse_pose_arg(const std::string& text, const std::string& flag);
inline constexpr const char* kPoseArgHelp =
    "x,y,z,roll,pitch,yaw (m, rad) or x,y,z,qx,qy,qz,qw (m, unit quaternion scalar last)";

struct RobotInputs {
  RobotModel robot;
  KinematicChain chain;
  std::vector<Vec3> markers;
  std::string robot_path, tool_link, markers_path;
};
/// Loads URDF, chain and markers (InputError on any problem; nothing written).
RobotInputs load_robot(const std::string& urdf, const std::string& tool_link, const std::string& markers_yaml);

/// Output files staged in memory and written (each atomically) only once
/// everything has been computed, so bad input never leaves partial output.
class OutputSet {
 public:
  explicit OutputSet(std::string dir);
  void add(const std::string& name, std::string content);
  void commit() const;  ///< creates the directory and writes every file
  const std::string& dir() const { return dir_; }
  std::string path(const std::string& name) const;

 private:
  std::string dir_;
  std::vector<std::pair<std::string, std::string>> files_;
};

std::string version_string();

/// Field -> flag names of a command's options.
using FlagNames = std::vector<std::pair<std::string, std::string>>;
/// Runs `f` (a library call) and returns what it returns; an InputError
/// naming one of the fields in `names` is re-issued under the flag the user typed.
template <class F>
decltype(auto) with_flag_names(F&& f, const FlagNames& names) {
  try {
    return std::forward<F>(f)();
  } catch (const InputError& e) {
    for (const auto& [field, flag] : names)
      if (e.field() == field) throw InputError(e.file(), e.line(), flag, e.message(), e.value());
    throw;
  }
}

}  // namespace metrobot::jobs
