// The simulated depth camera (device type `depth_camera`).
#include "metrobot/devices/depth_camera_device.hpp"

#include <chrono>
#include <filesystem>
#include <thread>

#include "device_options.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/scan/frame_io.hpp"
#include "metrobot/scan/objects.hpp"
#include "metrobot/scan/raycast.hpp"

namespace metrobot::dev {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

class DepthCameraDevice final : public exec::MeasurementDevice, public UsesArmTruth {
 public:
  DepthCameraDevice(DepthCameraDeviceOptions o, scan::DepthCameraModel model, scan::TriMesh scene)
      : o_(std::move(o)), model_(std::move(model)), scene_(std::move(scene)) {}
  std::string name() const override { return "simulated-depth-camera:" + model_.name; }
  double settle_time_s() const override { return o_.settle_time_s * o_.time_scale; }
  void set_arm_truth(ArmTruth truth) override { o_.arm = std::move(truth); }

  exec::MeasurementReply measure(const exec::MeasurementRequest& req) override {
    exec::MeasurementReply rep;
    if (o_.measure_time_s > 0)
      std::this_thread::sleep_for(std::chrono::duration<double>(o_.measure_time_s * o_.time_scale));
    try {
      const Iso3 T_true = o_.arm.true_mount ? o_.arm.true_mount(req.q) : req.T_base_tool;
      // One stream per waypoint: a retry or a resumed campaign reproduces the frame.
      Rng rng(o_.seed * 1000003ul + static_cast<unsigned long>(req.waypoint_id));
      scan::DepthFrame f = scan::render(model_, scene_, T_true * o_.T_tool_camera, rng, 2);
      Iso3 reported = o_.arm.reported_mount ? o_.arm.reported_mount(req.q) : req.T_base_tool;
      if (o_.sigma_translation_m > 0 || o_.sigma_rotation_rad > 0) {
        reported.linear() = random_small_rotation(rng, o_.sigma_rotation_rad) * reported.linear();
        reported.translation() += random_normal3(rng, o_.sigma_translation_m);
      }
      f.T_base_flange = reported;
      f.q_rad.assign(req.q.data(), req.q.data() + req.q.size());
      f.index = req.waypoint_id;
      scan::write_frame(req.data_dir, f);
      for (const std::string& n : {scan::frame_depth_name(f.index), scan::frame_json_name(f.index)})
        rep.files.push_back({n, sha256_file((fs::path(req.data_dir) / n).string())});
      rep.status = exec::MeasureStatus::Ok;
      long valid = 0;
      for (float z : f.depth_m) valid += z > 0;
      rep.metadata = {{"valid_pixels", valid}};
    } catch (const std::exception& e) {
      rep.status = exec::MeasureStatus::Failed;
      rep.message = e.what();
    }
    return rep;
  }

 private:
  DepthCameraDeviceOptions o_;
  scan::DepthCameraModel model_;
  scan::MeshBvh scene_;
};

}  // namespace

template <class A>
void DepthCameraDeviceOptions::serialize(A& a) {
  std::string type = "depth_camera";  // the registry's selector: read by it, written back
  a("type", type, "device or driver type (registry.hpp)");
  a("camera", camera, "camera preset: d435 or d405");
  a("min_range_m", min_range_m, "near clip (m)");
  a("max_range_m", max_range_m, "far clip (m; -1: the preset's)");
  a("noise", noise, "stereo depth noise, dropouts and flying pixels (false: ideal depth)");
  a("object", object, "scan::reference_object spec or a mesh file (relative to the YAML)");
  a("object_size_m", object_size_m, "largest extent after scaling (0: keep)");
  config::pose6(a, "object_pose", "device.object_pose", T_base_object, "T_base_object [x, y, z, roll, pitch, yaw]");
  config::pose6(a, "T_tool_camera", "device.T_tool_camera", T_tool_camera, "the camera on the tool link (truth)");
  a("sigma_translation_m", sigma_translation_m, "noise of the reported mount pose, per axis (m)");
  a("sigma_rotation_rad", sigma_rotation_rad, "noise of the reported mount pose, per axis (rad)");
  a("settle_time_s", settle_time_s, "simulated s (scaled by driver.time_scale)");
  a("measure_time_s", measure_time_s, "simulated s (scaled by driver.time_scale)");
  a("seed", seed, "seed of the frames' noise (with the waypoint)");
}

DepthCameraDeviceOptions DepthCameraDeviceOptions::from_json(const json& section, const std::string& config_path) {
  DepthCameraDeviceOptions o =
      detail::read_options<DepthCameraDeviceOptions>(section, "device", config_path, "a depth camera");
  // A mesh file named relative to the configuration (built-in specs contain ':' or are names).
  const fs::path p(o.object);
  if (p.is_relative() && p.has_extension() && o.object.find(':') == std::string::npos && !config_path.empty()) {
    const fs::path near = fs::path(config_path).parent_path() / p;
    if (fs::exists(near)) o.object = near.lexically_normal().string();
  }
  for (const auto& [v, key] : {std::pair{o.sigma_translation_m, "sigma_translation_m"},
                               {o.sigma_rotation_rad, "sigma_rotation_rad"},
                               {o.settle_time_s, "settle_time_s"},
                               {o.measure_time_s, "measure_time_s"},
                               {o.object_size_m, "object_size_m"}})
    if (v < 0) throw InputError(config_path, 0, std::string("device.") + key, "must be >= 0", std::to_string(v));
  return o;
}

json DepthCameraDeviceOptions::to_json() const {
  json j = config::write_json_config(*this);
  return j;
}

scan::DepthCameraModel DepthCameraDeviceOptions::camera_model() const {
  scan::DepthCameraModel cam = scan::DepthCameraModel::preset(camera, "device.camera");
  cam.intrinsics.min_range_m = min_range_m;
  if (max_range_m > 0) cam.intrinsics.max_range_m = max_range_m;
  cam.noise = noise;
  cam.validate();
  return cam;
}

scan::TriMesh DepthCameraDeviceOptions::scene_mesh() const {
  scan::TriMesh m = scan::reference_object(object, "device.object", bunny_path);
  if (object_size_m > 0) m = scan::scaled_to_size(m, object_size_m);
  return scan::transformed(m, T_base_object);
}

std::unique_ptr<exec::MeasurementDevice> make_depth_camera_device(const DepthCameraDeviceOptions& o) {
  return std::make_unique<DepthCameraDevice>(o, o.camera_model(), o.scene_mesh());
}

}  // namespace metrobot::dev
