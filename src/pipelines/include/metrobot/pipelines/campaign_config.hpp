#pragma once
// A campaign's configuration (the campaign YAML's sections, one declaration
// read and written by core/config_archive.hpp), the definition its journal
// records, and campaign.json as stored by the campaign store
// (execution/campaign_store.hpp).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/devices/registry.hpp"
#include "metrobot/execution/campaign_store.hpp"
#include "metrobot/execution/runner.hpp"
#include "metrobot/pipelines/campaign_plan.hpp"

namespace metrobot::pipelines {

/// The campaign YAML's `robot:` section.
struct CampaignRobot {
  std::string urdf;          ///< shipped name or URDF path (relative to the campaign file)
  std::string true_urdf;     ///< the simulated robot that really moves ("" = the model)
  std::string tool_link;     ///< "" = the robot's default
  std::vector<double> home;  ///< start configuration (rad); empty = the default
};

/// The campaign YAML. `robot`, `cell` and `trajectory` are planning's
/// (campaign_plan.hpp: the job reads them into a PlanRequest; the
/// trajectory's keys depend on its type, so it is kept as JSON); `driver` and
/// `device` are the registry's sections (devices/registry.hpp), kept as JSON
/// and checked by resolve_hardware().
struct CampaignConfig {
  std::string id;          ///< default: the file's stem (set before reading)
  unsigned long seed = 1;  ///< planning (IK restarts, OMPL); in the definition
  exec::ExecutionOptions execution;
  CampaignRobot robot;
  nlohmann::json trajectory = nlohmann::json::object();
  std::string cell;
  nlohmann::json driver_section = nlohmann::json::object(), device_section = nlohmann::json::object();
  // Set by resolve_hardware():
  dev::DriverType driver_type = dev::DriverType::Simulated;
  dev::DriverConfig driver;
  dev::DeviceType device_type = dev::DeviceType::Simulated;
  dev::DeviceConfig device;

  template <class A>
  void serialize(A& a) {
    a.section("campaign", [&] {
      a("id", id, "campaign name (journal events)");
      a("seed", seed, "planning seed (IK restarts, OMPL)");
    });
    a.section("robot", [&] {
      a.required("urdf", robot.urdf, "shipped robot name or URDF path (relative to the campaign file)");
      a("true_urdf", robot.true_urdf, "simulation: the robot that really moves (file or shipped name)");
      a("tool_link", robot.tool_link, "the sensor's link (default: the robot's last link)");
      a("home", robot.home, "start configuration (rad)");
    });
    a("cell", cell, "cell YAML path (relative to the campaign file)");
    a.json_section("trajectory", trajectory, "the measurement trajectory (type and its keys)");
    a.section("execution", [&] {
      a("velocity_scaling", execution.velocity_scaling, "fraction of the joint velocity limits, (0, 1]");
      a("acceleration_scaling", execution.acceleration_scaling, "fraction of the acceleration limits, (0, 1]");
      a("move_retries", execution.move_retries, "extra move attempts after a protective stop or timeout");
      a("measure_retries", execution.measure_retries, "extra measurement attempts");
      a("stop_on_failure", execution.stop_on_failure, "pause at the first failed waypoint");
    });
    a.json_section("driver", driver_section, "robot driver: type (simulated) and its keys");
    a.json_section("device", device_section, "measurement device: type and its keys");
  }

  /// InputError naming the field (line 0): campaign.id empty or with a
  /// slash, the execution options (ExecutionOptions::validate()).
  void validate() const;
  /// Types and configs of the driver and device sections (`type`, default
  /// simulated, and the other keys), checked by the registry: InputError
  /// naming `driver.<key>` / `device.<key>` (line 0). `source`: the file
  /// relative paths are taken from; `bunny_path`: the shipped bunny.
  void resolve_hardware(const std::string& source, const std::string& bunny_path);
  /// {"campaign_id", "seed", "execution", "driver", "device"}: the options in the definition.
  nlohmann::json to_json() const;
};

/// The definition whose hash the journal records: campaign id, robot (URDF
/// name and hash, tool link, dof, the true robot's hash), the expanded
/// waypoints (joint targets to 1e-9 rad) and every execution, driver and
/// device option. "format" is `format`.
nlohmann::json campaign_definition(const CampaignConfig& config, const CampaignPlan& plan, const std::string& format);

/// campaign.json of a campaign run, as read back (format metrobot-campaign/2;
/// /1 holds only the definition).
struct CampaignRecord {
  std::string format;
  nlohmann::json definition;
  std::vector<int> waypoint_ids;
  std::string campaign_id;
  // format /2:
  CampaignPlan plan;
  std::vector<exec::InputFile> inputs;
  std::string config_path, config_text;
  /// The recorded input of `role` (first), or nullptr.
  const exec::InputFile* input(const std::string& role) const;
};
/// Checks the keys and the plan's checksum: InputError naming `path` and the
/// key when one is missing, of the wrong type or corrupt.
CampaignRecord campaign_record_from_json(const nlohmann::json& record, const std::string& path,
                                         const std::string& current_format);
/// The record fields a new campaign stores besides the definition and inputs.
nlohmann::json campaign_record_fields(const CampaignPlan& plan, const std::string& config_path,
                                      const std::string& config_text);

}  // namespace metrobot::pipelines
