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
#include "metrobot/execution/hash.hpp"
#include "metrobot/execution/journal.hpp"
#include "metrobot/execution/simulated.hpp"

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

// ---- microphone device ----

namespace {

double get_number(const json& v, const std::string& key, const std::string& src) {
  if (!v.is_number()) throw InputError(src, 0, "device." + key, "must be a number", v.dump());
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw InputError(src, 0, "device." + key, "must be finite", v.dump());
  return x;
}

std::string get_string(const json& v, const std::string& key, const std::string& src) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number()) return v.dump();  // e.g. `frequencies: 1000`
  throw InputError(src, 0, "device." + key, "must be a string", v.dump());
}

class SimulatedMicrophoneDevice final : public exec::MeasurementDevice {
 public:
  explicit SimulatedMicrophoneDevice(MicrophoneDeviceOptions o) : o_(std::move(o)), sources_(parse_source_spec(o_.source, "device.source")) {}
  std::string name() const override { return "simulated-microphone"; }
  double settle_time_s() const override { return o_.settle_time_s * o_.time_scale; }

  exec::MeasurementReply measure(const exec::MeasurementRequest& req) override {
    exec::MeasurementReply r;
    std::this_thread::sleep_for(std::chrono::duration<double>(o_.measure_time_s * o_.time_scale));
    // Draws depend on (seed, waypoint) only: a retried or resumed waypoint
    // measures the same (the journal then holds exactly one reading).
    Rng rng(o_.seed * 1000003ULL + static_cast<unsigned long>(req.waypoint_id) * 7919ULL + 17ULL);
    const Vec3 commanded = req.T_base_tool.translation();
    const Vec3 placed = o_.true_arm && req.q.size() > 0 ? Vec3(o_.true_arm->tool_pose(req.q).translation()) : commanded;
    const Vec3 actual = perturb_positions({placed}, o_.microphone.sigma_position_m, rng)[0];
    std::vector<PressureSample> rows;
    for (double f : o_.frequencies_hz) {
      const cd p = pressure(sources_, actual, f, o_.medium);
      if (!std::isfinite(p.real()) || !std::isfinite(p.imag())) {
        r.status = exec::MeasureStatus::Failed;
        r.message = fmt::format("the microphone at ({:.4f}, {:.4f}, {:.4f}) m is inside or on a source", actual.x(),
                                actual.y(), actual.z());
        return r;
      }
      rows.push_back({commanded, f, add_measurement_noise(p, o_.microphone, rng)});
    }
    const std::string file = fmt::format("wp_{:05d}.csv", req.waypoint_id);
    const std::string content = format_measurements_csv(rows);
    try {
      exec::write_file_durable(req.data_dir, file, content);
    } catch (const std::exception& e) {
      r.status = exec::MeasureStatus::Failed;
      r.message = e.what();
      return r;
    }
    r.status = exec::MeasureStatus::Ok;
    r.files.push_back({file, exec::sha256_hex(content)});
    r.metadata = {{"frequencies", rows.size()}, {"max_abs_pa", std::abs(rows.empty() ? cd(0) : rows[0].pressure_pa)}};
    return r;
  }

  void set_true_arm(std::shared_ptr<const TrueArm> arm) { o_.true_arm = std::move(arm); }

 private:
  MicrophoneDeviceOptions o_;
  std::vector<Source> sources_;
};

}  // namespace

