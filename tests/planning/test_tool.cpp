#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/planning/tool.hpp"
#include "metrobot/robot/kinematics.hpp"

using namespace metrobot;
using namespace metrobot::plan;
namespace fs = std::filesystem;

namespace {
const std::string kData = METROBOT_DATA_DIR;

// Closed cube [-s/2, s/2]^2 x [0, s] (outward normals), ASCII STL.
std::string cube_stl(double s) {
  TriMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices_m.emplace_back(i & 1 ? s / 2 : -s / 2, i & 2 ? s / 2 : -s / 2, i & 4 ? s : 0.0);
  const int t[12][3] = {{0, 3, 1}, {0, 2, 3}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                        {1, 3, 7}, {1, 7, 5}, {3, 2, 6}, {3, 6, 7}, {2, 0, 4}, {2, 4, 6}};
  for (auto& tri : t) m.triangles.push_back({tri[0], tri[1], tri[2]});
  return stl_text(m, "cube");
}
}  // namespace

TEST(Tool, CreateInflatesSavesAndLoads) {
  fs::path dir = fs::temp_directory_path() / "metrobot_tool_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  write_file_atomic((dir / "probe.stl").string(), cube_stl(0.05));
  const Iso3 tcp = make_transform(Vec3(0, 0, 0.05), Vec3(0, 0, 0.3));
  auto t = ToolDescription::from_mesh((dir / "probe.stl").string(), tcp, 0.01, 0.3, "probe");
  // Every face moves out by exactly the safety distance (corners along their diagonal).
  const double d = 0.01;
  EXPECT_EQ(t.visual.vertices_m.size(), 8u);  // STL's per-face copies are welded
  EXPECT_NEAR((mesh_max(t.collision) - mesh_max(t.visual)).norm(), std::sqrt(3.0) * d, 1e-9);
  EXPECT_NEAR(mesh_max(t.collision).x() - mesh_max(t.visual).x(), d, 1e-9);
  EXPECT_NEAR(mesh_min(t.visual).x() - mesh_min(t.collision).x(), d, 1e-9);
  // Save and load again.
  fs::path td = dir / "tool";
  fs::create_directories(td);
  write_file_atomic((td / "tool.yaml").string(), t.yaml());
  write_file_atomic((td / "visual.stl").string(), stl_text(t.visual, "v"));
  write_file_atomic((td / "collision.stl").string(), stl_text(t.collision, "c"));
  auto l = ToolDescription::load(td.string());
  EXPECT_EQ(l.name, "probe");
  EXPECT_LT((l.T_flange_tcp.matrix() - tcp.matrix()).norm(), 1e-12);
  EXPECT_NEAR((mesh_max(l.collision) - mesh_max(t.collision)).norm(), 0, 1e-8);
  EXPECT_DOUBLE_EQ(l.mass_kg, 0.3);
}

TEST(Tool, RobotWithToolUrdfPlacesTheTcpAndTheToolCollides) {
  fs::path dir = fs::temp_directory_path() / "metrobot_tool_test2";
  fs::remove_all(dir);
  fs::create_directories(dir);
  write_file_atomic((dir / "probe.stl").string(), cube_stl(0.06));
  const Iso3 tcp = make_transform(Vec3(0.01, 0, 0.06), Vec3(0, 0.2, 0));
  auto tool = ToolDescription::from_mesh((dir / "probe.stl").string(), tcp, 0.005, 0.2, "probe");
  auto robot = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  const std::string xml = robot_with_tool_urdf(robot, "panda_link8", tool, "visual.stl", "collision.stl");
  auto with = RobotModel::from_urdf_string(xml, "with_tool.urdf");
  auto c_tcp = with.chain("probe_tcp");
  auto c_flange = robot.chain("panda_link8");
  Eigen::VectorXd q(7);
  q << 0.2, -0.5, 0.1, -2.0, 0.3, 1.8, 0.4;
  EXPECT_LT((forward_kinematics(c_tcp, q).matrix() - (forward_kinematics(c_flange, q) * tcp).matrix()).norm(), 1e-12);
  // A small sphere across the tool's (inflated) far face, where only the tool
  // reaches. (Meshes are surfaces: an object entirely inside one is not seen.)
  const Iso3 F = forward_kinematics(c_flange, q);
  const Vec3 p = F * Vec3(0, 0, 0.068);
  Environment env = Environment::from_yaml_string(
      fmt::format(
          "objects:\n  - name: probe_target\n    type: sphere\n    pose: [{}, {}, {}, 0, 0, 0]\n    size: [0.01]\n",
          p.x(), p.y(), p.z()),
      "cell.yaml");
  EXPECT_FALSE(CollisionWorld(robot, c_flange, env).in_collision(q));
  Contact c;
  ASSERT_TRUE(CollisionWorld(robot, c_flange, env, tool.geometry()).in_collision(q, &c));
  EXPECT_NE(c.describe().find("tool probe"), std::string::npos) << c.describe();
}

// Issue 11.7: the library names its parameters, not the CLI's flags (the
// `plan tool create` job maps them back).
TEST(Tool, ErrorsNameTheParameterNotAFlag) {
  fs::path dir = fs::temp_directory_path() / "metrobot_tool_fields";
  fs::create_directories(dir);
  const std::string stl = (dir / "probe.stl").string();
  write_file_atomic(stl, cube_stl(0.05));
  const auto field_of = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(field_of([&] { ToolDescription::from_mesh(stl, Iso3::Identity(), 0.6, 0.3); }), "safety_distance_m");
  EXPECT_EQ(field_of([&] { ToolDescription::from_mesh(stl, Iso3::Identity(), 0.01, 150); }), "mass_kg");
  EXPECT_EQ(field_of([&] { ToolDescription::from_mesh(stl, Iso3::Identity(), 0.01, 0.3, "t", 0); }), "scale");
  EXPECT_EQ(field_of([&] { ToolDescription::from_mesh(stl, Iso3::Identity(), 0.01, 0.3, "t", 1000); }), "mesh_path");
  const auto tool = ToolDescription::from_mesh(stl, Iso3::Identity(), 0.01, 0.3);
  const RobotModel robot = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  EXPECT_EQ(field_of([&] { robot_with_tool_urdf(robot, "no_link", tool, "v.stl", "c.stl"); }), "flange_link");
  fs::remove_all(dir);
}
