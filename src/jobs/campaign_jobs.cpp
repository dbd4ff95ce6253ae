#include "metrobot/jobs/campaign_jobs.hpp"

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <unistd.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/progress.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/devices/arm_truth.hpp"
#include "metrobot/devices/registry.hpp"
#include "metrobot/execution/campaign_store.hpp"
#include "metrobot/execution/journal.hpp"
#include "metrobot/jobs/campaign_plan.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/sim_arm.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::jobs {
namespace {

constexpr const char* kFormat = "metrobot-campaign/2";  ///< stores the plan and the inputs
constexpr const char* kFormatV1 = "metrobot-campaign/1";  ///< status only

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

std::string campaign_file(const std::string& dir) { return exec::campaign_record_path(dir); }

/// The campaign store's options for campaign.json (execution/campaign_store.hpp).
exec::StoreOptions store_options(json record = json::object()) {
  exec::StoreOptions o;
  o.format = kFormat;
  o.accepted_formats = {kFormatV1};
  o.record = std::move(record);
  return o;
}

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
    urdf_hash = sha256_file(plan.robot_urdf);
  } catch (const std::exception&) {
  }
  json robot = {{"urdf", fs::path(plan.robot_urdf).filename().string()}, {"urdf_sha256", urdf_hash},
                {"tool_link", plan.tool_link}, {"dof", plan.dof}};
  if (!plan.true_robot_urdf.empty())  // simulation truth: a changed true robot is another campaign
    robot["true_urdf_sha256"] = sha256_file(plan.true_robot_urdf);
  return {{"format", kFormat},
          {"campaign_id", cfg.id},
          {"robot", robot},
          {"waypoints", wps},
          {"options", cfg.to_json()}};
}

std::string definition_hash(const json& def) { return exec::definition_hash(def); }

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

/// Reads and checks DIR/campaign.json: format, the definition's and the
/// plan's checksums. A missing key or a wrong type is an InputError naming
/// the file and the key, never an internal error.
json read_campaign(const std::string& dir) {
  const std::string path = campaign_file(dir);
  const json c = exec::read_campaign_record(dir, store_options());
  std::string key = "definition.waypoints";
  try {
    const std::string format = c.at("format").get<std::string>();
    for (const auto& w : c.at("definition").at("waypoints")) (void)w.at("id").get<int>();
    if (format == kFormat) {
      key = "plan";
      if (sha256_hex(c.at("plan").dump()) != c.at("plan_sha256").get<std::string>())
        throw InputError(path, 0, "plan_sha256", "the stored plan does not match its checksum (corrupt)");
      key = "inputs";
      for (const auto& f : c.at("inputs"))
        (void)f.at("role").get<std::string>(), (void)f.at("path").get<std::string>(),
            (void)f.at("sha256").get<std::string>();
      (void)c.at("inputs_hash").get<std::string>();
      (void)c.at("config_path").get<std::string>();
      (void)c.at("config_text").get<std::string>();
    }
  } catch (const json::exception& e) {
    throw InputError(path, 0, key, std::string("corrupt campaign file: missing key or wrong type (") + e.what() + ")");
  }
  return c;
}

std::vector<int> waypoint_ids(const json& campaign) {
  std::vector<int> ids;
  for (const auto& w : campaign["definition"]["waypoints"]) ids.push_back(w["id"].get<int>());
  return ids;
}

// ---- inputs: what the plan depends on, hashed by content ----

/// Content hash of one input: a YAML by its data (canonical JSON, so that
/// comments and formatting do not count), any other file by its bytes.
std::string content_hash(const std::string& role, const std::string& text, const std::string& source) {
  if (role == "campaign" || role == "cell") return sha256_hex(yaml_to_json(parse_yaml(text, source)).dump());
  return sha256_hex(text);
}

bool valid_utf8(const std::string& s) {
  try {
    (void)json(s).dump();
    return true;
  } catch (const json::exception&) {
    return false;
  }
}

