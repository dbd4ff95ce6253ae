#include "metrobot/jobs/campaign_jobs.hpp"

#include <algorithm>
#include <filesystem>
#include <optional>

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/execution/campaign_store.hpp"
#include "metrobot/jobs/campaign_plan.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/pipelines/campaign_hardware.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::jobs {
namespace {

constexpr const char* kFormat = "metrobot-campaign/2";    ///< stores the plan and the inputs
constexpr const char* kFormatV1 = "metrobot-campaign/1";  ///< status only

exec::StoreOptions store_options() {
  exec::StoreOptions o;
  o.format = kFormat;
  o.accepted_formats = {kFormatV1};
  o.field = "--journal";
  return o;
}

pipelines::CampaignRecord read_record(const std::string& dir, const char* refusal_field = nullptr) {
  auto r = pipelines::campaign_record_from_json(exec::read_campaign_record(dir, store_options()),
                                                exec::campaign_record_path(dir), kFormat);
  if (refusal_field && r.format != kFormat)
    throw InputError(exec::campaign_record_path(dir), 0, refusal_field,
                     "written by an older metrobot (no stored plan): finish it with that version or start a new "
                     "campaign in another --journal directory");
  return r;
}

// ---- planning interrupted by a kill: DIR/plan.partial.json ----

std::string partial_plan_file(const std::string& dir) { return (fs::path(dir) / "plan.partial.json").string(); }

/// The waypoints an interrupted `campaign run` planned for these inputs.
std::vector<pipelines::PlannedWaypoint> read_partial_plan(const std::string& dir, const std::string& inputs_hash) {
  const std::string p = partial_plan_file(dir);
  if (!fs::exists(p)) return {};
  std::string why;
  auto done = pipelines::partial_plan_from_json(json::parse(read_text_file(p), nullptr, false), inputs_hash, why);
  if (!why.empty()) spdlog::warn("{} is {}: planning from the start", p, why);
  return done;
}

/// Every file the campaign is made from, hashed: the plan's and the device's.
std::vector<exec::InputFile> hash_inputs(const std::string& config_path, const pipelines::CampaignConfig& cfg) {
  std::vector<exec::InputFile> out;
  using K = exec::InputKind;
  for (const auto& f : campaign_input_files(config_path))
    out.push_back(exec::hash_input(f.role, f.path,
                                   f.role == "campaign" || f.role == "cell" ? K::Yaml
                                   : f.role == "mesh"                       ? K::Binary
                                                                            : K::Text));
  for (const auto& f : dev::device_input_files(cfg.device_type, cfg.device))  // a layout or truth file: its copy kept
    out.push_back(
        exec::hash_input(f.role, f.path, f.role == "object" ? exec::InputKind::Binary : exec::InputKind::Text));
  return out;
}

/// The device, checked before anything else happens (dev::make_ready_device),
/// its errors at the `device:` section's line.
std::unique_ptr<exec::MeasurementDevice> make_checked_device(const pipelines::CampaignConfig& cfg,
                                                             const std::string& path, int device_line) {
  try {
    return dev::make_ready_device(cfg.device_type, cfg.device);
  } catch (const InputError& e) {
    if (e.line() > 0) throw;
    throw InputError(path, device_line, e.field(), e.message(), e.value());
  }
}

std::string text_of(const exec::InputFile* f) { return f && f->text ? *f->text : std::string(); }

/// A device's own text file that is gone (the tracker's marker layout, the
/// simulated tracker's truth): its copy from campaign.json written to
/// DIR/inputs/ and the device pointed at it (key = role), so the journal
/// folder alone resumes the campaign, as it does for the campaign, cell and
/// URDF texts.
std::map<std::string, std::string> device_copies(const pipelines::CampaignRecord& rec, const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& f : rec.inputs) {
    if ((f.role != "markers" && f.role != "truth") || !f.text) continue;
    std::error_code ec;
    if (fs::is_regular_file(f.path, ec)) continue;  // there (and unchanged: reopen_campaign checked it)
    const std::string copy =
        (fs::path(dir) / "inputs" / (f.role + "-" + fs::path(f.path).filename().string())).string();
    ensure_directory((fs::path(dir) / "inputs").string(), "--journal");
    write_file_atomic(copy, *f.text);
    out[f.role] = copy;
  }
  return out;
}

/// Continues the recorded campaign from its stored configuration text, plan
/// and URDF: nothing is planned again and no original file is needed.
pipelines::CampaignRunSummary resume_recorded(exec::OpenedCampaign& opened, const std::string& dir,
                                              const std::atomic<bool>* stop) {
  const pipelines::CampaignRecord rec = read_record(dir);
  int device_line = 0;
  const pipelines::CampaignConfig cfg =
      read_campaign_config_text(rec.config_text, rec.config_path, &device_line, device_copies(rec, dir));
  const exec::InputFile* robot = rec.input("robot");
  if (!robot || !robot->text)
    throw InputError(exec::campaign_record_path(dir), 0, "inputs",
                     "the robot's URDF is not stored in campaign.json (corrupt)");
  pipelines::Hardware hw = pipelines::make_campaign_hardware(cfg, rec.plan, *robot->text, rec.config_path,
                                                             make_checked_device(cfg, rec.config_path, device_line),
                                                             text_of(rec.input("true_robot")));
  return pipelines::execute_campaign(
      cfg, rec.plan, hw, *opened.journal, dir, "resumed",
      {{"definition_hash", opened.definition_hash}, {"inputs_hash", opened.record.at("inputs_hash")}}, stop);
}

}  // namespace

