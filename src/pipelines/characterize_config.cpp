#include "metrobot/pipelines/characterize_config.hpp"

#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/yaml_node.hpp"

namespace fs = std::filesystem;

namespace metrobot::pipelines {

std::string to_string(AcousticProbe p) { return config::enum_to_string(p); }
AcousticProbe acoustic_probe_from_string(const std::string& name, const std::string& field) {
  return config::enum_from_string<AcousticProbe>(name, field);
}

namespace {

/// A path written in the file, relative to its folder; names without a
/// folder or extension (a shipped robot such as `panda`) stay as they are.
std::string relative_to(const std::string& file, const std::string& p) {
  if (p.empty() || fs::path(p).is_absolute()) return p;
  const fs::path candidate = fs::path(file).parent_path() / p;
  if (fs::exists(candidate)) return candidate.lexically_normal().string();
  return p;
}

void need_finite(const std::string& field, double v, bool positive) {
  if (!std::isfinite(v) || (positive ? v <= 0 : v < 0))
    throw InputError("", 0, field, positive ? "must be positive" : "must be >= 0", fmt::format("{}", v));
}

}  // namespace

void CharacterizeConfig::validate() const {
  if (object_pose.size() != 6) throw InputError("", 0, "object.pose", "expected [x, y, z, roll, pitch, yaw]");
  for (double v : object_pose)
    if (!std::isfinite(v)) throw InputError("", 0, "object.pose", "must be finite", fmt::format("{}", v));
  if (!axis_point.empty() && axis_point.size() != 3)
    throw InputError("", 0, "turntable.axis_point", "expected [x, y, z] (m)");
  for (double v : axis_point)
    if (!std::isfinite(v)) throw InputError("", 0, "turntable.axis_point", "must be finite", fmt::format("{}", v));
  if (axis.size() != 3 || !Vec3(axis[0], axis[1], axis[2]).allFinite() ||
      std::abs(Vec3(axis[0], axis[1], axis[2]).norm() - 1) > 1e-6)
    throw InputError("", 0, "turntable.axis", "expected a unit vector [x, y, z]");
  for (const auto* list : {&angles_deg, &candidates_deg})
    for (double a : *list)
      if (!std::isfinite(a) || std::abs(a) > 360)
        throw InputError("", 0, list == &angles_deg ? "turntable.angles_deg" : "turntable.candidates_deg",
                         "angles are degrees in [-360, 360]", fmt::format("{}", a));
  if (!angles_deg.empty() && angles_deg.front() != 0)
    throw InputError("", 0, "turntable.angles_deg", "the first set-up is angle 0 (the frame of every output)",
                     fmt::format("{}", angles_deg.front()));
  if (angles_deg.empty() && candidates_deg.empty())
    throw InputError("", 0, "turntable.candidates_deg", "give angles_deg or at least one candidate");
  need_finite("turntable.angle_sigma_deg", angle_sigma_deg, false);
  need_finite("acoustics.distance_m", distance_m, true);
  need_finite("acoustics.resolution_m", resolution_m, true);
  need_finite("acoustics.sigma_position_m", sigma_position_m, false);
  need_finite("acoustics.sigma_measure", sigma_measure, false);
  need_finite("acoustics.sound_speed_m_s", sound_speed_m_s, true);
  need_finite("acoustics.density_kg_m3", density_kg_m3, true);
  need_finite("acoustics.safety_distance_m", safety_distance_m, false);
  need_finite("scan.resolution_m", scan_resolution_m, true);
  if (safety_distance_m >= distance_m)
    throw InputError(
        "", 0, "acoustics.safety_distance_m",
        fmt::format("must be smaller than acoustics.distance_m ({} m): the probe works between them", distance_m),
        fmt::format("{}", safety_distance_m));
  (void)acoustics::parse_frequency_list(frequencies, "acoustics.frequencies");
  (void)acoustics::parse_element_kind(elements, "acoustics.elements");
  (void)acoustics::parse_regularisation(regularisation, "acoustics.regularisation");
  if (!sources.empty()) (void)acoustics::parse_source_spec(sources, "object.sources");
}

CharacterizeConfig CharacterizeConfig::from_yaml_string(const std::string& text, const std::string& path) {
  const YAML::Node root = parse_yaml(text, path);
  if (root && !root.IsNull() && !root.IsMap()) throw InputError(path, 1, "", "expected a mapping at the top level");
  CharacterizeConfig c;
  c.source = path;
  c.id = fs::path(path).stem().string();
  config::YamlReader reader(root, path);
  c.serialize(reader);
  reader.finish();
  for (const config::KeyInfo& k : config::list_keys<CharacterizeConfig>())
    if (int l = reader.line_of(k.key)) c.lines[k.key] = l;
  for (const char* s : {"characterize", "robot", "cell", "object", "turntable", "acoustics", "scan"})
    if (int l = reader.line_of(s)) c.lines[s] = l;
  for (std::string* p : {&c.robot, &c.calibration, &c.true_robot, &c.cell, &c.object_mesh}) *p = relative_to(path, *p);
  try {
    c.validate();
  } catch (const InputError& e) {
    throw InputError(path, reader.line_of(e.field()), e.field(), e.message(), e.value());
  }
  return c;
}

int CharacterizeConfig::line_of(const std::string& field) const {
  for (const std::string& k : {field, field.substr(0, field.find('.'))}) {
    const auto it = lines.find(k);
    if (it != lines.end()) return it->second;
  }
  return 0;
}

CharacterizeConfig CharacterizeConfig::from_yaml_file(const std::string& path) {
  return from_yaml_string(read_text_file(path), path);
}

std::string CharacterizeConfig::to_yaml() const {
  return "# metrobot characterize: effective configuration\n" + config::write_config(*this);
}

nlohmann::json CharacterizeConfig::to_json() const {
  return config::yaml_to_json(YAML::Load(config::write_config(*this)));
}

Iso3 CharacterizeConfig::T_base_object() const {
  return make_transform(Vec3(object_pose[0], object_pose[1], object_pose[2]),
                        Vec3(object_pose[3], object_pose[4], object_pose[5]));
}

}  // namespace metrobot::pipelines