struct Inputs {
  json files = json::array();  ///< [{role, path, sha256, text (YAML and URDF: the journal is self-contained)}]
  std::string hash;            ///< of the roles and content hashes, not of paths or OMPL's outcomes
};

std::string inputs_hash(const json& files) {
  std::string all;
  for (const auto& f : files) all += f.at("role").get<std::string>() + " " + f.at("sha256").get<std::string>() + "\n";
  return sha256_hex(all);
}

Inputs read_inputs(const std::string& config_path) {
  Inputs in;
  for (const auto& f : campaign_input_files(config_path)) {
    const std::string text = read_text_file(f.path);
    json e = {{"role", f.role},
              {"path", fs::absolute(f.path).lexically_normal().string()},
              {"sha256", content_hash(f.role, text, f.path)}};
    if (f.role != "mesh" && valid_utf8(text)) e["text"] = text;
    in.files.push_back(std::move(e));
  }
  in.hash = inputs_hash(in.files);
  return in;
}

/// Keys ("trajectory", "execution.measure_retries") whose values differ
/// between two versions of a campaign YAML.
std::vector<std::string> changed_keys(const std::string& old_text, const std::string& new_text, const std::string& src) {
  const json a = yaml_to_json(parse_yaml(old_text, src)), b = yaml_to_json(parse_yaml(new_text, src));
  if (!a.is_object() || !b.is_object()) return {"(the whole file)"};
  std::set<std::string> keys;
  for (auto it = a.begin(); it != a.end(); ++it) keys.insert(it.key());
  for (auto it = b.begin(); it != b.end(); ++it) keys.insert(it.key());
  std::vector<std::string> out;
  for (const auto& k : keys) {
    const json x = a.value(k, json()), y = b.value(k, json());
    if (x == y) continue;
    if (!x.is_object() || !y.is_object()) {
      out.push_back(k);
      continue;
    }
    std::set<std::string> sub;
    for (auto it = x.begin(); it != x.end(); ++it) sub.insert(it.key());
    for (auto it = y.begin(); it != y.end(); ++it) sub.insert(it.key());
    for (const auto& s : sub)
      if (x.value(s, json()) != y.value(s, json())) out.push_back(k + "." + s);
  }
  return out;
}

struct Change {
  std::string file, field, what;
};

/// What differs between the recorded inputs and `now` (paired by role, in
/// order): the campaign file's changed keys, or which cell/robot/mesh file.
std::vector<Change> input_changes(const json& recorded, const json& now) {
  std::vector<Change> out;
  std::map<std::string, std::vector<json>> a, b;
  for (const auto& f : recorded) a[f["role"].get<std::string>()].push_back(f);
  for (const auto& f : now) b[f["role"].get<std::string>()].push_back(f);
  std::set<std::string> roles;
  for (const auto& [r, v] : a) roles.insert(r);
  for (const auto& [r, v] : b) roles.insert(r);
  for (const auto& role : roles) {
    const auto& x = a[role];
    const auto& y = b[role];
    for (size_t i = 0; i < std::max(x.size(), y.size()); ++i) {
      if (i < x.size() && i < y.size() && x[i]["sha256"] == y[i]["sha256"]) continue;
      const std::string path = i < y.size() ? y[i]["path"].get<std::string>() : x[i]["path"].get<std::string>();
      if (i >= x.size() || i >= y.size()) {
        out.push_back({path, role, fmt::format("{} file {} {}", role, path, i >= x.size() ? "added" : "removed")});
      } else if (role == "campaign" && x[i].contains("text") && y[i].contains("text")) {
        const auto keys = changed_keys(x[i]["text"], y[i]["text"], path);
        std::string list;
        for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k;
        out.push_back({path, keys.empty() ? "campaign" : keys.front(),
                       fmt::format("campaign file {}: {} changed", path, list.empty() ? "content" : list)});
      } else {
        out.push_back({path, role,
                       fmt::format("{} file {} changed (sha256 {} recorded, {} now)", role, path,
                                   x[i]["sha256"].get<std::string>().substr(0, 12),
                                   y[i]["sha256"].get<std::string>().substr(0, 12))});
      }
    }
  }
  return out;
}

