#include "metrobot/pipelines/campaign_config.hpp"

#include <ctime>
#include <filesystem>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/hash.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::pipelines {

namespace {

/// A section's `type` (default simulated) and its other keys.
std::pair<std::string, json> split_type(const json& section, const std::string& name) {
  json keys = section.is_object() ? section : json::object();
  std::string type = "simulated";
  if (keys.contains("type")) {
    if (!keys["type"].is_string() && !keys["type"].is_number())
      throw InputError("", 0, name + ".type", "wrong type", keys["type"].dump());
    type = keys["type"].is_string() ? keys["type"].get<std::string>() : keys["type"].dump();
    keys.erase("type");
  }
  return {type, keys};
}

}  // namespace

void CampaignConfig::validate() const {
  if (id.empty() || id.find_first_of("/\\\n") != std::string::npos)
    throw InputError("", 0, "campaign.id", "must be a non-empty name without slashes", id);
  execution.validate();
}

void CampaignConfig::resolve_hardware(const std::string& source, const std::string& bunny_path) {
  auto [dtype, dkeys] = split_type(driver_section, "driver");
  driver_type = dev::driver_type_from_string(dtype);
  driver.section = dkeys;
  driver.source = source;
  dev::check_driver_config(driver_type, driver);
  auto [vtype, vkeys] = split_type(device_section, "device");
  device_type = dev::device_type_from_string(vtype);
  device.section = vkeys;
  device.source = source;
  device.time_scale = dev::driver_record(driver_type, driver).value("time_scale", 1.0);
  if (device_type == dev::DeviceType::DepthCamera) device.bunny_path = bunny_path;
  dev::check_device_config(device_type, device);
}

json CampaignConfig::to_json() const {
  json j = {{"campaign_id", id}, {"seed", seed}, {"execution", execution.to_json()}};
  j["driver"] = dev::driver_record(driver_type, driver);
  j["device"] = dev::device_record(device_type, device);
  return j;
}

json campaign_definition(const CampaignConfig& cfg, const CampaignPlan& plan, const std::string& format) {
  json wps = json::array();
  for (const auto& w : plan.waypoints) {
    json q = json::array();
    for (int i = 0; i < w.q.size(); ++i) q.push_back(fmt::format("{:.9f}", w.q[i]));
    wps.push_back({{"id", w.id}, {"q", q}, {"reachable", w.reachable}, {"reason", w.reason}});
  }
  std::string urdf_hash;
  try {
    urdf_hash = sha256_file(plan.robot_urdf);
  } catch (const std::exception&) {
  }
  json robot = {{"urdf", fs::path(plan.robot_urdf).filename().string()},
                {"urdf_sha256", urdf_hash},
                {"tool_link", plan.tool_link},
                {"dof", plan.dof}};
  if (!plan.true_robot_urdf.empty())  // simulation truth: a changed true robot is another campaign
    robot["true_urdf_sha256"] = sha256_file(plan.true_robot_urdf);
  return {
      {"format", format}, {"campaign_id", cfg.id}, {"robot", robot}, {"waypoints", wps}, {"options", cfg.to_json()}};
}

const exec::InputFile* CampaignRecord::input(const std::string& role) const {
  for (const auto& f : inputs)
    if (f.role == role) return &f;
  return nullptr;
}

CampaignRecord campaign_record_from_json(const json& c, const std::string& path, const std::string& current) {
  CampaignRecord r;
  std::string key = "definition.waypoints";
  try {
    r.format = c.at("format").get<std::string>();
    r.definition = c.at("definition");
    for (const auto& w : r.definition.at("waypoints")) r.waypoint_ids.push_back(w.at("id").get<int>());
    r.campaign_id = r.definition.value("campaign_id", std::string("?"));
    if (r.format != current) return r;
    key = "plan";
    if (sha256_hex(c.at("plan").dump()) != c.at("plan_sha256").get<std::string>())
      throw InputError(path, 0, "plan_sha256", "the stored plan does not match its checksum (corrupt)");
    key = "inputs";
    (void)c.at("inputs_hash").get<std::string>();
    for (const auto& f : c.at("inputs")) r.inputs.push_back(exec::InputFile::from_json(f));
    key = "config_text";
    r.config_path = c.at("config_path").get<std::string>();
    r.config_text = c.at("config_text").get<std::string>();
    key = "plan";
    r.plan = plan_from_json(c.at("plan"));
  } catch (const json::exception& e) {
    throw InputError(path, 0, key, std::string("corrupt campaign file: missing key or wrong type (") + e.what() + ")");
  } catch (const std::invalid_argument& e) {
    throw InputError(path, 0, key, std::string("corrupt campaign file: ") + e.what());
  }
  return r;
}

json campaign_record_fields(const CampaignPlan& plan, const std::string& config_path, const std::string& config_text) {
  const json stored_plan = plan_to_json(plan);
  return {{"config_path", fs::absolute(config_path).lexically_normal().string()},
          {"config_text", config_text},
          {"config_sha256", sha256_hex(config_text)},
          {"created", std::time(nullptr)},
          {"plan", stored_plan},
          {"plan_sha256", sha256_hex(stored_plan.dump())},
          {"plan_summary", plan.summary}};
}

}  // namespace metrobot::pipelines
