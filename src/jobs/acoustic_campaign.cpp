// Acoustic campaigns on the runner: the acoustic_mesh trajectory, the
// simulated microphone device and collection of the measurements.
#include "metrobot/jobs/acoustic_campaign.hpp"

#include <chrono>
#include <filesystem>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/acoustics/sources.hpp"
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

double yaml_number(const YAML::Node& n, const std::string& path, const std::string& key) {
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v)) throw InputError(path, line_of(n), key, "must be finite", n.Scalar());
    return v;
  } catch (const YAML::Exception&) {
    throw InputError(path, line_of(n), key, "not a number", n.Scalar());
  }
}

}  // namespace

AcousticTrajectory acoustic_trajectory(const YAML::Node& t, const std::string& path, const plan::Environment& env) {
  static const std::set<std::string> keys = {"type", "center", "diameter", "resolution", "mesh", "elements"};
  for (auto it = t.begin(); it != t.end(); ++it) {
    const std::string k = it->first.as<std::string>();
    if (!keys.count(k))
      throw InputError(path, line_of(it->first), "trajectory." + k,
                       "unknown key for type acoustic_mesh (center, diameter, resolution, mesh, elements)");
  }
  AcousticTrajectory a;
  if (t["elements"]) {
    try {
      a.elements = parse_element_kind(t["elements"].as<std::string>(), "trajectory.elements");
    } catch (const InputError& e) {
      throw InputError(path, line_of(t["elements"]), e.field(), e.message(), e.value());
    }
  }
  Vec3 center = Vec3::Zero();
  bool center_given = false;
  if (YAML::Node c = t["center"]) {
    if (!c.IsSequence() || c.size() != 3)
      throw InputError(path, line_of(c), "trajectory.center", "expected [x, y, z] (m)");
    for (int k = 0; k < 3; ++k) center[k] = yaml_number(c[k], path, "trajectory.center");
    center_given = true;
  } else if (env.studied.defined) {
    center = env.studied.center();
    center_given = true;
  }
  if (YAML::Node m = t["mesh"]) {
    if (t["diameter"] || t["resolution"])
      throw InputError(path, line_of(m), "trajectory.mesh", "give either mesh or diameter/resolution, not both");
    fs::path mp = m.as<std::string>();
    if (mp.is_relative()) mp = fs::path(path).parent_path() / mp;
    a.mesh = read_mesh(mp.string());
    a.summary["mesh"] = mp.string();
  } else {
    if (!center_given)
      throw InputError(path, line_of(t), "trajectory.center",
                       "no centre: give trajectory.center or a cell with a studied_object");
    GeodesicSphereOptions so;
    so.center_m = center;
    if (t["diameter"]) so.diameter_m = yaml_number(t["diameter"], path, "trajectory.diameter");
    if (t["resolution"]) so.target_edge_m = yaml_number(t["resolution"], path, "trajectory.resolution");
    try {
      so.validate();
    } catch (const InputError& e) {
      const std::string key = e.field() == "--diameter" ? "diameter" : "resolution";
      throw InputError(path, t[key] ? line_of(t[key]) : line_of(t), "trajectory." + key, e.message(), e.value());
    }
    int nu = 0;
    a.mesh = geodesic_sphere(so, &nu);
    a.summary["sphere"] = {{"diameter_m", so.diameter_m}, {"target_edge_m", so.target_edge_m}, {"frequency", nu},
                           {"center_m", {center.x(), center.y(), center.z()}}};
  }
  const auto pts = measurement_points(a.mesh, a.elements);
  for (size_t i = 0; i < pts.size(); ++i) {
    plan::MeasurementPose p;
    p.id = static_cast<int>(i);
    p.T_base_sensor = pts[i].T_base_probe;
    a.poses.push_back(p);
  }
  a.summary["elements"] = to_string(a.elements);
  a.summary["points"] = pts.size();
  return a;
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
        throw InputError(p, 0, "sha256", fmt::format("data file of waypoint {} does not match its journal checksum", m.waypoint));
      for (auto& s : parse_measurements_csv(text, p)) c.samples.push_back(s);
    }
  }
  c.skipped = state.skipped;
  c.failed = state.failed;
  c.pending = state.pending;
  return c;
}

json run_acoustic_collect(const std::string& dir, const std::string& out) {
  if (out.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  const CollectedMeasurements c = collect_acoustic_campaign(dir);
  if (c.samples.empty()) throw InputError(dir, 0, "--journal", "the campaign has no measured waypoint yet");
  json side;
  side["convention"] = kConvention;
  side["journal"] = dir;
  side["measured"] = c.measured_waypoints.size();
  side["samples"] = c.samples.size();
  json sk = json::array();
  for (const auto& [w, why] : c.skipped) sk.push_back({{"waypoint", w}, {"reason", why}});
  side["skipped"] = sk;
  side["failed"] = c.failed.size();
  side["pending"] = c.pending.size();
  side["device"] = c.campaign["definition"]["options"]["device"];
  side["campaign_id"] = c.campaign["definition"].value("campaign_id", std::string());
  write_file_atomic(out, format_measurements_csv(c.samples));
  write_file_atomic(sidecar_path(out), side.dump(2) + "\n");
  return side;
}

}  // namespace metrobot::jobs