[[noreturn]] void refuse_changed(const std::vector<Change>& changes) {
  std::string what;
  for (const auto& c : changes) what += (what.empty() ? "" : "; ") + c.what;
  throw InputError(changes.front().file, 0, changes.front().field,
                   "the campaign definition changed since `campaign run` (" + what +
                       "): restore it, or start a new campaign in another --journal directory");
}

/// The recorded inputs as they are now at their recorded paths; a file that
/// is gone keeps its recorded entry (the journal folder is self-contained).
json inputs_now_at_recorded_paths(const json& recorded, std::vector<std::string>& gone) {
  json now = json::array();
  for (const auto& f : recorded) {
    const std::string p = f["path"];
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) {
      gone.push_back(fmt::format("{} file {}", f["role"].get<std::string>(), p));
      now.push_back(f);
      continue;
    }
    const std::string text = read_text_file(p);
    json e = {{"role", f["role"]}, {"path", p}, {"sha256", content_hash(f["role"], text, p)}};
    if (valid_utf8(text)) e["text"] = text;
    now.push_back(std::move(e));
  }
  return now;
}

// ---- the plan, stored with the definition ----

json waypoint_to_json(const PlannedWaypoint& w) {
  json path = json::array();
  for (const auto& q : w.path) path.push_back(vec_json(q));
  const Eigen::Matrix4d T = w.T_base_tool.matrix();
  std::vector<double> t(16);
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) t[4 * r + k] = T(r, k);
  return {{"id", w.id}, {"reachable", w.reachable}, {"reason", w.reason}, {"q", vec_json(w.q)},
          {"T_base_tool", t}, {"path", path}};
}

Eigen::VectorXd vec_of(const json& j) {
  const auto v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), Eigen::Index(v.size()));
}

PlannedWaypoint waypoint_from_json(const json& w) {
  PlannedWaypoint pw;
  pw.id = w.at("id").get<int>();
  pw.reachable = w.at("reachable").get<bool>();
  pw.reason = w.at("reason").get<std::string>();
  pw.q = vec_of(w.at("q"));
  const auto t = w.at("T_base_tool").get<std::vector<double>>();
  if (t.size() != 16) throw std::invalid_argument("T_base_tool must have 16 entries");
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) T(r, k) = t[4 * r + k];
  pw.T_base_tool.matrix() = T;
  for (const auto& q : w.at("path")) pw.path.push_back(vec_of(q));
  return pw;
}

json plan_to_json(const CampaignPlan& p) {
  json wps = json::array();
  for (const auto& w : p.waypoints) wps.push_back(waypoint_to_json(w));
  json j = {{"robot_urdf", p.robot_urdf}, {"tool_link", p.tool_link}, {"dof", p.dof},
            {"home", vec_json(p.home)},   {"waypoints", wps},          {"summary", p.summary}};
  if (!p.true_robot_urdf.empty()) {
    j["true_robot_urdf"] = p.true_robot_urdf;
    j["model_error"] = {{"translation_m", p.model_error_m}, {"rotation_rad", p.model_error_rad},
                        {"source", p.model_error_source}};
  }
  return j;
}

CampaignPlan plan_from_json(const json& j) {
  CampaignPlan p;
  p.robot_urdf = j.at("robot_urdf").get<std::string>();
  p.tool_link = j.at("tool_link").get<std::string>();
  p.true_robot_urdf = j.value("true_robot_urdf", std::string());
  if (j.contains("model_error")) {
    p.model_error_m = j["model_error"].at("translation_m").get<double>();
    p.model_error_rad = j["model_error"].at("rotation_rad").get<double>();
    p.model_error_source = j["model_error"].at("source").get<std::string>();
  }
  p.dof = j.at("dof").get<int>();
  p.home = vec_of(j.at("home"));
  p.summary = j.at("summary");
  for (const auto& w : j.at("waypoints")) p.waypoints.push_back(waypoint_from_json(w));
  return p;
}

