#include "metrobot/pipelines/scan_config.hpp"

#include <array>
#include <filesystem>
#include <map>
#include <sstream>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/suggest.hpp"
#include "metrobot/handeye/handeye.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::pipelines {
namespace {

constexpr std::array<std::pair<ScanTrajectory, const char*>, 2> kTrajectories = {
    {{ScanTrajectory::Ring, "ring"}, {ScanTrajectory::HalfSphere, "half-sphere"}}};
constexpr std::array<std::pair<ScanPlacement, const char*>, 2> kPlacements = {
    {{ScanPlacement::Runner, "runner"}, {ScanPlacement::Direct, "direct"}}};

template <class E, size_t N>
E from_names(const std::array<std::pair<E, const char*>, N>& names, const std::string& s, const std::string& field) {
  std::vector<std::string> all;
  for (const auto& [v, n] : names) {
    if (s == n) return v;
    all.emplace_back(n);
  }
  throw InputError("", 0, field, fmt::format("expected {}{}", fmt::join(all, " or "), did_you_mean(s, all)), s);
}
template <class E, size_t N>
const char* name_of(const std::array<std::pair<E, const char*>, N>& names, E e) {
  for (const auto& [v, n] : names)
    if (v == e) return n;
  return "?";
}

// The line of `section.key` in the document (0 when absent).
int line_of(const YAML::Node& root, const std::string& field) {
  const size_t dot = field.find('.');
  if (!root || !root.IsMap()) return 0;
  const YAML::Node s = root[field.substr(0, dot)];
  if (!s) return 0;
  if (dot == std::string::npos) return s.Mark().line + 1;
  if (!s.IsMap()) return s.Mark().line + 1;
  const YAML::Node k = s[field.substr(dot + 1)];
  return k ? k.Mark().line + 1 : s.Mark().line + 1;
}

json pose_list(const Vec3& xyz, const Vec3& rpy) { return {xyz.x(), xyz.y(), xyz.z(), rpy.x(), rpy.y(), rpy.z()}; }

}  // namespace

const char* to_string(ScanTrajectory t) { return name_of(kTrajectories, t); }
const char* to_string(ScanPlacement p) { return name_of(kPlacements, p); }
ScanTrajectory scan_trajectory_from_string(const std::string& name, const std::string& field) {
  return from_names(kTrajectories, name, field);
}
ScanPlacement scan_placement_from_string(const std::string& name, const std::string& field) {
  return from_names(kPlacements, name, field);
}

ScanRunConfig ScanRunConfig::from_yaml_node(const YAML::Node& root, const std::string& path) {
  ScanRunConfig c;
  c.source = path;
  c.id = fs::path(path).stem().string();
  // The processing options name their own fields: give the YAML key the user typed.
  static const std::map<std::string, std::string> yaml_key = {
      {"registration.preprocess.voxel_m", "reconstruction.voxel_m"},
      {"registration.icp.max_correspondence_m", "reconstruction.icp_max_correspondence_m"},
      {"registration.icp.tukey_k_m", "reconstruction.tukey_k_m"},
      {"fusion.voxel_m", "reconstruction.tsdf_voxel_m"},
      {"fusion.truncation_m", "reconstruction.tsdf_truncation_m"},
      {"registration.prior_sigma_translation_m", "reconstruction.prior_sigma_translation_m"},
      {"registration.prior_sigma_rotation_rad", "reconstruction.prior_sigma_rotation_rad"}};
  try {
    c = config::read_config<ScanRunConfig>(root, path, c);
    const YAML::Node r = root && root.IsMap() ? root["reconstruction"] : YAML::Node();
    c.priors_given = r && r.IsMap() && (r["prior_sigma_translation_m"] || r["prior_sigma_rotation_rad"]);
    // Relative robot paths: relative to the configuration file first, then to
    // the working directory; kept absolute (the resume check compares them).
    for (std::string* p : {&c.robot, &c.true_robot})
      if (!p->empty() && (p->find('/') != std::string::npos || p->find('.') != std::string::npos)) {
        const fs::path by_config = fs::path(path).parent_path() / *p;
        if (fs::path(*p).is_relative() && fs::exists(by_config))
          *p = fs::weakly_canonical(by_config).string();
        else if (fs::exists(*p))
          *p = fs::weakly_canonical(*p).string();
      }
    c.validate();
  } catch (const InputError& e) {
    if (!e.file().empty()) throw;
    const auto k = yaml_key.find(e.field());
    const std::string field = k == yaml_key.end() ? e.field() : k->second;
    throw InputError(path, line_of(root, field), field, e.message(), e.value());
  }
  c.reconstruction.seed = c.seed;
  return c;
}

