#include "metrobot/jobs/campaign_jobs.hpp"
#include "metrobot/jobs/acoustic_campaign.hpp"

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/progress.hpp"
#include "metrobot/devices/service_device.hpp"
#include "metrobot/execution/hash.hpp"
#include "metrobot/execution/journal.hpp"
#include "metrobot/jobs/campaign_plan.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::jobs {
namespace {

constexpr const char* kFormat = "metrobot-campaign/1";

/// Reads one YAML section into fields, remembering each key's line.
class Section {
 public:
  Section(const YAML::Node& n, std::string path, std::string name, std::map<std::string, int>& lines)
      : n_(n), path_(std::move(path)), name_(std::move(name)), lines_(lines) {
    if (n_ && !n_.IsMap()) throw InputError(path_, n_.Mark().line + 1, name_, "expected a mapping");
  }
  template <class T>
  void get(const std::string& key, T& out) {
    seen_.insert(key);
    if (!n_ || !n_[key]) return;
    const YAML::Node v = n_[key];
    lines_[name_ + "." + key] = v.Mark().line + 1;
    try {
      if (!v.IsScalar()) throw YAML::Exception(v.Mark(), "not a scalar");
      out = v.as<T>();
    } catch (const YAML::Exception&) {
      throw InputError(path_, v.Mark().line + 1, name_ + "." + key, "wrong type", YAML::Dump(v));
    }
  }
  void accept(const std::string& key) { seen_.insert(key); }
  void check_unknown() const {
    if (!n_) return;
    for (auto it = n_.begin(); it != n_.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (!seen_.count(k)) throw InputError(path_, it->first.Mark().line + 1, name_ + "." + k, "unknown key");
    }
  }

 private:
  YAML::Node n_;
  std::string path_, name_;
  std::map<std::string, int>& lines_;
  std::set<std::string> seen_;
};

json yaml_to_json(const YAML::Node& n) {
  if (n.IsMap()) {
    json j = json::object();
    for (auto it = n.begin(); it != n.end(); ++it) j[it->first.as<std::string>()] = yaml_to_json(it->second);
    return j;
  }
  if (n.IsSequence()) {
    json j = json::array();
    for (const auto& x : n) j.push_back(yaml_to_json(x));
    return j;
  }
  if (!n.IsScalar()) return nullptr;
  if (n.Tag() == "!") return n.Scalar();  // quoted string
  try {
    return n.as<long>();
  } catch (const YAML::Exception&) {
  }
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
  }
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
  }
  return n.Scalar();
}

