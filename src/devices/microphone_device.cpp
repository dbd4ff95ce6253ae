// The simulated microphone (device type `microphone`).
#include "metrobot/devices/microphone_device.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include <fmt/format.h>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"

namespace metrobot::dev {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace metrobot::acoustics;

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

class SimulatedMicrophoneDevice final : public exec::MeasurementDevice, public UsesArmTruth {
 public:
  explicit SimulatedMicrophoneDevice(MicrophoneDeviceOptions o)
      : o_(std::move(o)), sources_(parse_source_spec(o_.source, "device.source")) {}
  std::string name() const override { return "simulated-microphone"; }
  double settle_time_s() const override { return o_.settle_time_s * o_.time_scale; }

  exec::MeasurementReply measure(const exec::MeasurementRequest& req) override {
    exec::MeasurementReply r;
    std::this_thread::sleep_for(std::chrono::duration<double>(o_.measure_time_s * o_.time_scale));
    // Draws depend on (seed, waypoint) only: a retried or resumed waypoint
    // measures the same (the journal then holds exactly one reading).
    Rng rng(o_.seed * 1000003ULL + static_cast<unsigned long>(req.waypoint_id) * 7919ULL + 17ULL);
    const Vec3 commanded = req.T_base_tool.translation();
    const Vec3 placed =
        o_.arm.true_mount && req.q.size() > 0 ? Vec3(o_.arm.true_mount(req.q).translation()) : commanded;
    const Vec3 actual = perturb_positions({placed}, o_.microphone.sigma_position_m, rng)[0];
    if (o_.probe == ProbeKind::Pu) return measure_pu(req, commanded, actual, rng);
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
      write_file_atomic((fs::path(req.data_dir) / file).string(), content);
    } catch (const std::exception& e) {
      r.status = exec::MeasureStatus::Failed;
      r.message = e.what();
      return r;
    }
    r.status = exec::MeasureStatus::Ok;
    r.files.push_back({file, sha256_hex(content)});
    r.metadata = {{"frequencies", rows.size()}, {"max_abs_pa", std::abs(rows.empty() ? cd(0) : rows[0].pressure_pa)}};
    return r;
  }

  /// probe: pu. The velocity along the axis the probe really has (the true
  /// arm's tool z axis), the file records the commanded position and axis.
  exec::MeasurementReply measure_pu(const exec::MeasurementRequest& req, const Vec3& commanded, const Vec3& actual,
                                    Rng& rng) {
    exec::MeasurementReply r;
    const Vec3 axis = req.T_base_tool.linear().col(2).normalized();
    const Vec3 true_axis =
        o_.arm.true_mount && req.q.size() > 0 ? Vec3(o_.arm.true_mount(req.q).linear().col(2).normalized()) : axis;
    PuProbeOptions po;
    po.microphone = o_.microphone;
    po.sigma_velocity = o_.sigma_velocity;
    std::vector<PuSample> rows;
    for (double f : o_.frequencies_hz) {
      const PuReading u = pu_probe_reading(sources_, actual, true_axis, f, o_.medium, po, rng);
      if (!std::isfinite(std::abs(u.pressure_pa)) || !std::isfinite(std::abs(u.velocity_m_s))) {
        r.status = exec::MeasureStatus::Failed;
        r.message = fmt::format("the probe at ({:.4f}, {:.4f}, {:.4f}) m is inside or on a source", actual.x(),
                                actual.y(), actual.z());
        return r;
      }
      rows.push_back({commanded, axis, f, u.pressure_pa, u.velocity_m_s});
    }
    const std::string file = fmt::format("wp_{:05d}.csv", req.waypoint_id);
    const std::string content = format_pu_csv(rows);
    try {
      write_file_atomic((fs::path(req.data_dir) / file).string(), content);
    } catch (const std::exception& e) {
      r.status = exec::MeasureStatus::Failed;
      r.message = e.what();
      return r;
    }
    r.status = exec::MeasureStatus::Ok;
    r.files.push_back({file, sha256_hex(content)});
    r.metadata = {{"frequencies", rows.size()},
                  {"max_abs_pa", std::abs(rows.empty() ? cd(0) : rows[0].pressure_pa)},
                  {"probe", "pu"}};
    return r;
  }

  void set_arm_truth(ArmTruth truth) override { o_.arm = std::move(truth); }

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
    } else if (k == "probe") {
      try {
        o.probe = parse_probe_kind(get_string(v, k, src), "device.probe");
      } catch (const InputError& e) {
        throw InputError(src, 0, e.field(), e.message(), e.value());
      }
    } else if (k == "sigma_velocity") {
      o.sigma_velocity = get_number(v, k, src);
    } else {
      throw InputError(src, 0, "device." + k,
                       "unknown key for a microphone (source, frequencies, sigma_position, sigma_measure, biased, "
                       "sound_speed, density, settle_time_s, measure_time_s, seed, probe, sigma_velocity)");
    }
  }
  if (!have_source) throw InputError(src, 0, "device.source", "a microphone campaign needs a source spec");
  if (!have_freq) throw InputError(src, 0, "device.frequencies", "a microphone campaign needs frequencies (Hz)");
  try {
    o.microphone.validate();
    o.medium.validate();
  } catch (const InputError& e) {
    std::string f = e.field();
    if (f == "sigma_position_m")
      f = "device.sigma_position";
    else if (f == "sigma_measure")
      f = "device.sigma_measure";
    else if (f == "sound_speed_m_s")
      f = "device.sound_speed";
    else if (f == "density_kg_m3")
      f = "device.density";
    throw InputError(src, 0, f, e.message(), e.value());
  }
  if (!(std::isfinite(o.sigma_velocity) && o.sigma_velocity >= 0))
    throw InputError(src, 0, "device.sigma_velocity", "must be >= 0 (relative, 0.01 = 1 %)");
  if (o.settle_time_s < 0) throw InputError(src, 0, "device.settle_time_s", "must be >= 0");
  if (o.measure_time_s < 0) throw InputError(src, 0, "device.measure_time_s", "must be >= 0");
  return o;
}

json MicrophoneDeviceOptions::to_json() const {
  json j = {{"type", "microphone"},
            {"source", source},
            {"frequencies_hz", frequencies_hz},
            {"sigma_position_m", microphone.sigma_position_m},
            {"sigma_measure", microphone.sigma_measure},
            {"biased", microphone.biased},
            {"sound_speed_m_s", medium.sound_speed_m_s},
            {"density_kg_m3", medium.density_kg_m3},
            {"seed", seed}};
  if (probe == ProbeKind::Pu) {  // only then: a pressure campaign's record is unchanged
    j["probe"] = to_string(probe);
    j["sigma_velocity"] = sigma_velocity;
  }
  return j;
}

std::unique_ptr<exec::MeasurementDevice> make_microphone_device(const MicrophoneDeviceOptions& o) {
  return std::make_unique<SimulatedMicrophoneDevice>(o);
}

}  // namespace metrobot::dev