// ---- planning interrupted by a kill: DIR/plan.partial.json ----

std::string partial_plan_file(const std::string& dir) { return (fs::path(dir) / "plan.partial.json").string(); }

/// The waypoints an interrupted `campaign run` planned for these inputs;
/// empty when there are none, they are for other inputs, or the file is torn.
std::vector<PlannedWaypoint> read_partial_plan(const std::string& dir, const std::string& inputs_hash) {
  const std::string p = partial_plan_file(dir);
  if (!fs::exists(p)) return {};
  try {
    const json j = json::parse(read_text_file(p));
    if (j.at("inputs_hash") != inputs_hash || sha256_hex(j.at("waypoints").dump()) != j.at("sha256")) {
      spdlog::warn("{} is for other inputs or corrupt: planning from the start", p);
      return {};
    }
    std::vector<PlannedWaypoint> out;
    for (const auto& w : j.at("waypoints")) out.push_back(waypoint_from_json(w));
    return out;
  } catch (const std::exception& e) {
    spdlog::warn("{} is unreadable ({}): planning from the start", p, e.what());
    return {};
  }
}

void write_partial_plan(const std::string& dir, const std::string& inputs_hash,
                        const std::vector<PlannedWaypoint>& done) {
  json wps = json::array();
  for (const auto& w : done) wps.push_back(waypoint_to_json(w));
  const json j = {{"inputs_hash", inputs_hash}, {"waypoints", wps}, {"sha256", sha256_hex(wps.dump())}};
  write_file_atomic(partial_plan_file(dir), j.dump() + "\n");
}

/// Driver and device, created before anything is written so that a device
/// that cannot start leaves no campaign behind.
struct Hardware {
  std::unique_ptr<exec::RobotDriver> driver;
  std::unique_ptr<exec::MeasurementDevice> device;
};

/// The device, checked before anything else happens: an unreachable device
/// (a service that is not listening) ends the command before planning,
/// before anything is written and before the robot moves.
std::unique_ptr<exec::MeasurementDevice> make_checked_device(const CampaignConfig& cfg, const std::string& config_path) {
  std::unique_ptr<exec::MeasurementDevice> device;
  try {
    device = dev::make_device(cfg.device_type, cfg.device);
  } catch (const InputError& e) {  // e.g. the depth camera's object file: the section's line
    if (e.line() > 0) throw;
    throw InputError(config_path, cfg.device_line, e.field(), e.message(), e.value());
  }
  std::string why;
  if (!device->check_ready(&why))
    throw InputError(config_path, cfg.device_line, "device",
                     why + "; start the device (or set device.launch_command): nothing was moved or written");
  return device;
}

