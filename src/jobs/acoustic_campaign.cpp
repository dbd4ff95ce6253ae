// Acoustic campaigns on the runner: the acoustic_mesh trajectory, the
// simulated microphone device and collection of the measurements.
#include "metrobot/jobs/acoustic_campaign.hpp"

#include <filesystem>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/execution/campaign_store.hpp"
#include "metrobot/execution/journal.hpp"

namespace metrobot::jobs {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace metrobot::acoustics;

namespace {
int line_of(const YAML::Node& n) { return n.Mark().line + 1; }
}  // namespace

pipelines::AcousticTrajectory acoustic_trajectory(const YAML::Node& t, const std::string& path,
                                                  const plan::Environment& env) {
  YAML::Node doc;
  doc["trajectory"] = t;  // the keys as the user wrote them: trajectory.KEY
  const auto c = config::read_config<pipelines::AcousticMeshTrajectoryConfig>(doc, path);
  auto at = [&](const char* key) { return t[key] ? line_of(t[key]) : line_of(t); };
  ElementKind elements = ElementKind::P0;
  try {
    elements = parse_element_kind(c.elements, "trajectory.elements");
  } catch (const InputError& e) {
    throw InputError(path, at("elements"), e.field(), e.message(), e.value());
  }
  if (t["center"] && c.center.size() != 3)
    throw InputError(path, at("center"), "trajectory.center", "expected [x, y, z] (m)");
  if (!c.mesh.empty()) {
    if (t["diameter"] || t["resolution"])
      throw InputError(path, at("mesh"), "trajectory.mesh", "give either mesh or diameter/resolution, not both");
    fs::path mp = c.mesh;
    if (mp.is_relative()) mp = fs::path(path).parent_path() / mp;
    return pipelines::acoustic_mesh_trajectory(read_mesh(mp.string()), mp.string(), elements);
  }
  if (c.center.empty() && !env.studied.defined)
    throw InputError(path, line_of(t), "trajectory.center",
                     "no centre: give trajectory.center or a cell with a studied_object");
  const Vec3 center = c.center.empty() ? env.studied.center() : Vec3(c.center[0], c.center[1], c.center[2]);
  try {
    return pipelines::acoustic_sphere_trajectory(c.diameter, c.resolution, center, elements);
  } catch (const InputError& e) {
    const char* key = e.field() == "diameter_m" ? "diameter" : "resolution";
    throw InputError(path, at(key), std::string("trajectory.") + key, e.message(), e.value());
  }
}

// ---- collection ----

CollectedMeasurements collect_acoustic_campaign(const std::string& dir) {
  const std::string cpath = exec::campaign_record_path(dir);
  CollectedMeasurements c;
  exec::StoreOptions store;
  store.accepted_formats = {"metrobot-campaign/1"};
  c.campaign = exec::read_campaign_record(dir, store);  // verified: format and definition hash
  const json& def = c.campaign.at("definition");
  if (def["options"]["device"].value("type", std::string()) != "microphone")
    throw InputError(cpath, 0, "device.type", "not an acoustic campaign (device type is not microphone)",
                     def["options"]["device"].value("type", std::string()));
  std::vector<int> ids;
  for (const auto& w : def["waypoints"]) ids.push_back(w["id"].get<int>());
  const auto state = exec::replay(exec::Journal::read(dir), ids);
  for (const auto& m : state.measured) {
    c.measured_waypoints.push_back(m.waypoint);
    for (const auto& [rel, sha] : m.files) {
      const std::string p = (fs::path(dir) / rel).string();
      if (!fs::exists(p)) throw InputError(p, 0, "", fmt::format("data file of waypoint {} is missing", m.waypoint));
      const std::string text = read_text_file(p);
      if (sha256_hex(text) != sha)
        throw InputError(p, 0, "sha256",
                         fmt::format("data file of waypoint {} does not match its journal checksum", m.waypoint));
      for (auto& s : parse_measurements_csv(text, p)) c.samples.push_back(s);
    }
  }
  c.skipped = state.skipped;
  c.failed = state.failed;
  c.pending = state.pending;
  return c;
}

pipelines::CollectSummary run_acoustic_collect(const std::string& dir, const std::string& out) {
  if (out.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  const CollectedMeasurements c = collect_acoustic_campaign(dir);
  if (c.samples.empty()) throw InputError(dir, 0, "--journal", "the campaign has no measured waypoint yet");
  pipelines::CollectSummary s;
  s.journal = dir;
  s.output = out;
  s.measured = c.measured_waypoints.size();
  s.samples = c.samples.size();
  s.skipped = c.skipped;
  s.failed = c.failed.size();
  s.pending = c.pending.size();
  s.device = c.campaign["definition"]["options"]["device"];
  s.campaign_id = c.campaign["definition"].value("campaign_id", std::string());
  write_file_atomic(out, format_measurements_csv(c.samples));
  write_file_atomic(sidecar_path(out), s.to_json().dump(2) + "\n");
  return s;
}

}  // namespace metrobot::jobs