pipelines::CampaignConfig read_campaign_config(const std::string& path, int* device_line) {
  return read_campaign_config_text(read_text_file(path), path, device_line);
}

pipelines::CampaignConfig read_campaign_config_text(const std::string& text, const std::string& path, int* device_line,
                                                    const std::map<std::string, std::string>& device_files) {
  CampaignSections cs = read_campaign_sections(parse_yaml(text, path), path);
  pipelines::CampaignConfig& c = cs.config;
  for (const auto& [key, file] : device_files)
    if (c.device_section.contains(key)) c.device_section[key] = file;
  const config::YamlReader& r = cs.reader;
  const bool camera = c.device_section.value("type", json()) == "depth_camera";
  try {  // the checks name the field: its line, else its section's
    c.validate();
    c.resolve_hardware(path, camera ? find_data_file("objects/bunny.ply") : std::string());
  } catch (const InputError& e) {
    const int l = r.line_of(e.field());
    throw InputError(path, l ? l : r.line_of(e.field().substr(0, e.field().find('.'))), e.field(), e.message(),
                     e.value());
  }
  if (device_line) *device_line = r.line_of("device");
  return std::move(c);
}

pipelines::CampaignRunSummary campaign_run(const std::string& config_path, const std::string& dir,
                                           const std::atomic<bool>* stop) {
  if (exec::holds_campaign(dir) && read_record(dir).format != kFormat)
    throw InputError(dir, 0, "--journal",
                     "holds a campaign written by an older metrobot (no stored plan); use another --journal");
  int device_line = 0;
  const pipelines::CampaignConfig cfg = read_campaign_config(config_path, &device_line);
  const std::vector<exec::InputFile> inputs = hash_inputs(config_path, cfg);
  const std::string inputs_hash = exec::inputs_hash(inputs);
  pipelines::CampaignPlan plan;
  std::optional<pipelines::Hardware> hw;
  // A new campaign: the device checked first, then the plan (durable by
  // chunks: a run killed while planning goes on from there), the hardware,
  // and campaign.json in one atomic write before the first event.
  const auto start = [&] {
    auto device = make_checked_device(cfg, config_path, device_line);
    ensure_directory(dir, "--journal");
    pipelines::PlanCheckpoint checkpoint;
    checkpoint.done = read_partial_plan(dir, inputs_hash);
    checkpoint.save = [&](const std::vector<pipelines::PlannedWaypoint>& done) {
      write_file_atomic(partial_plan_file(dir), pipelines::partial_plan_to_json(inputs_hash, done).dump() + "\n");
    };
    plan = plan_campaign(config_path, &checkpoint);
    pipelines::record_model_error(plan);
    const exec::InputFile* config = &inputs.front();
    const auto robot = std::find_if(inputs.begin(), inputs.end(), [](const auto& f) { return f.role == "robot"; });
    if (!config->text || robot == inputs.end() || !robot->text)
      throw InputError(config_path, 0, "", "the campaign file or the robot's URDF is not valid UTF-8 text");
    const auto true_robot =
        std::find_if(inputs.begin(), inputs.end(), [](const auto& f) { return f.role == "true_robot"; });
    hw = pipelines::make_campaign_hardware(cfg, plan, *robot->text, config_path, std::move(device),
                                           text_of(true_robot == inputs.end() ? nullptr : &*true_robot));
    return exec::NewCampaign{pipelines::campaign_definition(cfg, plan, kFormat),
                             pipelines::campaign_record_fields(plan, config_path, *config->text)};
  };
  const bool created = !fs::exists(dir);
  exec::OpenedCampaign opened;
  try {
    opened = exec::open_campaign(dir, inputs, start, store_options());
  } catch (const InputError&) {
    std::error_code ec;
    if (created && fs::is_empty(dir, ec)) fs::remove(dir, ec);  // bad input leaves nothing behind
    throw;
  }
  if (opened.resuming) {
    spdlog::info("--journal {} holds this campaign: resuming it", dir);
    return resume_recorded(opened, dir, stop);
  }
  std::error_code ec;
  fs::remove(partial_plan_file(dir), ec);  // campaign.json holds the whole plan now
  return pipelines::execute_campaign(cfg, plan, *hw, *opened.journal, dir, "started",
                                     {{"definition_hash", opened.definition_hash}, {"inputs_hash", inputs_hash}}, stop);
}

pipelines::CampaignRunSummary campaign_resume(const std::string& dir, const std::atomic<bool>* stop) {
  (void)read_record(dir, "format");
  // The journal folder is self-contained: a file that is gone is fine (its
  // copy or hash is in campaign.json); a file that was edited is refused.
  exec::OpenedCampaign opened = exec::reopen_campaign(dir, store_options());
  for (const auto& g : opened.gone) spdlog::info("{} is gone: resuming from the copy in campaign.json", g);
  return resume_recorded(opened, dir, stop);
}

pipelines::CampaignStatus campaign_status(const std::string& dir) {
  return pipelines::campaign_status(read_record(dir), exec::Journal::read(dir), dir);
}

}  // namespace metrobot::jobs