/// `urdf_text`: the robot's URDF (the copy kept in campaign.json on resume).
Hardware make_hardware(const CampaignConfig& cfg, const CampaignPlan& plan, const std::string& urdf_text,
                       const std::string& config_path, std::unique_ptr<exec::MeasurementDevice> device,
                       const std::string& true_urdf_text = "") {
  RobotModel model = RobotModel::from_urdf_string(urdf_text, plan.robot_urdf);
  KinematicChain chain = model.chain(plan.tool_link, "", "robot.tool_link");
  dev::DriverConfig driver = cfg.driver;
  driver.q_start = plan.home;
  Hardware h;
  h.driver = dev::make_driver(cfg.driver_type, driver, chain);
  h.device = std::move(device);
  if (!plan.true_robot_urdf.empty()) {
    // Simulation truth: a simulated sensor (microphone, depth camera) measures
    // where the true arm puts it (the journal records the believed poses).
    // The cell survey places it with the believed model's stated error, as
    // recorded with the plan (stored_model_error), from the journal's copy
    // of the true URDF: a resume places the arm exactly as the first run.
    ModelError me;
    me.translation_m = plan.model_error_m;
    me.rotation_rad = plan.model_error_rad;
    me.source = plan.model_error_source;
    MB_DEMAND(me.translation_m >= 0, "true robot without a recorded model error");
    const std::shared_ptr<const TrueArm> arm =
        load_true_arm(chain, plan.true_robot_urdf, plan.tool_link, me, kRobotRepeatabilityTranslation_m,
                      kRobotRepeatabilityRotation_rad, cfg.seed, config_path, "robot.true_urdf", true_urdf_text);
    dev::ArmTruth truth;
    truth.true_mount = [arm](const Eigen::VectorXd& q) { return Eigen::Isometry3d(arm->tool_pose(q)); };
    if (!dev::attach_arm_truth(*h.device, std::move(truth)))
      throw InputError(config_path, 0, "robot.true_urdf",
                       std::string("a simulation setting for the simulated sensors on the arm (device types "
                                   "microphone, depth_camera); this device is ") +
                           dev::to_string(cfg.device_type));
  }
  return h;
}

/// Progress with an honest ETA: the waypoints still to do in this run times
/// the time per waypoint measured in this run (not the share of the whole
/// campaign done in this run, which on a resume counts the earlier runs' work).
class CampaignProgress {
 public:
  CampaignProgress(std::string what, int total, int to_do)
      : what_(std::move(what)), total_(total), to_do_(to_do), t0_(Clock::now()), last_(t0_) {}
  void update(int done) {
    ++processed_;
    if (!progress_enabled()) return;
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_).count() < 1.0) return;
    last_ = now;
    const double el = elapsed_s();
    const int left = std::max(0, to_do_ - processed_);
    const double per = el / processed_;
    spdlog::info("{}: {}/{} done ({:.0f}%), {:.1f} s elapsed in this run, ~{:.1f} s left ({} to do at {:.2f} s each)",
                 what_, done, total_, total_ > 0 ? 100.0 * done / total_ : 100.0, el, left * per, left, per);
  }
  double elapsed_s() const { return std::chrono::duration<double>(Clock::now() - t0_).count(); }

 private:
  using Clock = std::chrono::steady_clock;
  std::string what_;
  int total_, to_do_, processed_ = 0;
  Clock::time_point t0_, last_;
};

CampaignRunResult execute(const CampaignConfig& cfg, const CampaignPlan& plan, Hardware& hw, exec::Journal& journal,
                          const std::string& dir, const std::string& first_event, const json& run_info,
                          const std::atomic<bool>* stop_flag) {
  exec::RobotDriver& driver = *hw.driver;
  exec::MeasurementDevice* device = hw.device.get();

  if (journal.recovered_bytes() > 0)
    spdlog::warn("journal: removed a torn last event ({} bytes) left by a crash", journal.recovered_bytes());
  const int stale = exec::remove_stale_temp_files((fs::path(dir) / "data").string()) +
                    exec::remove_stale_temp_files(dir);  // e.g. a campaign.json temp from a kill during `run`
  if (stale > 0) spdlog::warn("removed {} partial data file(s) left by a crash", stale);
  const auto waypoints = to_waypoints(plan);
  json payload = run_info;
  payload.update({{"pid", long(::getpid())}, {"driver", driver.name()}, {"device", device->name()},
                  {"recovered_bytes", journal.recovered_bytes()}, {"removed_temp_files", stale}});
  journal.append(first_event, -1, payload);
  std::vector<int> ids;
  for (const auto& w : waypoints) ids.push_back(w.id);
  const auto before = exec::replay(journal.events(), ids);
  const int to_do = int(before.pending.size() + before.failed.size());
  spdlog::info("campaign {}: {} waypoints, {} measured, {} skipped, {} to do", cfg.id, before.total,
               before.measured.size(), before.skipped.size(), to_do);

  CampaignProgress progress(fmt::format("campaign {}", cfg.id), int(waypoints.size()), to_do);
  exec::RunnerContext ctx;
  ctx.campaign_id = cfg.id;
  ctx.journal_dir = dir;
  ctx.stop_flag = stop_flag;
  ctx.on_progress = [&](int done, int) { progress.update(done); };
  CampaignRunResult r;
  r.summary = exec::run_waypoints(waypoints, driver, *device, journal, cfg.execution, ctx);
  r.status = exec::replay(journal.events(), ids).to_json();
  if (r.summary.paused) r.exit_status = kCampaignPaused;
  else if (!r.status["failed"].empty()) r.exit_status = kCampaignFinishedFailed;
  else r.exit_status = kCampaignFinished;
  const size_t left = r.status["pending"].size() + r.status["failed"].size();
  if (r.summary.paused)
    spdlog::info("campaign {}: paused after {:.1f} s, {} pending; resume with: metrobot campaign resume --journal {}",
                 cfg.id, progress.elapsed_s(), left, dir);
  else
    spdlog::info("campaign {}: run done in {:.1f} s ({} measured in this run, {} failed)", cfg.id,
                 progress.elapsed_s(), r.summary.measured, r.summary.failed);
  return r;
}

