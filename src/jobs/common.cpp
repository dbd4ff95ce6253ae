#include "metrobot/jobs/common.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/suggest.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "metrobot/pipelines/plan_summary.hpp"

namespace fs = std::filesystem;

namespace metrobot::jobs {

std::string find_data_file(const std::string& rel) {
  std::vector<std::string> roots;
  if (const char* env = std::getenv("METROBOT_DATA_DIR")) roots.push_back(env);
  roots.push_back(METROBOT_SOURCE_DATA_DIR);
  roots.push_back(METROBOT_INSTALL_DATA_DIR);
  for (const auto& r : roots) {
    fs::path p = fs::path(r) / rel;
    if (fs::exists(p)) return p.string();
  }
  throw InputError("", 0, "data", "shipped data file not found (set METROBOT_DATA_DIR)", rel);
}

std::vector<std::string> shipped_robots() {
  std::vector<std::string> names;
  std::vector<std::string> roots;
  if (const char* env = std::getenv("METROBOT_DATA_DIR")) roots.push_back(env);
  roots.push_back(METROBOT_SOURCE_DATA_DIR);
  roots.push_back(METROBOT_INSTALL_DATA_DIR);
  for (const auto& r : roots) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(fs::path(r) / "robots", ec))
      if (e.path().extension() == ".urdf") names.push_back(e.path().stem().string());
    if (!names.empty()) break;  // the first data root that has robots, as find_data_file
  }
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  return names;
}

std::string resolve_robot(const std::string& arg) {
  if (arg.find('/') == std::string::npos && arg.find('.') == std::string::npos) {
    std::error_code ec;
    if (fs::is_regular_file(arg, ec)) return arg;  // a local URDF file without an extension
    const auto names = shipped_robots();
    if (std::find(names.begin(), names.end(), arg) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw InputError("", 0, "robot",
                       fmt::format("unknown robot '{}'{} (shipped: {}) and no such file", arg, did_you_mean(arg, names),
                                   list.empty() ? "none found" : list),
                       arg);
    }
    return find_data_file("robots/" + arg + ".urdf");
  }
  return arg;
}

Iso3 parse_pose_arg(const std::string& text, const std::string& flag) {
  std::vector<double> v;
  size_t at = 0;
  while (at <= text.size()) {
    const size_t comma = std::min(text.find(',', at), text.size());
    const std::string tok = text.substr(at, comma - at);
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (tok.empty() || *end != '\0') throw InputError("", 0, flag, std::string("expected ") + kPoseArgHelp, text);
    if (!std::isfinite(x)) throw InputError("", 0, flag, "values must be finite (no nan/inf)", text);
    v.push_back(x);
    at = comma + 1;
  }
  if (v.size() == 6) return make_transform(Vec3(v[0], v[1], v[2]), Vec3(v[3], v[4], v[5]));
  if (v.size() != 7)
    throw InputError("", 0, flag, fmt::format("expected 6 or 7 numbers, got {}: {}", v.size(), kPoseArgHelp), text);
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-3)
    throw InputError("", 0, flag,
                     fmt::format("the quaternion is not unit (norm {:.4f}); written scalar first? the order is "
                                 "qx,qy,qz,qw",
                                 q.norm()),
                     text);
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(v[0], v[1], v[2]);
  T.linear() = q.normalized().toRotationMatrix();
  return T;
}

RobotInputs load_robot(const std::string& urdf, const std::string& tool_link, const std::string& markers_yaml) {
  const std::string path = resolve_robot(urdf);
  RobotModel robot = RobotModel::from_urdf_file(path);
  const std::string tip = tool_link.empty() ? with_flag_names([&] { return pipelines::default_tool_link(robot); },
                                                              {{"tool_link", "--tool-link"}})
                                            : tool_link;
  KinematicChain chain = robot.chain(tip, "", "--tool-link");
  std::vector<Vec3> markers;
  if (!markers_yaml.empty()) markers = read_point_list_yaml(markers_yaml, "markers");
  return {std::move(robot), std::move(chain), std::move(markers), path, tip, markers_yaml};
}

OutputSet::OutputSet(std::string dir) : dir_(std::move(dir)) {
  if (dir_.empty()) throw InputError("", 0, "--output", "an output directory is required");
  std::error_code ec;
  if (fs::exists(dir_, ec) && !fs::is_directory(dir_, ec))
    throw InputError("", 0, "--output", "exists and is not a directory", dir_);
}

void OutputSet::add(const std::string& name, std::string content) { files_.emplace_back(name, std::move(content)); }

std::string OutputSet::path(const std::string& name) const { return (fs::path(dir_) / name).string(); }

void OutputSet::commit() const {
  ensure_directory(dir_, "--output");
  for (const auto& [name, content] : files_) write_file_atomic(path(name), content);
}

std::string version_string() { return "metrobot 0.1.0"; }

}  // namespace metrobot::jobs
