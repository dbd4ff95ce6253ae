#include "metrobot/jobs/hardware_check_job.hpp"

#include <algorithm>
#include <array>
#include <filesystem>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/exit_codes.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/jobs/campaign_jobs.hpp"
#include "metrobot/jobs/campaign_plan.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/pipelines/plan_summary.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::jobs {
namespace {

/// `f()`, its InputError without a file or a line in `path` placed at path:line
/// (the field's line, else its section's); another file's (a URDF's) left as it is.
template <class F>
auto at_field(const config::YamlReader& r, const std::string& path, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    if (!e.file().empty() && (e.line() > 0 || e.file() != path)) throw;
    const int line = r.line_of(e.field());
    throw InputError(path, line ? line : r.line_of(e.field().substr(0, e.field().find('.'))), e.field(), e.message(),
                     e.value());
  }
}

/// The robot's chain as the campaign's plan loads it: robot.urdf a shipped
/// name or a path relative to the campaign file, robot.tool_link or the
/// robot's default.
KinematicChain campaign_chain(const CampaignSections& cs, const std::string& path) {
  const pipelines::CampaignRobot& robot = cs.config.robot;
  std::string urdf = robot.urdf;
  if (urdf.find('/') != std::string::npos && fs::path(urdf).is_relative())
    urdf = (fs::path(path).parent_path() / urdf).lexically_normal().string();
  const RobotModel model = at_field(cs.reader, path, [&] {
    try {
      return RobotModel::from_urdf_file(resolve_robot(urdf));
    } catch (const InputError& e) {
      if (!e.file().empty()) throw;
      throw InputError("", 0, "robot.urdf", e.message(), e.value());
    }
  });
  const std::string tool = robot.tool_link.empty() ? pipelines::default_tool_link(model) : robot.tool_link;
  try {
    return model.chain(tool, "", "robot.tool_link");
  } catch (const InputError& e) {  // named after the URDF: the key is the campaign file's
    const int line = cs.reader.line_of("robot.tool_link");
    throw InputError(path, line ? line : cs.reader.line_of("robot"), e.field(),
                     e.file().empty() ? e.message() : e.message() + " " + e.file(), e.value());
  }
}

}  // namespace

bool HardwareCheckResult::ready() const {
  return std::all_of(hardware.begin(), hardware.end(), [](const auto& h) { return h.ready; });
}

int HardwareCheckResult::exit_status() const { return ready() ? exit_code::kOk : exit_code::kNotReady; }

json HardwareCheckResult::to_json() const {
  json list = json::array();
  for (const auto& h : hardware) list.push_back(h.to_json());
  return {{"config", config_path}, {"ready", ready()}, {"exit_status", exit_status()}, {"hardware", list}};
}

std::string HardwareCheckResult::brief_report() const {
  std::vector<std::array<std::string, 4>> rows = {{"role", "type", "address/name", "verdict"}};
  for (const auto& h : hardware) rows.push_back({h.role, h.type, h.name, h.verdict});
  size_t w[3] = {0, 0, 0};
  for (const auto& r : rows)
    for (size_t c = 0; c < 3; ++c) w[c] = std::max(w[c], r[c].size());
  std::string out = fmt::format("hardware check {}\n", config_path);
  for (const auto& r : rows)
    out += fmt::format("  {:<{}}  {:<{}}  {:<{}}  {}\n", r[0], w[0], r[1], w[1], r[2], w[2], r[3]);
  std::string bad;
  for (const auto& h : hardware)
    if (!h.ready) bad += fmt::format("{}{} {}", bad.empty() ? "" : ", ", h.role, h.type);
  out += bad.empty() ? fmt::format("all {} ready; nothing was moved\n", hardware.size())
                     : fmt::format("NOT READY: {}; nothing was moved (exit {})\n", bad, exit_status());
  return out;
}

HardwareCheckResult hardware_check(const std::string& path, double rate_window_s) {
  const pipelines::CampaignConfig cfg = read_campaign_config(path);
  const CampaignSections cs = read_campaign_sections(load_yaml_file(path), path);
  const KinematicChain chain = campaign_chain(cs, path);
  HardwareCheckResult r;
  r.config_path = path;
  r.hardware.push_back(at_field(
      cs.reader, path, [&] { return dev::check_driver_hardware(cfg.driver_type, cfg.driver, chain, rate_window_s); }));
  r.hardware.push_back(
      at_field(cs.reader, path, [&] { return dev::check_device_hardware(cfg.device_type, cfg.device); }));
  return r;
}

}  // namespace metrobot::jobs