const json* input_of(const json& inputs, const std::string& role) {
  for (const auto& f : inputs)
    if (f.value("role", std::string()) == role) return &f;
  return nullptr;
}

/// The journal's copy of the true robot's URDF ("" without one).
std::string true_urdf_text(const json& inputs) {
  const json* t = input_of(inputs, "true_robot");
  return t && t->contains("text") ? (*t)["text"].get<std::string>() : std::string();
}

/// Continues the campaign recorded in `c` from its stored configuration text,
/// plan and URDF: nothing is planned again and no original file is needed.
CampaignRunResult resume_recorded(const json& c, const std::string& dir, const std::atomic<bool>* stop) {
  const std::string cpath = campaign_file(dir);
  const std::string config_path = c.at("config_path").get<std::string>();
  const CampaignConfig cfg = CampaignConfig::from_yaml_string(c.at("config_text").get<std::string>(), config_path);
  CampaignPlan plan;
  try {
    plan = plan_from_json(c.at("plan"));
  } catch (const std::exception& e) {
    throw InputError(cpath, 0, "plan", std::string("corrupt stored plan: ") + e.what());
  }
  const json* robot = input_of(c.at("inputs"), "robot");
  if (!robot || !robot->contains("text"))
    throw InputError(cpath, 0, "inputs", "the robot's URDF is not stored in campaign.json (corrupt)");
  auto device = make_checked_device(cfg, config_path);
  Hardware hw = make_hardware(cfg, plan, (*robot)["text"].get<std::string>(), config_path, std::move(device),
                              true_urdf_text(c.at("inputs")));
  // The store's one door: verified, locked, the torn last event recovered.
  exec::OpenedCampaign opened = exec::open_campaign(dir, c.at("definition"), store_options());
  return execute(cfg, plan, hw, *opened.journal, dir, "resumed",
                 {{"definition_hash", c.at("definition_hash")}, {"inputs_hash", c.at("inputs_hash")}}, stop);
}