json vec_json(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

std::string campaign_file(const std::string& dir) { return (fs::path(dir) / "campaign.json").string(); }

/// The campaign definition whose hash resume compares: campaign id, robot,
/// the expanded waypoints (joint targets to 1e-9 rad) and every execution,
/// driver and device option. Comments and formatting of the YAML do not count.
json make_definition(const CampaignConfig& cfg, const CampaignPlan& plan) {
  json wps = json::array();
  for (const auto& w : plan.waypoints) {
    json q = json::array();
    for (int i = 0; i < w.q.size(); ++i) q.push_back(fmt::format("{:.9f}", w.q[i]));
    wps.push_back({{"id", w.id}, {"q", q}, {"reachable", w.reachable}, {"reason", w.reason}});
  }
  std::string urdf_hash;
  try {
    urdf_hash = exec::sha256_file(plan.robot_urdf);
  } catch (const std::exception&) {
  }
  json robot = {{"urdf", fs::path(plan.robot_urdf).filename().string()}, {"urdf_sha256", urdf_hash},
                {"tool_link", plan.tool_link}, {"dof", plan.dof}};
  if (!plan.true_robot_urdf.empty())  // simulation truth: a changed true robot is another campaign
    robot["true_urdf_sha256"] = exec::sha256_file(plan.true_robot_urdf);
  return {{"format", kFormat},
          {"campaign_id", cfg.id},
          {"robot", robot},
          {"waypoints", wps},
          {"options", cfg.to_json()}};
}

std::string definition_hash(const json& def) { return exec::sha256_hex(def.dump()); }

std::vector<exec::CampaignWaypoint> to_waypoints(const CampaignPlan& plan) {
  std::vector<exec::CampaignWaypoint> out;
  for (const auto& w : plan.waypoints) {
    exec::CampaignWaypoint c;
    c.id = w.id;
    c.reachable = w.reachable;
    c.reason = w.reason;
    c.q = w.q;
    c.T_base_tool = w.T_base_tool;
    c.path = w.path;
    out.push_back(std::move(c));
  }
  return out;
}

std::unique_ptr<exec::MeasurementDevice> make_device(const CampaignConfig& cfg, const CampaignPlan& plan,
                                                     const KinematicChain& chain, const std::string& config_path) {
  if (!plan.true_robot_urdf.empty() && cfg.device_type != "microphone")
    throw InputError(config_path, 0, "robot.true_urdf",
                     "a simulation setting for the simulated microphone (device type microphone); this device is " +
                         cfg.device_type);
  if (cfg.device_type == "simulated") return std::make_unique<exec::SimulatedFileDevice>(cfg.device);
  if (cfg.device_type == "microphone") {
    MicrophoneDeviceOptions o = MicrophoneDeviceOptions::from_json(cfg.device_section, config_path);
    o.time_scale = cfg.driver.time_scale;
    if (!plan.true_robot_urdf.empty()) o.true_arm = load_true_arm(chain, plan.true_robot_urdf, plan.tool_link, cfg.seed);
    return make_microphone_device(o);
  }
  // device: {type: service, ...}: the loopback measurement-service client
  return dev::make_service_device(dev::ServiceDeviceOptions::from_json(cfg.device_section, config_path));
}

json read_campaign(const std::string& dir) {
  const std::string path = campaign_file(dir);
  if (!fs::exists(path))
    throw InputError(dir, 0, "--journal", "holds no campaign (no campaign.json); start one with `metrobot campaign run`");
  json c;
  try {
    c = json::parse(read_text_file(path));
  } catch (const json::exception& e) {
    throw InputError(path, 0, "", std::string("corrupt campaign file: ") + e.what());
  }
  if (c.value("format", "") != kFormat) throw InputError(path, 0, "format", "unsupported campaign file format");
  if (definition_hash(c.at("definition")) != c.value("definition_hash", ""))
    throw InputError(path, 0, "definition_hash", "campaign.json does not match its own hash (corrupt)");
  return c;
}

std::vector<int> waypoint_ids(const json& campaign) {
  std::vector<int> ids;
  for (const auto& w : campaign["definition"]["waypoints"]) ids.push_back(w["id"].get<int>());
  return ids;
}

/// Driver and device, created before anything is written so that a device
/// that cannot start leaves no campaign behind.
struct Hardware {
  std::unique_ptr<exec::SimulatedDriver> driver;
  std::unique_ptr<exec::MeasurementDevice> device;
};

Hardware make_hardware(const CampaignConfig& cfg, const CampaignPlan& plan, const std::string& config_path) {
  RobotModel model = RobotModel::from_urdf_file(plan.robot_urdf);
  KinematicChain chain = model.chain(plan.tool_link, "", "robot.tool_link");
  if (cfg.driver_type != "simulated")
    throw InputError(config_path, 0, "driver.type", "unknown driver type (supported: simulated)", cfg.driver_type);
  Hardware h;
  h.driver = std::make_unique<exec::SimulatedDriver>(chain, plan.home, cfg.driver);
  h.device = make_device(cfg, plan, chain, config_path);
  return h;
}

CampaignRunResult execute(const CampaignConfig& cfg, const CampaignPlan& plan, Hardware& hw, const std::string& dir,
                          const std::string& first_event, const std::string& hash,
                          const std::atomic<bool>* stop_flag) {
  exec::RobotDriver& driver = *hw.driver;
  exec::MeasurementDevice* device = hw.device.get();

  exec::Journal journal(dir);
  if (journal.recovered_bytes() > 0)
    spdlog::warn("journal: removed a torn last event ({} bytes) left by a crash", journal.recovered_bytes());
  const int stale = exec::remove_stale_temp_files((fs::path(dir) / "data").string()) +
                    exec::remove_stale_temp_files(dir);  // e.g. a campaign.json temp from a kill during `run`
  if (stale > 0) spdlog::warn("removed {} partial data file(s) left by a crash", stale);
  const auto waypoints = to_waypoints(plan);
  journal.append(first_event, -1,
                 {{"definition_hash", hash}, {"pid", long(::getpid())}, {"driver", driver.name()},
                  {"device", device->name()}, {"recovered_bytes", journal.recovered_bytes()},
                  {"removed_temp_files", stale}});
  std::vector<int> ids;
  for (const auto& w : waypoints) ids.push_back(w.id);
  const auto before = exec::replay(journal.events(), ids);
  spdlog::info("campaign {}: {} waypoints, {} measured, {} skipped, {} to do", cfg.id, before.total,
               before.measured.size(), before.skipped.size(), before.pending.size() + before.failed.size());

  Progress progress(fmt::format("campaign {}", cfg.id), long(waypoints.size()), true, 1.0);
  exec::RunnerContext ctx;
  ctx.campaign_id = cfg.id;
  ctx.journal_dir = dir;
  ctx.stop_flag = stop_flag;
  ctx.on_progress = [&](int done, int) { progress.update(done); };
  CampaignRunResult r;
  r.summary = exec::run_waypoints(waypoints, driver, *device, journal, cfg.execution, ctx);
  progress.finish();
  r.status = exec::replay(journal.events(), ids).to_json();
  if (r.summary.paused) r.exit_status = kCampaignPaused;
  else if (!r.status["failed"].empty()) r.exit_status = kCampaignFinishedFailed;
  else r.exit_status = kCampaignFinished;
  return r;
}

}  // namespace

