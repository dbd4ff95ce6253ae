#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/planning/collision_world.hpp"
#include "metrobot/planning/environment.hpp"
#include "metrobot/planning/motion_planner.hpp"
#include "metrobot/planning/reachability.hpp"
#include "metrobot/planning/trajectories.hpp"
#include "metrobot/planning/trajectory_plan.hpp"
#include "metrobot/robot/kinematics.hpp"

using namespace metrobot;
using namespace metrobot::plan;
namespace fs = std::filesystem;

namespace {
const std::string kData = METROBOT_DATA_DIR;
const std::string kSrc = METROBOT_SOURCE_DIR;

struct Panda {
  RobotModel robot = RobotModel::from_urdf_file(kData + "/robots/panda.urdf");
  KinematicChain chain = robot.chain("panda_link8");
  Eigen::VectorXd home() const {
    Eigen::VectorXd q(7);
    q << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;
    return q;
  }
};

fs::path write_cube_stl(const fs::path& dir, double s) {
  // Closed cube [0, s]^3, outward normals, ASCII STL.
  fs::create_directories(dir);
  fs::path p = dir / "cube.stl";
  std::ofstream f(p);
  const double v[8][3] = {{0, 0, 0}, {s, 0, 0}, {s, s, 0}, {0, s, 0}, {0, 0, s}, {s, 0, s}, {s, s, s}, {0, s, s}};
  const int t[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                        {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  f << "solid cube\n";
  for (auto& tri : t) {
    f << " facet normal 0 0 0\n  outer loop\n";
    for (int k : tri) f << "   vertex " << v[k][0] << " " << v[k][1] << " " << v[k][2] << "\n";
    f << "  endloop\n endfacet\n";
  }
  f << "endsolid cube\n";
  return p;
}

void expect_input_error(const std::string& yaml, int line, const std::string& field_part) {
  try {
    Environment::from_yaml_string(yaml, "cell.yaml");
    FAIL() << "expected an InputError for:\n" << yaml;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "cell.yaml");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(e.field().find(field_part), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(Environment, ParsesTheExampleCell) {
  auto env = Environment::from_yaml_file(kSrc + "/data/cells/table-wall.yaml");
  ASSERT_EQ(env.objects.size(), 3u);
  EXPECT_EQ(env.objects[0].name, "table");
  EXPECT_TRUE(env.objects[0].allowed_base_contact);
  EXPECT_EQ(env.objects[2].type, CellObject::Type::Cylinder);
  EXPECT_TRUE(env.studied.defined);
  EXPECT_NEAR(env.studied.center().z(), 0.2, 1e-12);
}

TEST(Environment, BadInputNamesLineAndField) {
  expect_input_error("objects:\n  - name: a\n    type: cone\n    pose: [0,0,0,0,0,0]\n", 3, "objects[0].type");
  expect_input_error("objects:\n  - type: box\n    pose: [0,0,0,0,0,0]\n    size: [1, -2, 1]\n", 4, "objects[0].size");
  expect_input_error("objects:\n  - type: box\n    pose: [0,0,0,0,0]\n    size: [1, 1, 1]\n", 3, "objects[0].pose");
  expect_input_error("objects:\n  - type: mesh\n    pose: [0,0,0,0,0,0]\n    file: /nonexistent/part.stl\n", 4,
                     "objects[0].file");
  expect_input_error("objects:\n  - type: box\n    pose: [0,0,0,0,0,0]\n    size: [1, 1, 1]\n    colour: red\n", 5,
                     "colour");
  expect_input_error("objects: [\n  - type: box\n", 2, "");  // malformed YAML (line as yaml-cpp reports it)
}

TEST(Environment, LoadsMeshesWithAssimp) {
  fs::path dir = fs::temp_directory_path() / "metrobot_plan_mesh";
  write_cube_stl(dir, 0.2);
  auto env = Environment::from_yaml_string(
      "objects:\n  - type: mesh\n    file: cube.stl\n    pose: [0.5, 0, 0, 0, 0, 0]\n", "cell.yaml", dir.string());
  ASSERT_EQ(env.objects.size(), 1u);
  EXPECT_EQ(env.objects[0].mesh.triangles.size(), 12u);
  EXPECT_NEAR((mesh_max(env.objects[0].mesh) - Vec3(0.2, 0.2, 0.2)).norm(), 0.0, 1e-6);
}

TEST(CollisionWorld, ObstaclesTableContactAndBorders) {
  Panda p;
  const Eigen::VectorXd q = p.home();
  const Vec3 wrist = link_frames(p.chain, q)[5].translation();  // panda_link6 origin
  // Empty cell: home is free.
  EXPECT_FALSE(CollisionWorld(p.robot, p.chain, Environment{}).in_collision(q));
  // A small box exactly at the wrist collides, and the contact names the parties.
  Environment env = Environment::from_yaml_string(
      fmt::format(
          "objects:\n  - name: probe\n    type: box\n    pose: [{}, {}, {}, 0, 0, 0]\n    size: [0.05, 0.05, 0.05]\n",
          wrist.x(), wrist.y(), wrist.z()),
      "cell.yaml");
  CollisionWorld w(p.robot, p.chain, env);
  Contact c;
  ASSERT_TRUE(w.in_collision(q, &c));
  EXPECT_NE(c.describe().find("object probe"), std::string::npos);
  // Moved 0.4 m away it is free, and the reported distance is consistent.
  Environment far = Environment::from_yaml_string(
      fmt::format(
          "objects:\n  - name: probe\n    type: box\n    pose: [{}, {}, {}, 0, 0, 0]\n    size: [0.05, 0.05, 0.05]\n",
          wrist.x(), wrist.y() + 0.4, wrist.z()),
      "cell.yaml");
  CollisionWorld wf(p.robot, p.chain, far);
  EXPECT_FALSE(wf.in_collision(q));
  EXPECT_GT(wf.environment_distance(q), 0.1);
  EXPECT_LT(wf.environment_distance(q), 0.4);
  // The table under the base: allowed contact for the base only.
  const char* table =
      "objects:\n  - name: table\n    type: box\n    pose: [0, 0, -0.02, 0, 0, 0]\n    size: [1, 1, 0.05]\n";
  EXPECT_TRUE(CollisionWorld(p.robot, p.chain, Environment::from_yaml_string(table, "t.yaml")).in_collision(q));
  EXPECT_FALSE(
      CollisionWorld(p.robot, p.chain,
                     Environment::from_yaml_string(std::string(table) + "    allowed_base_contact: true\n", "t.yaml"))
          .in_collision(q));
  // A border (half-space) through the wrist height forbids everything below it.
  Environment border = Environment::from_yaml_string(
      fmt::format("objects:\n  - name: ceiling\n    type: border\n    pose: [0, 0, {}, 3.14159265358979, 0, 0]\n",
                  wrist.z()),
      "b.yaml");  // normal pointing down: the space above the plane is forbidden
  EXPECT_TRUE(CollisionWorld(p.robot, p.chain, border).in_collision(q));
}

TEST(Trajectories, SphereHasTheExpectedCountRadiusAndAxis) {
  Environment env;
  env.studied.defined = true;
  env.studied.pose.translation() = Vec3(0.5, 0.1, 0.3);
  TrajectorySpec s;
  s.type = "sphere";
  s.diameter = 0.5;
  s.resolution = 0.05;
  auto poses = generate_trajectory(s, env);
  const double expected = 4 * M_PI * 0.25 * 0.25 / (std::sqrt(3.0) / 2 * 0.05 * 0.05);  // ~363
  EXPECT_NEAR(double(poses.size()), expected, 0.05 * expected);
  for (const auto& p : poses) {
    const Vec3 d = env.studied.center() - p.T_base_sensor.translation();
    EXPECT_NEAR(d.norm(), 0.25, 1e-12);
    EXPECT_NEAR(p.T_base_sensor.linear().col(2).dot(d.normalized()), 1.0, 1e-12);  // axis at the centre
    EXPECT_NEAR(p.T_base_sensor.linear().determinant(), 1.0, 1e-12);
  }
  // Visiting order: consecutive points are neighbours (no jumps across the sphere).
  double worst = 0;
  for (size_t i = 1; i < poses.size(); ++i)
    worst = std::max(worst, (poses[i].T_base_sensor.translation() - poses[i - 1].T_base_sensor.translation()).norm());
  EXPECT_LT(worst, 0.12);
}

TEST(Trajectories, RingsCircleLineAndMesh) {
  Environment env;
  env.studied.defined = true;
  TrajectorySpec r;
  r.type = "rings";
  r.radius = 0.2;
  r.count = 8;
  r.latitudes = {M_PI / 3, M_PI / 4, M_PI / 6};
  auto rings = generate_trajectory(r, env);
  ASSERT_EQ(rings.size(), 24u);
  for (int i = 0; i < 24; ++i) {
    const Vec3 p = rings[i].T_base_sensor.translation();
    EXPECT_NEAR(std::asin(p.z() / p.norm()), r.latitudes[i / 8], 1e-12);
  }
  TrajectorySpec l;
  l.type = "line";
  l.start = Vec3(0.3, -0.2, 0.4);
  l.end = Vec3(0.3, 0.2, 0.4);
  l.count = 5;
  l.center_given = true;
  l.center = Vec3(0.5, 0, 0.4);
  auto line = generate_trajectory(l, env);
  ASSERT_EQ(line.size(), 5u);
  EXPECT_NEAR((line[2].T_base_sensor.translation() - Vec3(0.3, 0, 0.4)).norm(), 0, 1e-12);
  EXPECT_NEAR((line[2].T_base_sensor.linear().col(2) - Vec3(1, 0, 0)).norm(), 0, 1e-12);
  fs::path dir = fs::temp_directory_path() / "metrobot_traj_mesh";
  TrajectorySpec m;
  m.type = "mesh";
  m.file = write_cube_stl(dir, 0.2).string();
  m.offset = 0.05;
  auto mesh = generate_trajectory(m, env);
  ASSERT_EQ(mesh.size(), 8u);  // the cube's vertices
  for (const auto& p : mesh) {
    const Vec3 x = p.T_base_sensor.translation();
    const Vec3 c(0.1, 0.1, 0.1);
    EXPECT_NEAR((x - c).norm(), std::sqrt(3.0) * 0.1 + 0.05, 1e-6);                     // offset outward
    EXPECT_NEAR(p.T_base_sensor.linear().col(2).dot((c - x).normalized()), 1.0, 1e-6);  // inward normal
  }
}

TEST(Reachability, ReasonsForKnownUnreachableWaypoints) {
  Panda p;
  // A wall through part of a circle of poses, and poses far outside the workspace.
  Environment env = Environment::from_yaml_string(
      "objects:\n  - name: wall\n    type: box\n    pose: [0.5, -0.3, 0.4, 0, 0, 0]\n    size: [1.0, 0.1, 0.8]\n"
      "studied_object:\n  pose: [0.5, 0, 0.4, 0, 0, 0]\n",
      "cell.yaml");
  CollisionWorld world(p.robot, p.chain, env);
  ReachabilityChecker checker(p.chain, world, ReachabilityOptions{});
  Rng rng(3);
  // In front of the wall, pointing at it: reachable; inside the wall: collision.
  MeasurementPose free{0, look_frame(Vec3(0.45, 0.0, 0.4), Vec3(0, -1, 0), Vec3::UnitX())};
  MeasurementPose inwall{1, look_frame(Vec3(0.5, -0.3, 0.4), Vec3(1, 0, 0), Vec3::UnitY())};
  MeasurementPose far{2, look_frame(Vec3(1.6, 0.0, 0.4), Vec3(1, 0, 0), Vec3::UnitY())};
  auto a = checker.check(free, p.home(), rng);
  EXPECT_EQ(a.verdict, Verdict::Reachable) << a.reason;
  ASSERT_EQ(a.q.size(), 7);
  EXPECT_FALSE(world.in_collision(a.q));
  const Iso3 T = forward_kinematics(p.chain, a.q);
  EXPECT_LT((T.translation() - free.T_base_sensor.translation()).norm(), 1e-6);
  EXPECT_GT(T.linear().col(2).dot(free.T_base_sensor.linear().col(2)), 1 - 1e-9);  // axis kept, roll free
  auto b = checker.check(inwall, p.home(), rng);
  EXPECT_EQ(b.verdict, Verdict::Collision);
  EXPECT_NE(b.reason.find("object wall"), std::string::npos) << b.reason;
  auto c = checker.check(far, p.home(), rng);
  EXPECT_EQ(c.verdict, Verdict::OutOfReach);
  EXPECT_EQ(c.reason.rfind("ik:", 0), 0u) << c.reason;
  // Singularity threshold: with an impossible threshold every solution is singular.
  ReachabilityOptions strict;
  strict.min_sigma_translation = 10.0;
  auto d = ReachabilityChecker(p.chain, world, strict).check(free, p.home(), rng);
  EXPECT_EQ(d.verdict, Verdict::Singularity);
}

TEST(MotionPlanner, AvoidsAnObstacleAndTheResultIsDenselyValid) {
  Panda p;
  Eigen::VectorXd a = p.home(), b = p.home();
  a[0] = -1.2;
  b[0] = 1.2;
  // A post in front of the robot blocks the straight joint-space swing.
  const Vec3 mid = forward_kinematics(p.chain, p.home()).translation();
  Environment env = Environment::from_yaml_string(
      fmt::format(
          "objects:\n  - name: post\n    type: cylinder\n    pose: [{}, {}, {}, 0, 0, 0]\n    size: [0.06, 0.5]\n",
          mid.x(), mid.y(), mid.z()),
      "cell.yaml");
  CollisionWorld world(p.robot, p.chain, env);
  ASSERT_FALSE(world.in_collision(a));
  ASSERT_FALSE(world.in_collision(b));
  PlannerOptions po;
  MotionPlanner planner(p.chain, world, po);
  std::string why;
  ASSERT_FALSE(planner.path_valid({a, b}, &why)) << "the test needs a blocked straight path";
  PlannedPath path = planner.plan(a, b);
  ASSERT_TRUE(path.ok) << path.reason;
  EXPECT_TRUE(path.used_sampling_planner);
  EXPECT_EQ((path.points.front() - a).norm(), 0.0);
  EXPECT_EQ((path.points.back() - b).norm(), 0.0);
  // Independent dense check at 4x finer resolution.
  for (size_t i = 1; i < path.points.size(); ++i) {
    const auto& u = path.points[i - 1];
    const auto& v = path.points[i];
    const int n = int(std::ceil((v - u).cwiseAbs().maxCoeff() / 0.005)) + 1;
    for (int k = 0; k <= n; ++k) EXPECT_FALSE(world.in_collision(u + (v - u) * (double(k) / n)));
  }
  ASSERT_EQ(path.times_s.size(), path.points.size());
  for (size_t i = 1; i < path.times_s.size(); ++i) EXPECT_GT(path.times_s[i], path.times_s[i - 1]);
}

TEST(MotionPlanner, TrapezoidTimingMatchesTheAnalyticProfile) {
  // Cruise case: d >= v^2/a -> t = d/v + v/a; triangular: t = 2 sqrt(d/a).
  EXPECT_NEAR(trapezoid_duration(2.0, 1.0, 2.0), 2.0 + 0.5, 1e-12);
  EXPECT_NEAR(trapezoid_duration(0.1, 1.0, 2.0), 2 * std::sqrt(0.05), 1e-12);
  Eigen::VectorXd v(2), a(2);
  v << 1.0, 0.5;
  a << 2.0, 2.0;
  std::vector<Eigen::VectorXd> pts = {Eigen::Vector2d(0, 0), Eigen::Vector2d(2, 0.5)};
  auto t = time_parameterize(pts, v, a);
  EXPECT_NEAR(t[1], std::max(2.5, 0.5 / 0.5 + 0.5 / 2.0), 1e-12);  // slowest joint sets the time
}

TEST(TrajectoryPlan, SphereCampaignInTableAndWallCellHasPathOrReasonForEveryWaypoint) {
  Panda p;
  auto env = Environment::from_yaml_file(kSrc + "/data/cells/table-wall.yaml");
  auto spec = TrajectorySpec::from_yaml_file(kSrc + "/data/trajectories/sphere.yaml");
  auto poses = generate_trajectory(spec, env);
  ASSERT_GT(poses.size(), 340u);
  CollisionWorld world(p.robot, p.chain, env);
  TrajectoryPlanOptions o;
  auto tp = plan_trajectory(p.chain, world, poses, p.home(), o);
  ASSERT_EQ(tp.waypoints.size(), poses.size());
  int reachable = 0, below_table = 0, below_collision = 0;
  Eigen::VectorXd prev = p.home();
  for (size_t i = 0; i < poses.size(); ++i) {
    const auto& w = tp.waypoints[i];
    if (poses[i].T_base_sensor.translation().z() < 0) {
      ++below_table;
      EXPECT_NE(w.verdict, Verdict::Reachable) << "waypoint under the table top";
      below_collision += w.reason.rfind("collision", 0) == 0;
    }
    if (w.verdict != Verdict::Reachable) {
      const std::string code = w.reason.substr(0, w.reason.find(':'));
      EXPECT_TRUE(code == "ik" || code == "limits" || code == "collision" || code == "singularity" ||
                  code.rfind("planning", 0) == 0)
          << w.reason;
      continue;
    }
    ++reachable;
    const auto& path = tp.paths[i];
    ASSERT_GE(path.points.size(), 2u);
    EXPECT_LT((path.points.front() - prev).norm(), 1e-12);
    EXPECT_LT((path.points.back() - w.q).norm(), 1e-12);
    for (size_t k = 1; k < path.points.size(); ++k) {  // dense re-check, 0.01 rad
      const auto& u = path.points[k - 1];
      const auto& v = path.points[k];
      const int n = int(std::ceil((v - u).cwiseAbs().maxCoeff() / 0.01)) + 1;
      for (int s = 0; s <= n; s += 1) ASSERT_FALSE(world.in_collision(u + (v - u) * (double(s) / n)));
    }
    const auto sm = singularity_measures(p.chain, w.q);
    EXPECT_GE(sm.sigma_min_translation, o.reachability.min_sigma_translation);
    prev = w.q;
  }
  EXPECT_GT(below_table, 5);
  EXPECT_GT(below_collision, 0);  // some are kinematically reachable but hit the table
  EXPECT_GT(reachable, int(poses.size()) / 3);
  EXPECT_EQ(reachable, tp.reachable);
}
