#include "metrobot/devices/simulated_file_device.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <thread>

#include <fmt/format.h>

#include "device_options.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"

namespace fs = std::filesystem;

namespace metrobot::dev {

using exec::MeasurementReply;
using exec::MeasurementRequest;
using exec::MeasureStatus;

using detail::check_nonnegative;
using detail::check_positive;
using detail::check_probability;

void SimulatedDeviceOptions::validate() const {
  check_nonnegative(settle_time_s, "device.settle_time_s");
  check_nonnegative(measure_time_s, "device.measure_time_s");
  check_probability(failure_probability, "device.failure_probability");
  check_positive(time_scale, "device.time_scale");
}

template <class A>
void SimulatedDeviceOptions::serialize(A& a) {
  std::string type = "simulated";  // the registry's selector: read by it, written back
  a("type", type, "device or driver type (registry.hpp)");
  a("settle_time_s", settle_time_s, "simulated settle time after the robot stops (s), >= 0");
  a("measure_time_s", measure_time_s, "simulated time of one measurement (s), >= 0");
  a("failure_probability", failure_probability, "per attempt, [0, 1)");
  a("seed", seed, "seed of the failure draws and the fake readings");
}

SimulatedDeviceOptions SimulatedDeviceOptions::from_json(const nlohmann::json& section, const std::string& source) {
  return detail::read_options<SimulatedDeviceOptions>(section, "device", source, "the simulated device");
}

nlohmann::json SimulatedDeviceOptions::config_json() const { return config::write_json_config(*this); }

nlohmann::json SimulatedDeviceOptions::to_json() const {
  nlohmann::json j = config_json();
  j["time_scale"] = time_scale;
  return j;
}

SimulatedFileDevice::SimulatedFileDevice(SimulatedDeviceOptions options) : opt_(options), rng_(options.seed) {
  opt_.validate();
}

std::string SimulatedFileDevice::file_name(int waypoint_id) { return fmt::format("wp_{:05d}.json", waypoint_id); }

MeasurementReply SimulatedFileDevice::measure(const MeasurementRequest& req) {
  MeasurementReply r;
  std::this_thread::sleep_for(std::chrono::duration<double>(opt_.measure_time_s * opt_.time_scale));
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> N(0.0, 1e-4);
  if (U(rng_) < opt_.failure_probability) {
    r.status = MeasureStatus::Failed;
    r.message = fmt::format("simulated device failure (attempt {})", req.attempt);
    return r;
  }
  const Eigen::Vector3d p = req.T_base_tool.translation();
  nlohmann::json pose = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < 4; ++j) row.push_back(req.T_base_tool.matrix()(i, j));
    pose.push_back(row);
  }
  nlohmann::json j = {{"campaign_id", req.campaign_id},
                      {"waypoint", req.waypoint_id},
                      {"attempt", req.attempt},
                      {"device", name()},
                      {"T_base_tool", pose},
                      {"q_rad", std::vector<double>(req.q.data(), req.q.data() + req.q.size())},
                      {"reading", {{"range_m", p.norm() + N(rng_)}, {"unit", "m"}}}};
  const std::string name = file_name(req.waypoint_id);
  const std::string content = j.dump(1) + "\n";
  try {
    write_file_atomic((fs::path(req.data_dir) / name).string(), content);
  } catch (const std::exception& e) {
    r.status = MeasureStatus::Failed;
    r.message = e.what();
    return r;
  }
  r.status = MeasureStatus::Ok;
  r.files.push_back({name, sha256_hex(content)});
  r.metadata = {{"range_m", j["reading"]["range_m"]}};
  return r;
}

}  // namespace metrobot::dev