CampaignConfig CampaignConfig::from_yaml(const std::string& path) {
  YAML::Node root = load_yaml_file(path);
  if (!root.IsMap()) throw InputError(path, 1, "", "expected a mapping at the top level");
  CampaignConfig c;
  c.id = fs::path(path).stem().string();
  std::map<std::string, int> lines;
  static const std::set<std::string> top = {"campaign", "robot", "cell", "trajectory", "execution", "driver", "device"};
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string k = it->first.as<std::string>();
    if (!top.count(k)) throw InputError(path, it->first.Mark().line + 1, k, "unknown key");
  }
  {
    Section s(root["campaign"], path, "campaign", lines);
    s.get("id", c.id);
    s.get("seed", c.seed);
    s.check_unknown();
    if (c.id.empty() || c.id.find_first_of("/\\\n") != std::string::npos)
      throw InputError(path, lines.count("campaign.id") ? lines["campaign.id"] : 0, "campaign.id",
                       "must be a non-empty name without slashes", c.id);
  }
  {
    Section s(root["execution"], path, "execution", lines);
    s.get("velocity_scaling", c.execution.velocity_scaling);
    s.get("acceleration_scaling", c.execution.acceleration_scaling);
    s.get("move_retries", c.execution.move_retries);
    s.get("measure_retries", c.execution.measure_retries);
    s.get("stop_on_failure", c.execution.stop_on_failure);
    s.check_unknown();
  }
  {
    Section s(root["driver"], path, "driver", lines);
    s.get("type", c.driver_type);
    s.get("time_scale", c.driver.time_scale);
    s.get("acceleration_limit_rad_s2", c.driver.acceleration_limit_rad_s2);
    s.get("default_velocity_limit_rad_s", c.driver.default_velocity_limit_rad_s);
    s.get("protective_stop_probability", c.driver.protective_stop_probability);
    s.get("timeout_probability", c.driver.timeout_probability);
    s.get("seed", c.driver.seed);
    s.check_unknown();
    if (c.driver_type != "simulated")
      throw InputError(path, lines.count("driver.type") ? lines["driver.type"] : 0, "driver.type",
                       "unknown driver type (supported: simulated)", c.driver_type);
  }
  {
    YAML::Node dev = root["device"];
    Section s(dev, path, "device", lines);
    s.get("type", c.device_type);
    if (c.device_type == "simulated") {
      s.get("settle_time_s", c.device.settle_time_s);
      s.get("measure_time_s", c.device.measure_time_s);
      s.get("failure_probability", c.device.failure_probability);
      s.get("seed", c.device.seed);
      s.check_unknown();
    } else if (c.device_type == "microphone") {
      c.device_section = yaml_to_json(dev);
      c.device_section.erase("type");
      for (auto it = dev.begin(); it != dev.end(); ++it)
        lines["device." + it->first.as<std::string>()] = it->first.Mark().line + 1;
      try {
        (void)MicrophoneDeviceOptions::from_json(c.device_section, path);
      } catch (const InputError& e) {
        auto l = lines.find(e.field());
        throw InputError(path, l != lines.end() ? l->second : dev.Mark().line + 1, e.field(), e.message(), e.value());
      }
    } else if (c.device_type == "service") {
      c.device_section = yaml_to_json(dev);
      c.device_section.erase("type");
      for (auto it = dev.begin(); it != dev.end(); ++it)
        lines["device." + it->first.as<std::string>()] = it->first.Mark().line + 1;
      try {
        (void)dev::ServiceDeviceOptions::from_json(c.device_section, path);
      } catch (const InputError& e) {
        auto l = lines.find(e.field());
        throw InputError(path, l != lines.end() ? l->second : dev.Mark().line + 1, e.field(), e.message(), e.value());
      }
    } else {
      throw InputError(path, lines.count("device.type") ? lines["device.type"] : 0, "device.type",
                       "unknown device type (supported: simulated, microphone, service)", c.device_type);
    }
    c.device.time_scale = c.driver.time_scale;
  }
  try {
    c.execution.validate();
    c.driver.validate();
    if (c.device_type == "simulated") c.device.validate();
  } catch (const InputError& e) {
    auto it = lines.find(e.field());
    throw InputError(path, it != lines.end() ? it->second : 0, e.field(), e.message(), e.value());
  }
  return c;
}