MicrophoneDeviceOptions MicrophoneDeviceOptions::from_json(const json& j, const std::string& src) {
  if (!j.is_object()) throw InputError(src, 0, "device", "must be a mapping", j.dump());
  MicrophoneDeviceOptions o;
  bool have_source = false, have_freq = false;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    const json& v = it.value();
    if (k == "type") continue;
    if (k == "source") {
      o.source = get_string(v, k, src);
      (void)parse_source_spec(o.source, "device.source");
      have_source = true;
    } else if (k == "frequencies") {
      o.frequencies_hz = parse_frequency_list(get_string(v, k, src), "device.frequencies");
      have_freq = true;
    } else if (k == "sigma_position") {
      o.microphone.sigma_position_m = get_number(v, k, src);
    } else if (k == "sigma_measure") {
      o.microphone.sigma_measure = get_number(v, k, src);
    } else if (k == "biased") {
      if (!v.is_boolean()) throw InputError(src, 0, "device.biased", "must be true or false", v.dump());
      o.microphone.biased = v.get<bool>();
    } else if (k == "sound_speed") {
      o.medium.sound_speed_m_s = get_number(v, k, src);
    } else if (k == "density") {
      o.medium.density_kg_m3 = get_number(v, k, src);
    } else if (k == "settle_time_s") {
      o.settle_time_s = get_number(v, k, src);
    } else if (k == "measure_time_s") {
      o.measure_time_s = get_number(v, k, src);
    } else if (k == "seed") {
      if (!v.is_number_integer() || v.get<long>() < 0)
        throw InputError(src, 0, "device.seed", "must be a non-negative integer", v.dump());
      o.seed = v.get<unsigned long>();
    } else {
      throw InputError(src, 0, "device." + k,
                       "unknown key for a microphone (source, frequencies, sigma_position, sigma_measure, biased, "
                       "sound_speed, density, settle_time_s, measure_time_s, seed)");
    }
  }
  if (!have_source) throw InputError(src, 0, "device.source", "a microphone campaign needs a source spec");
  if (!have_freq) throw InputError(src, 0, "device.frequencies", "a microphone campaign needs frequencies (Hz)");
  try {
    o.microphone.validate();
    o.medium.validate();
  } catch (const InputError& e) {
    std::string f = e.field();
    if (f == "--sigma-position") f = "device.sigma_position";
    else if (f == "--sigma-measure") f = "device.sigma_measure";
    else if (f == "--sound-speed") f = "device.sound_speed";
    else if (f == "--density") f = "device.density";
    throw InputError(src, 0, f, e.message(), e.value());
  }
  if (o.settle_time_s < 0) throw InputError(src, 0, "device.settle_time_s", "must be >= 0");
  if (o.measure_time_s < 0) throw InputError(src, 0, "device.measure_time_s", "must be >= 0");
  return o;
}

json MicrophoneDeviceOptions::to_json() const {
  return {{"type", "microphone"},
          {"source", source},
          {"frequencies_hz", frequencies_hz},
          {"sigma_position_m", microphone.sigma_position_m},
          {"sigma_measure", microphone.sigma_measure},
          {"biased", microphone.biased},
          {"sound_speed_m_s", medium.sound_speed_m_s},
          {"density_kg_m3", medium.density_kg_m3},
          {"seed", seed}};
}

std::unique_ptr<exec::MeasurementDevice> make_microphone_device(const MicrophoneDeviceOptions& o) {
  return std::make_unique<SimulatedMicrophoneDevice>(o);
}

bool attach_true_arm(exec::MeasurementDevice& device, std::shared_ptr<const TrueArm> arm) {
  auto* mic = dynamic_cast<SimulatedMicrophoneDevice*>(&device);
  if (mic) mic->set_true_arm(std::move(arm));
  return mic != nullptr;
}

// ---- collection ----

CollectedMeasurements collect_acoustic_campaign(const std::string& dir) {
  const std::string cpath = (fs::path(dir) / "campaign.json").string();
  if (!fs::exists(cpath))
    throw InputError(dir, 0, "--journal", "holds no campaign (no campaign.json); start one with `metrobot campaign run`");
  CollectedMeasurements c;
  try {
    c.campaign = json::parse(read_text_file(cpath));
  } catch (const json::exception& e) {
    throw InputError(cpath, 0, "", std::string("corrupt campaign file: ") + e.what());
  }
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
      if (exec::sha256_hex(text) != sha)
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