/// The `driver:` and `device:` sections: each one's type (default
/// simulated) and other keys go to the registry, which checks them; its
/// errors get the line of their key (else of the section).
void read_hardware(const YAML::Node& root, const std::string& path, std::map<std::string, int>& lines,
                   CampaignConfig& c) {
  struct Raw {
    std::string type = "simulated";
    json keys = json::object();
    int line = 0;
  };
  const auto read = [&](const char* name) {
    Raw r;
    const YAML::Node n = root[name];
    if (!n) return r;
    if (!n.IsMap()) throw InputError(path, n.Mark().line + 1, name, "expected a mapping");
    r.line = n.Mark().line + 1;
    for (auto it = n.begin(); it != n.end(); ++it)
      lines[std::string(name) + "." + it->first.as<std::string>()] = it->second.Mark().line + 1;
    r.keys = yaml_to_json(n);
    if (const YAML::Node t = n["type"]) {
      if (!t.IsScalar()) throw InputError(path, t.Mark().line + 1, std::string(name) + ".type", "wrong type", YAML::Dump(t));
      r.type = t.Scalar();
      r.keys.erase("type");
    }
    return r;
  };
  const auto at_line = [&](const InputError& e, int fallback) {
    const auto l = lines.find(e.field());
    return InputError(path, l != lines.end() ? l->second : fallback, e.field(), e.message(), e.value());
  };
  const Raw driver = read("driver"), device = read("device");
  c.device_line = device.line;
  try {
    c.driver_type = dev::driver_type_from_string(driver.type);
    c.driver.section = driver.keys;
    c.driver.source = path;
    dev::check_driver_config(c.driver_type, c.driver);
  } catch (const InputError& e) {
    throw at_line(e, driver.line);
  }
  try {
    c.device_type = dev::device_type_from_string(device.type);
    c.device.section = device.keys;
    c.device.source = path;
    c.device.time_scale = dev::driver_record(c.driver_type, c.driver).value("time_scale", 1.0);
    if (c.device_type == dev::DeviceType::DepthCamera) c.device.bunny_path = find_data_file("objects/bunny.ply");
    dev::check_device_config(c.device_type, c.device);
  } catch (const InputError& e) {
    throw at_line(e, device.line);
  }
}

}  // namespace

CampaignConfig CampaignConfig::from_yaml(const std::string& path) {
  return from_yaml_string(read_text_file(path), path);
}

CampaignConfig CampaignConfig::from_yaml_string(const std::string& text, const std::string& path) {
  const YAML::Node root = parse_yaml(text, path);
  return read_yaml_checked(root, path, [&] { return from_yaml_node(root, path); });
}

CampaignConfig CampaignConfig::from_yaml_node(const YAML::Node& root, const std::string& path) {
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
    try {
      c.execution.validate();
    } catch (const InputError& e) {
      auto it = lines.find(e.field());
      throw InputError(path, it != lines.end() ? it->second : 0, e.field(), e.message(), e.value());
    }
  }
  read_hardware(root, path, lines, c);
  return c;
}

json CampaignConfig::to_json() const {
  json j = {{"campaign_id", id}, {"seed", seed}, {"execution", execution.to_json()}};
  j["driver"] = dev::driver_record(driver_type, driver);
  j["device"] = dev::device_record(device_type, device);
  return j;
}