json CampaignConfig::to_json() const {
  json j = {{"campaign_id", id}, {"seed", seed}, {"execution", execution.to_json()}};
  j["driver"] = {{"type", driver_type},
                 {"time_scale", driver.time_scale},
                 {"acceleration_limit_rad_s2", driver.acceleration_limit_rad_s2},
                 {"default_velocity_limit_rad_s", driver.default_velocity_limit_rad_s},
                 {"protective_stop_probability", driver.protective_stop_probability},
                 {"timeout_probability", driver.timeout_probability},
                 {"seed", driver.seed}};
  if (device_type == "simulated")
    j["device"] = {{"type", device_type},
                   {"settle_time_s", device.settle_time_s},
                   {"measure_time_s", device.measure_time_s},
                   {"failure_probability", device.failure_probability},
                   {"time_scale", device.time_scale},
                   {"seed", device.seed}};
  else {
    j["device"] = device_section;
    j["device"]["type"] = device_type;
  }
  return j;
}

CampaignRunResult campaign_run(const std::string& config_path, const std::string& dir, const std::atomic<bool>* stop) {
  if (fs::exists(campaign_file(dir)))
    throw InputError(dir, 0, "--journal",
                     fmt::format("already holds a campaign; use `metrobot campaign resume --journal {}`", dir));
  const CampaignConfig cfg = CampaignConfig::from_yaml(config_path);
  const CampaignPlan plan = plan_campaign(config_path);
  const json def = make_definition(cfg, plan);
  const std::string hash = definition_hash(def);
  const std::string text = read_text_file(config_path);
  Hardware hw = make_hardware(cfg, plan, config_path);
  ensure_directory(dir, "--journal");
  json c = {{"format", kFormat},
            {"config_path", fs::absolute(config_path).lexically_normal().string()},
            {"config_text", text},
            {"config_sha256", exec::sha256_hex(text)},
            {"created", std::time(nullptr)},
            {"definition", def},
            {"definition_hash", hash},
            {"plan_summary", plan.summary}};
  json wps = json::array();  // full-precision targets, for the record
  for (const auto& w : plan.waypoints)
    wps.push_back({{"id", w.id}, {"q", vec_json(w.q)}, {"reachable", w.reachable}, {"reason", w.reason}});
  c["waypoints"] = wps;
  write_file_atomic(campaign_file(dir), c.dump(1) + "\n");
  return execute(cfg, plan, hw, dir, "started", hash, stop);
}