void ScanRunConfig::validate() const {
  auto bad = [](const std::string& f, const std::string& m, double v) {
    throw InputError("", 0, f, m, fmt::format("{}", v));
  };
  if (object_size_m < 0) bad("object.size_m", "must be >= 0", object_size_m);
  if (min_range_m <= 0) bad("camera.min_range_m", "must be > 0", min_range_m);
  if (radius_m <= 0) bad("trajectory.radius", "must be > 0", radius_m);
  if (count < 2) bad("trajectory.count", "must be >= 2", count);
  if (handeye_error_translation_m < 0) bad("handeye.error_translation_m", "must be >= 0", handeye_error_translation_m);
  if (handeye_error_rotation_rad < 0) bad("handeye.error_rotation_rad", "must be >= 0", handeye_error_rotation_rad);
  if (calibration_azimuths < 3) bad("handeye.calibration_azimuths", "must be >= 3", calibration_azimuths);
  if (calibration_latitudes_rad.empty())
    throw InputError("", 0, "handeye.calibration_latitudes", "needs at least one latitude (rad)");
  for (double l : calibration_latitudes_rad)
    if (!(l > 0 && l <= M_PI / 2)) bad("handeye.calibration_latitudes", "latitudes must be in (0, pi/2] rad", l);
  if (calibration_rolls_rad.empty())
    throw InputError("", 0, "handeye.calibration_rolls", "needs at least one roll (0: none)");
  for (double v : calibration_rolls_rad)
    if (!(std::abs(v) <= M_PI)) bad("handeye.calibration_rolls", "rolls must be in [-pi, pi] rad", v);
  if (!(calibration_tilt_rad >= 0 && calibration_tilt_rad < 0.7))
    bad("handeye.calibration_tilt", "must be in [0, 0.7) rad (the target must stay in view)", calibration_tilt_rad);
  if (!(calibration_radius_m > 0)) bad("handeye.calibration_radius_m", "must be > 0", calibration_radius_m);
  if (!true_robot.empty() && placement != ScanPlacement::Runner)
    throw InputError("", 0, "robot.true_urdf", "needs placement: runner (direct placement has no kinematics)",
                     true_robot);
  if (time_scale <= 0) bad("robot.time_scale", "must be > 0", time_scale);
  if (!(robot_sigma_translation_m >= 0 && std::isfinite(robot_sigma_translation_m)))
    bad("robot.sigma_translation_m", "must be >= 0 m (per axis at the flange)", robot_sigma_translation_m);
  if (!(robot_sigma_rotation_rad >= 0 && std::isfinite(robot_sigma_rotation_rad)))
    bad("robot.sigma_rotation_rad", "must be >= 0 rad (per axis at the flange)", robot_sigma_rotation_rad);
  if (!(model_error_m == -1 || (model_error_m >= 0 && std::isfinite(model_error_m))))
    bad("robot.model_error_m", "must be >= 0 m (or -1: from calibration.json, else a nominal model's)", model_error_m);
  if (evaluation_samples < 1000) bad("evaluation.samples", "must be >= 1000", evaluation_samples);
  reconstruction.validate();
}

json ScanRunConfig::to_json() const {
  return {{"id", id},
          {"seed", seed},
          {"object", {{"mesh", object}, {"size_m", object_size_m}, {"pose", pose_list(object_xyz, object_rpy)}}},
          {"camera",
           {{"model", camera}, {"min_range_m", min_range_m}, {"max_range_m", max_range_m}, {"noise", camera_noise}}},
          {"trajectory",
           {{"type", to_string(trajectory)},
            {"latitude", latitude_rad},
            {"latitudes", latitudes_rad},
            {"radius", radius_m},
            {"count", count}}},
          {"handeye",
           {{"truth", pose_list(handeye_xyz, handeye_rpy)},
            {"error_translation_m", handeye_error_translation_m},
            {"error_rotation_rad", handeye_error_rotation_rad},
            {"calibrate", calibrate},
            {"method", handeye::to_string(handeye_method)},
            {"calibration_azimuths", calibration_azimuths},
            {"calibration_latitudes", calibration_latitudes_rad},
            {"calibration_rolls", calibration_rolls_rad},
            {"calibration_tilt", calibration_tilt_rad},
            {"calibration_radius_m", calibration_radius_m}}},
          {"robot",
           {{"urdf", robot},
            {"true_urdf", true_robot},
            {"placement", to_string(placement)},
            {"sigma_translation_m", robot_sigma_translation_m},
            {"sigma_rotation_rad", robot_sigma_rotation_rad},
            {"model_error_m", model_error_m},
            {"time_scale", time_scale}}},
          {"reconstruction", reconstruction.to_json()},
          {"noise_floor", noise_floor},
          {"evaluation", {{"samples", evaluation_samples}}}};
}

std::string ScanRunConfig::to_yaml() const {
  return "# metrobot scan run: effective configuration (defaults live in the C++ ScanRunConfig)\n" +
         config::write_config(*this);
}

}  // namespace metrobot::pipelines
