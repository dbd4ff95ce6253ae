// The simulated optical tracker (device type `tracker`, tracker_device.hpp).
#include "metrobot/devices/tracker_device.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include <fmt/format.h>

#include "device_options.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "tracker_file.hpp"

namespace metrobot::dev {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

class SimulatedTrackerDevice final : public exec::MeasurementDevice, public UsesArmTruth {
 public:
  explicit SimulatedTrackerDevice(TrackerDeviceOptions o) : o_(std::move(o)) {}
  std::string name() const override { return "simulated-tracker"; }
  double settle_time_s() const override { return o_.settle_time_s * o_.time_scale; }
  void set_arm_truth(ArmTruth truth) override { o_.arm = std::move(truth); }

  exec::MeasurementReply measure(const exec::MeasurementRequest& req) override {
    std::this_thread::sleep_for(std::chrono::duration<double>(o_.measure_time_s * o_.time_scale));
    // Draws depend on (seed, waypoint) only: a retried or resumed waypoint reads the same.
    Rng rng(o_.seed * 1000003ULL + static_cast<unsigned long>(req.waypoint_id) * 7919ULL + 29ULL);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    const Iso3 flange = o_.arm.true_flange && req.q.size() > 0 ? Iso3(o_.arm.true_flange(req.q)) : req.T_base_tool;
    const Iso3 T = o_.T_tracker_base * flange;
    std::vector<detail::TrackedMarker> markers;
    for (const Vec3& m : o_.markers) {
      const Vec3 truth = T * m;
      std::vector<Vec3> frames;
      for (int f = 0; f < o_.frames; ++f) frames.push_back(truth + random_normal3(rng, o_.noise_m));
      detail::TrackedMarker t = detail::tracked_marker(frames, true);
      // Per marker and configuration, as calibration/simulation.hpp draws them.
      if (o_.outlier_probability > 0 && U(rng) < o_.outlier_probability)
        t.mean += o_.outlier_magnitude_m * random_normal3(rng, 1.0).normalized();
      if (o_.occlusion_probability > 0 && U(rng) < o_.occlusion_probability) t = detail::tracked_marker({}, false);
      markers.push_back(t);
    }
    return detail::tracker_reply(req, markers, {{"frames", o_.frames}}, "");
  }

 private:
  TrackerDeviceOptions o_;
};

/// truth.json's tracker pose and true markers (calibration/simulation.hpp's true_robot_json).
void read_truth(TrackerDeviceOptions& o) {
  json j;
  try {
    j = json::parse(read_text_file(o.truth_path));
  } catch (const json::exception& e) {
    throw InputError(o.truth_path, 0, "", std::string("not valid JSON: ") + e.what());
  }
  const auto bad = [&](const char* field, const std::string& why) { throw InputError(o.truth_path, 0, field, why); };
  if (!j.is_object() || !j.contains("T_tracker_base") || !j["T_tracker_base"].is_array())
    bad("T_tracker_base", "missing: the tracker frame from the robot base (4x4 rows)");
  o.T_tracker_base = config::transform_from_json(j["T_tracker_base"], o.truth_path, "T_tracker_base");
  if (!j.contains("markers") || !j["markers"].is_array())
    bad("markers", "missing: the true markers (tool-link frame, m)");
  for (const auto& m : j["markers"]) {
    if (!m.is_array() || m.size() != 3 || !m[0].is_number() || !m[1].is_number() || !m[2].is_number())
      bad("markers", "expected [x, y, z] per marker (m)");
    o.markers.emplace_back(m[0].get<double>(), m[1].get<double>(), m[2].get<double>());
    if (!o.markers.back().allFinite()) bad("markers", "expected finite numbers");
  }
  if (o.markers.size() < 3) bad("markers", "at least three markers are needed to tell them apart");
  // The true arm this tracker sees is true.urdf's, rigid: a compliant truth
  // would be measured as if rigid, and the truth would lie.
  if (j.contains("compliance"))
    bad("compliance",
        "this truth has joint compliance (calibrate simulate --compliance), which the simulated tracker cannot "
        "reproduce yet: its arm is the rigid true.urdf");
}

}  // namespace

template <class A>
void TrackerDeviceOptions::serialize(A& a) {
  std::string type = "tracker";  // the registry's selector: read by it, written back
  a("type", type, "device or driver type (registry.hpp)");
  a("truth", truth, "truth.json of calibrate simulate / metrobot run: tracker pose and true markers (required)");
  a("noise_m", noise_m, "per axis and frame, m");
  a("frames", frames, "frames averaged per configuration");
  a("occlusion_probability", occlusion_probability, "per marker and configuration");
  a("outlier_probability", outlier_probability, "per marker and configuration");
  a("outlier_magnitude_m", outlier_magnitude_m, "outlier offset (random direction), m");
  a("settle_time_s", settle_time_s, "simulated s (scaled by driver.time_scale), >= 0");
  a("measure_time_s", measure_time_s, "simulated s (scaled by driver.time_scale), >= 0");
  a("seed", seed, "seed of the noise draws (with the waypoint)");
}

TrackerDeviceOptions TrackerDeviceOptions::from_json(const json& j, const std::string& src) {
  TrackerDeviceOptions o = detail::read_options<TrackerDeviceOptions>(j, "device", src, "the simulated tracker");
  try {
    detail::check_nonnegative(o.noise_m, "device.noise_m");
    detail::check_probability(o.occlusion_probability, "device.occlusion_probability");
    detail::check_probability(o.outlier_probability, "device.outlier_probability");
    detail::check_nonnegative(o.outlier_magnitude_m, "device.outlier_magnitude_m");
    detail::check_nonnegative(o.settle_time_s, "device.settle_time_s");
    detail::check_nonnegative(o.measure_time_s, "device.measure_time_s");
  } catch (const InputError& e) {
    throw InputError(src, 0, e.field(), e.message(), e.value());
  }
  if (o.noise_m > 0.01) throw InputError(src, 0, "device.noise_m", "above 10 mm: units must be metres");
  if (o.frames < 1 || o.frames > 1024) throw InputError(src, 0, "device.frames", "must be in [1, 1024]");
  if (o.truth.empty())
    throw InputError(src, 0, "device.truth",
                     "the simulation truth (truth.json: tracker pose, true markers) is required");
  fs::path p = o.truth;
  if (p.is_relative() && !src.empty()) p = fs::path(src).parent_path() / p;
  o.truth_path = p.lexically_normal().string();
  if (!fs::is_regular_file(o.truth_path)) throw InputError(src, 0, "device.truth", "no such file", o.truth);
  read_truth(o);
  return o;
}

json TrackerDeviceOptions::to_json() const { return config::write_json_config(*this); }

std::unique_ptr<exec::MeasurementDevice> make_tracker_device(const TrackerDeviceOptions& o) {
  return std::make_unique<SimulatedTrackerDevice>(o);
}

}  // namespace metrobot::dev
