// The devices registry (registry.hpp): names round-trip, unknown types are
// refused listing the registered ones, every type is made from its section
// with the errors naming device.<key>; the depth camera renders its object
// where the geometry says and follows the arm's truth.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"
#include "metrobot/devices/arm_truth.hpp"
#include "metrobot/devices/registry.hpp"
#include "metrobot/scan/frame_io.hpp"
#include "test_util.hpp"

using namespace metrobot;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return std::string(e.what()) + " [field " + e.field() + "]";
  }
  return "(no error)";
}

/// Depth of the image centre pixel (the optical axis), 0 when no return.
double centre_depth(const scan::DepthFrame& f) {
  const int u = f.intrinsics.width / 2, v = f.intrinsics.height / 2;
  return f.depth_m[size_t(v) * f.intrinsics.width + u];
}

}  // namespace

TEST(DeviceRegistry, NamesRoundTripAndUnknownTypesListTheRegisteredOnes) {
  for (const auto& n : dev::device_type_names()) EXPECT_EQ(dev::to_string(dev::device_type_from_string(n)), n);
  for (const auto& n : dev::driver_type_names()) EXPECT_EQ(dev::to_string(dev::driver_type_from_string(n)), n);
  EXPECT_EQ(dev::device_type_names(), (std::vector<std::string>{"simulated", "service", "microphone", "depth_camera",
                                                                "soundcard", "natnet", "tracker"}));
  std::string m = error_of([] { dev::device_type_from_string("microphon"); });
  EXPECT_NE(m.find("[field device.type]"), std::string::npos) << m;
  EXPECT_NE(m.find("registered: simulated, service, microphone, depth_camera, soundcard, natnet, tracker"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("did you mean 'microphone'"), std::string::npos) << m;
  m = error_of([] { (void)dev::make_driver("ur10e-rtde", {}, testutil::panda()); });
  EXPECT_NE(m.find("[field driver.type]"), std::string::npos) << m;
  EXPECT_NE(m.find("registered: simulated"), std::string::npos) << m;
}

TEST(DeviceRegistry, EveryTypeIsMadeFromItsSectionAndBadKeysAreNamed) {
  dev::DeviceConfig sim;
  sim.section = {{"settle_time_s", 0.5}, {"seed", 7}};
  sim.time_scale = 0.1;
  auto d = dev::make_device("simulated", sim);
  EXPECT_EQ(d->name(), "simulated-file");
  EXPECT_DOUBLE_EQ(d->settle_time_s(), 0.5 * 0.1);  // simulated time at the driver's pace
  EXPECT_EQ(dev::device_record(dev::DeviceType::Simulated, sim)["time_scale"], 0.1);
  dev::DeviceConfig mic;
  mic.section = {{"source", "monopole:0.5,0,0.4"}, {"frequencies", "1000"}, {"settle_time_s", 0.2}};
  mic.time_scale = 0.5;
  d = dev::make_device(dev::DeviceType::Microphone, mic);
  EXPECT_EQ(d->name(), "simulated-microphone");
  EXPECT_DOUBLE_EQ(d->settle_time_s(), 0.1);
  dev::DeviceConfig cam;
  cam.section = {{"object", "sphere:0.05"}, {"camera", "d405"}};
  d = dev::make_device(dev::DeviceType::DepthCamera, cam);
  EXPECT_EQ(d->name(), "simulated-depth-camera:d405");

  dev::DeviceConfig bad = sim;
  bad.section["setle_time_s"] = 1;
  std::string m = error_of([&] { (void)dev::make_device("simulated", bad); });
  EXPECT_NE(m.find("[field device.setle_time_s]"), std::string::npos) << m;
  EXPECT_NE(m.find("did you mean 'settle_time_s'"), std::string::npos) << m;
  bad = cam;
  bad.section["object_pose"] = {0.4, 0, 0.1};
  m = error_of([&] { dev::check_device_config(dev::DeviceType::DepthCamera, bad); });
  EXPECT_NE(m.find("[field device.object_pose]"), std::string::npos) << m;
  bad = cam;
  bad.section["camera"] = "kinect";
  EXPECT_NE(
      error_of([&] { dev::check_device_config(dev::DeviceType::DepthCamera, bad); }).find("[field device.camera]"),
      std::string::npos);
  bad = cam;
  bad.section["noise"] = "yes";
  EXPECT_NE(error_of([&] { dev::check_device_config(dev::DeviceType::DepthCamera, bad); }).find("[field device.noise]"),
            std::string::npos);

  dev::DriverConfig drv;
  drv.section = {{"time_scale", 0.01}, {"seed", 2}};
  drv.q_start = testutil::home();
  auto r = dev::make_driver(dev::DriverType::Simulated, drv, testutil::panda());
  EXPECT_EQ(r->name(), "simulated");
  EXPECT_EQ(r->dof(), 7);
  EXPECT_LT((r->joint_state() - testutil::home()).norm(), 1e-15);
  EXPECT_EQ(dev::driver_record(dev::DriverType::Simulated, drv)["acceleration_limit_rad_s2"], 10.0);
  drv.section["timeout_probability"] = 1.5;
  EXPECT_NE(error_of([&] {
              dev::check_driver_config(dev::DriverType::Simulated, drv);
            }).find("[field driver.timeout_probability]"),
            std::string::npos);
  drv.section.erase("timeout_probability");
  drv.q_start = Eigen::VectorXd::Zero(6);
  EXPECT_NE(error_of([&] { (void)dev::make_driver("simulated", drv, testutil::panda()); }).find("[field robot.home]"),
            std::string::npos);
}

TEST(DeviceRegistry, DepthCameraSeesItsObjectAtTheGeometricDepthAndFollowsTheTrueArm) {
  const std::string dir = testutil::temp_dir("depthdev");
  // An ideal camera 0.30 m in front of a 5 cm sphere along its optical axis
  // (z): the centre pixel sees the sphere's near pole at 0.25 m.
  dev::DeviceConfig cfg;
  cfg.section = {{"object", "sphere:0.05"},
                 {"object_size_m", 0},
                 {"object_pose", {0.5, 0.0, 0.3, 0, 0, 0}},
                 {"noise", false},
                 {"seed", 3}};
  auto cam = dev::make_device(dev::DeviceType::DepthCamera, cfg);
  exec::MeasurementRequest req;
  req.waypoint_id = 2;
  req.data_dir = dir;
  req.T_base_tool = make_transform(Vec3(0.2, 0.0, 0.3), Vec3(0, M_PI / 2, 0));  // z axis along +x
  req.q = Eigen::VectorXd::Zero(7);
  auto rep = cam->measure(req);
  ASSERT_EQ(rep.status, exec::MeasureStatus::Ok) << rep.message;
  ASSERT_EQ(rep.files.size(), 2u);
  scan::DepthFrame f = scan::read_frame(dir + "/" + scan::frame_json_name(2));
  EXPECT_NEAR(centre_depth(f), 0.25, 1e-5);
  EXPECT_LT((f.T_base_flange.matrix() - req.T_base_tool.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  // The true arm stands 2 cm closer than the robot believes: the camera sees
  // the sphere at 0.23 m, the frame still records the believed pose.
  dev::ArmTruth truth;
  truth.true_mount = [&](const Eigen::VectorXd&) {
    return Eigen::Isometry3d(make_transform(Vec3(0.22, 0.0, 0.3), Vec3(0, M_PI / 2, 0)));
  };
  ASSERT_TRUE(dev::attach_arm_truth(*cam, truth));
  rep = cam->measure(req);
  ASSERT_EQ(rep.status, exec::MeasureStatus::Ok) << rep.message;
  f = scan::read_frame(dir + "/" + scan::frame_json_name(2));
  EXPECT_NEAR(centre_depth(f), 0.23, 1e-5);
  EXPECT_LT((f.T_base_flange.matrix() - req.T_base_tool.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  // The simulated file device has no use for the truth.
  dev::DeviceConfig sim;
  EXPECT_FALSE(dev::attach_arm_truth(*dev::make_device("simulated", sim), truth));
  fs::remove_all(dir);
}

// The files a device reads are part of the campaign's identity (issue 11.1):
// the depth camera's object mesh, found without reading it.
TEST(DeviceRegistry, DeviceInputFilesNameTheDepthCamerasObjectMesh) {
  const std::string dir = testutil::temp_dir("device_files");
  testutil::spit(dir + "/part.stl", "solid part\nendsolid part\n");
  dev::DeviceConfig c;
  c.source = dir + "/campaign.yaml";
  c.bunny_path = "/shipped/bunny.ply";
  const auto files = [&](const json& section) {
    c.section = section;
    std::vector<std::string> out;
    for (const auto& f : dev::device_input_files(dev::DeviceType::DepthCamera, c)) out.push_back(f.role + " " + f.path);
    return out;
  };
  EXPECT_EQ(files(json::object()), (std::vector<std::string>{"object /shipped/bunny.ply"}));  // default object: bunny
  EXPECT_EQ(files({{"object", "part.stl"}}),
            (std::vector<std::string>{"object " + dir + "/part.stl"}));  // beside the YAML
  EXPECT_TRUE(files({{"object", "box:0.1,0.2,0.3"}}).empty());           // made, not read
  EXPECT_TRUE(files({{"object", "sphere:0.05"}}).empty());
  c.section = {{"settle_time_s", 0.1}};
  EXPECT_TRUE(dev::device_input_files(dev::DeviceType::Simulated, c).empty());
  fs::remove_all(dir);
}

TEST(DeviceRegistry, AServiceThatIsNotListeningIsRefusedBeforeAnythingMoves) {
  dev::DeviceConfig c;
  c.source = "c.yaml";
  c.section = {{"port", 1}, {"connect_timeout_s", 0.2}};
  const std::string m = error_of([&] { (void)dev::make_ready_device(dev::DeviceType::Service, c); });
  EXPECT_NE(m.find("[field device]"), std::string::npos) << m;
  EXPECT_NE(m.find("nothing was moved or written"), std::string::npos) << m;
}