CampaignRunResult campaign_run(const std::string& config_path, const std::string& dir, const std::atomic<bool>* stop) {
  if (fs::exists(campaign_file(dir))) {
    // Like `scan run`: the same campaign (same inputs by content) resumes;
    // a different one is refused, naming what changed.
    const json c = read_campaign(dir);
    if (c.at("format") != kFormat)
      throw InputError(dir, 0, "--journal",
                       "holds a campaign written by an older metrobot (no stored plan); use another --journal");
    const Inputs now = read_inputs(config_path);
    if (now.hash != c.at("inputs_hash").get<std::string>()) {
      auto changes = input_changes(c.at("inputs"), now.files);
      if (changes.empty()) changes.push_back({config_path, "campaign", "inputs hash differs"});
      refuse_changed(changes);
    }
    spdlog::info("--journal {} holds this campaign: resuming it", dir);
    return resume_recorded(c, dir, stop);
  }
  const CampaignConfig cfg = CampaignConfig::from_yaml(config_path);
  auto device = make_checked_device(cfg, config_path);
  const Inputs inputs = read_inputs(config_path);
  // Planning is durable too: every chunk of planned waypoints is saved, so a
  // run killed while planning goes on from there instead of from nothing.
  const bool created = !fs::exists(dir);
  ensure_directory(dir, "--journal");
  PlanCheckpoint checkpoint;
  checkpoint.done = read_partial_plan(dir, inputs.hash);
  checkpoint.save = [&](const std::vector<PlannedWaypoint>& done) { write_partial_plan(dir, inputs.hash, done); };
  CampaignPlan plan;
  try {
    plan = plan_campaign(config_path, &checkpoint);
  } catch (const InputError&) {
    std::error_code ec;
    if (created && fs::is_empty(dir, ec)) fs::remove(dir, ec);  // bad input leaves nothing behind
    throw;
  }
  if (!plan.true_robot_urdf.empty()) {
    // The believed model's stated error at the work's distance (its
    // calibration.json, else a nominal model's), once, for the survey.
    double lever = 0;
    int n = 0;
    for (const auto& w : plan.waypoints) lever += w.T_base_tool.translation().norm(), ++n;
    const ModelError me = model_error_of(plan.robot_urdf, n ? lever / n : 0.5);
    plan.model_error_m = me.translation_m;
    plan.model_error_rad = me.rotation_rad;
    plan.model_error_source = me.source;
  }
  const json def = make_definition(cfg, plan);
  const std::string hash = definition_hash(def);
  const json* config = input_of(inputs.files, "campaign");
  const json* robot = input_of(inputs.files, "robot");
  if (!config || !config->contains("text") || !robot || !robot->contains("text"))
    throw InputError(config_path, 0, "", "the campaign file or the robot's URDF is not valid UTF-8 text");
  Hardware hw = make_hardware(cfg, plan, (*robot)["text"].get<std::string>(), config_path, std::move(device),
                              true_urdf_text(inputs.files));
  const json stored_plan = plan_to_json(plan);
  const json record = {{"config_path", fs::absolute(config_path).lexically_normal().string()},
                       {"config_text", (*config)["text"]},
                       {"config_sha256", sha256_hex((*config)["text"].get<std::string>())},
                       {"created", std::time(nullptr)},
                       {"inputs", inputs.files},
                       {"inputs_hash", inputs.hash},
                       {"plan", stored_plan},
                       {"plan_sha256", sha256_hex(stored_plan.dump())},
                       {"plan_summary", plan.summary}};
  // The store writes campaign.json in one atomic write: the definition, the
  // plan and the inputs are durable together before the first event; a
  // resume never plans again.
  exec::OpenedCampaign opened = exec::open_campaign(dir, def, store_options(record));
  std::error_code ec;
  fs::remove(partial_plan_file(dir), ec);  // campaign.json holds the whole plan now
  return execute(cfg, plan, hw, *opened.journal, dir, "started",
                 {{"definition_hash", hash}, {"inputs_hash", inputs.hash}}, stop);
}

CampaignRunResult campaign_resume(const std::string& dir, const std::atomic<bool>* stop) {
  const json c = read_campaign(dir);
  if (c.at("format") != kFormat)
    throw InputError(campaign_file(dir), 0, "format",
                     "written by an older metrobot (no stored plan): finish it with that version or start a new "
                     "campaign in another --journal directory");
  // The journal folder is self-contained: a file that is gone is fine (its
  // copy or hash is in campaign.json); a file that was edited is refused,
  // naming it (and, for the campaign file, the keys that changed).
  std::vector<std::string> gone;
  const json now = inputs_now_at_recorded_paths(c.at("inputs"), gone);
  if (inputs_hash(now) != c.at("inputs_hash").get<std::string>()) {
    auto changes = input_changes(c.at("inputs"), now);
    if (changes.empty()) changes.push_back({campaign_file(dir), "inputs_hash", "inputs hash differs"});
    refuse_changed(changes);
  }
  for (const auto& g : gone) spdlog::info("{} is gone: resuming from the copy in campaign.json", g);
  return resume_recorded(c, dir, stop);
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
