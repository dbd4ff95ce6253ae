// The simulated microphone (device type `microphone`).
#include "metrobot/devices/microphone_device.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include <fmt/format.h>

#include "device_options.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"

namespace metrobot::dev {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace metrobot::acoustics;

namespace {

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
    return written(
        req, format_measurements_csv(rows),
        {{"frequencies", rows.size()}, {"max_abs_pa", std::abs(rows.empty() ? cd(0) : rows[0].pressure_pa)}});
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
    return written(req, format_pu_csv(rows),
                   {{"frequencies", rows.size()},
                    {"max_abs_pa", std::abs(rows.empty() ? cd(0) : rows[0].pressure_pa)},
                    {"probe", "pu"}});
  }

  /// The waypoint's file wp_NNNNN.csv written atomically into the data
  /// folder: an Ok reply listing it with its hash, or Failed saying why.
  static exec::MeasurementReply written(const exec::MeasurementRequest& req, const std::string& content,
                                        json metadata) {
    exec::MeasurementReply r;
    const std::string file = fmt::format("wp_{:05d}.csv", req.waypoint_id);
    try {
      write_file_atomic((fs::path(req.data_dir) / file).string(), content);
    } catch (const std::exception& e) {
      r.status = exec::MeasureStatus::Failed;
      r.message = e.what();
      return r;
    }
    r.status = exec::MeasureStatus::Ok;
    r.files.push_back({file, sha256_hex(content)});
    r.metadata = std::move(metadata);
    return r;
  }

  void set_arm_truth(ArmTruth truth) override { o_.arm = std::move(truth); }

 private:
  MicrophoneDeviceOptions o_;
  std::vector<Source> sources_;
};

}  // namespace

template <class A>
void MicrophoneDeviceOptions::serialize(A& a) {
  std::string type = "microphone";  // the registry's selector: read by it, written back
  a("type", type, "device or driver type (registry.hpp)");
  a("source", source, "acoustics::parse_source_spec, base frame (required)");
  const std::string given = detail::frequency_text(frequencies_hz);
  std::string text = given;
  a("frequencies", text, "Hz, comma-separated (required)");
  if (text != given) frequencies_hz = parse_frequency_list(text, "device.frequencies");
  a("sigma_position", microphone.sigma_position_m, "microphone position noise, m per axis");
  a("sigma_measure", microphone.sigma_measure, "relative pressure noise (complex circular)");
  a("biased", microphone.biased, "the seed's amplitude/phase model instead");
  a("sound_speed", medium.sound_speed_m_s, "m/s");
  a("density", medium.density_kg_m3, "kg/m^3");
  a("settle_time_s", settle_time_s, "simulated s (scaled by driver.time_scale), >= 0");
  a("measure_time_s", measure_time_s, "simulated s (scaled by driver.time_scale), >= 0");
  a("seed", seed, "seed of the noise draws (with the waypoint)");
  std::string probe_text = to_string(probe);
  a("probe", probe_text, "pressure or pu (pressure and the particle velocity along the probe axis)");
  probe = parse_probe_kind(probe_text, "device.probe");
  a("sigma_velocity", sigma_velocity, "pu: relative, unbiased noise on the velocity");
}

MicrophoneDeviceOptions MicrophoneDeviceOptions::from_json(const json& j, const std::string& src) {
  MicrophoneDeviceOptions o = detail::read_options<MicrophoneDeviceOptions>(j, "device", src, "a microphone");
  if (o.source.empty()) throw InputError(src, 0, "device.source", "a microphone campaign needs a source spec");
  (void)parse_source_spec(o.source, "device.source");
  if (o.frequencies_hz.empty())
    throw InputError(src, 0, "device.frequencies", "a microphone campaign needs frequencies (Hz)");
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
  json j = config::write_json_config(*this);
  return j;
}

std::unique_ptr<exec::MeasurementDevice> make_microphone_device(const MicrophoneDeviceOptions& o) {
  return std::make_unique<SimulatedMicrophoneDevice>(o);
}

}  // namespace metrobot::dev