CampaignRunResult campaign_resume(const std::string& dir, const std::atomic<bool>* stop) {
  const json c = read_campaign(dir);
  const std::string config_path = c.at("config_path").get<std::string>();
  if (!fs::exists(config_path))
    throw InputError(config_path, 0, "config_path",
                     "the campaign's configuration file is missing; restore it to resume");
  const CampaignConfig cfg = CampaignConfig::from_yaml(config_path);
  const CampaignPlan plan = plan_campaign(config_path);
  const std::string hash = definition_hash(make_definition(cfg, plan));
  if (hash != c.at("definition_hash").get<std::string>())
    throw InputError(config_path, 0, "definition_hash",
                     fmt::format("the campaign definition changed since `campaign run` (hash {} recorded, {} now): "
                                 "restore the configuration or start a new campaign in another --journal directory",
                                 c["definition_hash"].get<std::string>().substr(0, 12), hash.substr(0, 12)));
  Hardware hw = make_hardware(cfg, plan, config_path);
  return execute(cfg, plan, hw, dir, "resumed", hash, stop);
}

nlohmann::ordered_json campaign_status(const std::string& dir) {
  const json c = read_campaign(dir);
  return exec::replay(exec::Journal::read(dir), waypoint_ids(c)).to_json();
}

std::string format_campaign_status(const std::string& dir) {
  const json c = read_campaign(dir);
  const auto events = exec::Journal::read(dir);
  const auto s = exec::replay(events, waypoint_ids(c));
  const int done = int(s.measured.size() + s.skipped.size());
  std::string out = fmt::format("campaign {} (journal {}): {} waypoints\n",
                                c["definition"].value("campaign_id", std::string("?")), dir, s.total);
  out += fmt::format("  measured {}, skipped {}, failed {}, pending {} ({:.0f}% done)\n", s.measured.size(),
                     s.skipped.size(), s.failed.size(), s.pending.size(),
                     s.total ? 100.0 * done / s.total : 100.0);
  std::string state = "not started";
  if (s.finished) state = s.failed.empty() ? "finished" : "finished with failed waypoints (resume retries them)";
  else if (s.paused) state = "paused (run `metrobot campaign resume`)";
  else if (s.runs > 0) state = "running, or interrupted by a crash or kill (then run `metrobot campaign resume`)";
  out += fmt::format("  state: {}; {} run(s), {} journal events\n", state, s.runs, events.size());
  for (const auto& [w, r] : s.skipped) out += fmt::format("  skipped {}: {}\n", w, r);
  for (const auto& [w, r] : s.failed) out += fmt::format("  failed {}: {}\n", w, r);
  return out;
}

}  // namespace metrobot::jobs
