// The coverage stage (pipelines/characterize_coverage.hpp) on the shipped
// Panda: a box standing on a turntable post, its measurement surface 5 cm
// away; the set-ups chosen among four angles cover more than angle 0 alone,
// and every assignment is checked independently: forward kinematics puts
// the probe on the turned pose, and the arm keeps the safety distance from
// the (ungrown) object turned to that angle.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "metrobot/acoustics/offset_mesh.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/mesh.hpp"
#include "metrobot/pipelines/acoustic_trajectory.hpp"
#include "metrobot/pipelines/characterize_coverage.hpp"
#include "metrobot/robot/kinematics.hpp"
#include "metrobot/scan/objects.hpp"
#include "test_util.hpp"

namespace metrobot::pipelines {
namespace {

/// Distance from p to the axis-aligned box of half extents h about c.
double box_distance(const Vec3& p, const Vec3& c, const Vec3& h) {
  const Vec3 d = ((p - c).cwiseAbs() - h).cwiseMax(0.0);
  return d.norm();
}

TEST(GrownMesh, FacesMoveByAtLeastTheDistanceAndASphereGrowsByIt) {
  const Vec3 size(0.16, 0.12, 0.2);
  const TriMesh box = scan::make_box(size);
  ASSERT_TRUE(is_closed_oriented(box));
  const double d = 0.01;
  const TriMesh g = grown_mesh(box, d);
  ASSERT_EQ(g.vertices_m.size(), box.vertices_m.size());
  for (size_t v = 0; v < g.vertices_m.size(); ++v) {
    EXPECT_GE(box_distance(g.vertices_m[v], Vec3::Zero(), size / 2), d - 1e-12) << v;
    EXPECT_LE((g.vertices_m[v] - box.vertices_m[v]).norm(), 3 * d + 1e-12) << v;
  }
  // The grown box's volume is at least the exact offset's planar part (a+2d)(b+2d)(c+2d) minus
  // nothing: its faces moved by >= d everywhere.
  EXPECT_GE(enclosed_volume(g), (size.array() + 2 * d).prod() * (1 - 1e-9));

  acoustics::GeodesicSphereOptions so;
  so.diameter_m = 0.3;
  so.target_edge_m = 0.03;
  const TriMesh sphere = acoustics::geodesic_sphere(so);
  for (const Vec3& v : grown_mesh(sphere, d).vertices_m) EXPECT_NEAR(v.norm(), 0.15 + d, 0.02 * d);
}

struct Cell {
  RobotModel robot = RobotModel::from_urdf_file(std::string(METROBOT_DATA_DIR) + "/robots/panda.urdf");
  KinematicChain chain = robot.chain("panda_link8");
  plan::Environment env = plan::Environment::from_yaml_string(
      "objects:\n"
      "  - {name: table, type: box, pose: [0.3, 0, -0.025, 0, 0, 0], size: [1.6, 1.4, 0.05], "
      "allowed_base_contact: true}\n"
      "  - {name: turntable, type: cylinder, pose: [0.55, 0, 0.13, 0, 0, 0], size: [0.03, 0.26]}\n",
      "test cell");
  Vec3 object_centre = Vec3(0.55, 0, 0.26 + 0.07);
  Vec3 object_size = Vec3(0.14, 0.1, 0.14);
  TriMesh object;
  std::vector<plan::MeasurementPose> poses;
  Cell() {
    object = scan::make_box(object_size);
    for (Vec3& v : object.vertices_m) v += object_centre;
    acoustics::OffsetMeshOptions o;
    o.distance_m = 0.05;
    o.target_edge_m = 0.06;
    const auto surface = acoustics::offset_mesh(object, o, "test box");
    poses = acoustic_mesh_trajectory(surface.mesh, "offset box", acoustics::ElementKind::P0).poses;
  }
  CoverageRequest request(std::vector<double> angles) const {
    CoverageRequest r;
    r.robot = &robot;
    r.chain = &chain;
    r.cell = env;
    r.object_base = object;
    r.safety_distance_m = 0.01;
    r.poses = poses;
    r.turntable.axis_point_m = Vec3(0.55, 0, 0);
    r.candidate_angles_rad = std::move(angles);
    r.home = testutil::home();
    r.seed = 3;
    return r;
  }
};

TEST(CoverageStage, TurntableSetupsCoverMoreAndEveryAssignmentHoldsIndependently) {
  const Cell c;
  ASSERT_GT(c.poses.size(), 40u);
  const CoverageStage one = plan_measurement_coverage(c.request({0.0}));
  const CoverageStage four = plan_measurement_coverage(c.request({0.0, M_PI / 2, M_PI, 3 * M_PI / 2}));
  // The side facing away from the robot is reached once the table turns it round.
  EXPECT_GT(four.plan.coverage, one.plan.coverage + 0.05) << one.brief_report() << four.brief_report();
  EXPECT_GE(four.setup_angles_rad.size(), 2u);
  EXPECT_EQ(four.points, int(c.poses.size()));

  int assigned = 0;
  std::set<int> seen;
  for (size_t j = 0; j < four.setup_points.size(); ++j) {
    const double angle = four.setup_angles_rad[j];
    const Iso3 T = c.request({0.0}).turntable.rotation(angle);
    // An independent world: the object as scanned (not grown), turned to this angle, alone.
    plan::Environment only_object;
    plan::CellObject obj;
    obj.name = "object";
    obj.type = plan::CellObject::Type::Mesh;
    obj.mesh = c.object;
    for (Vec3& v : obj.mesh.vertices_m) v = T * v;
    only_object.objects.push_back(obj);
    const plan::CollisionWorld world(c.robot, c.chain, only_object);
    for (size_t k = 0; k < four.setup_points[j].size(); ++k) {
      const int i = four.setup_points[j][k];
      EXPECT_TRUE(seen.insert(i).second) << "point " << i << " assigned twice";
      const Iso3 want = T * c.poses[size_t(i)].T_base_sensor;
      const Eigen::VectorXd& q = four.setup_configurations[j][k];
      const Iso3 got = forward_kinematics(c.chain, q);  // T_tip_sensor = identity
      EXPECT_LT((got.translation() - want.translation()).norm(), 1e-3) << i;
      EXPECT_GT(got.linear().col(2).dot(want.linear().col(2)), std::cos(1e-2)) << i;
      EXPECT_TRUE(c.chain.within_limits(q, 1e-9)) << i;
      EXPECT_GE(world.environment_distance(q), 0.01 - 1e-3) << "point " << i << " at " << angle;
      ++assigned;
    }
  }
  EXPECT_EQ(assigned, four.plan.covered);
  EXPECT_EQ(four.unreachable.size() + size_t(assigned), c.poses.size());
  for (int i : four.unreachable) EXPECT_NE(four.plan.reason_unreachable[size_t(i)].find("deg"), std::string::npos);

  const nlohmann::json js = four.to_json();
  EXPECT_EQ(js["covered"].get<int>(), four.plan.covered);
  EXPECT_NEAR(js["coverage"].get<double>(), double(four.plan.covered) / double(c.poses.size()), 1e-12);
  const std::string svg = coverage_svg(four, c.poses, c.object);
  EXPECT_NE(svg.find("Top view"), std::string::npos);
  EXPECT_NE(svg.find("Side view"), std::string::npos);
  EXPECT_NE(svg.find("<svg x=\"560\""), std::string::npos);
}

TEST(CoverageStage, VerdictsDoNotDependOnTheThreads) {
  const Cell c;
  CoverageRequest r = c.request({0.0, M_PI});
  r.poses.resize(24);
  r.threads = 1;
  const CoverageStage a = plan_measurement_coverage(r);
  r.threads = 2;
  const CoverageStage b = plan_measurement_coverage(r);
  ASSERT_EQ(a.plan.reach.size(), b.plan.reach.size());
  for (size_t k = 0; k < a.plan.reach.size(); ++k)
    for (size_t i = 0; i < a.plan.reach[k].size(); ++i) {
      EXPECT_EQ(a.plan.reach[k][i].verdict, b.plan.reach[k][i].verdict) << k << " " << i;
      EXPECT_EQ(a.plan.reach[k][i].q, b.plan.reach[k][i].q) << k << " " << i;
    }
  EXPECT_EQ(a.plan.setup_of_point, b.plan.setup_of_point);
}

TEST(CoverageStage, BadRequestsNameTheField) {
  const Cell c;
  CoverageRequest r = c.request({0.0});
  r.safety_distance_m = -0.01;
  try {
    plan_measurement_coverage(r);
    ADD_FAILURE() << "negative safety distance accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "safety_distance_m");
  }
  r = c.request({0.0, NAN});
  EXPECT_THROW(plan_measurement_coverage(r), InputError);
  r = c.request({0.0});
  r.turntable.axis = Vec3(0, 0, 2);
  try {
    plan_measurement_coverage(r);
    ADD_FAILURE() << "non-unit axis accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "axis");
  }
  r = c.request({0.0});
  r.chain = nullptr;
  EXPECT_THROW(plan_measurement_coverage(r), UsageError);
}

}  // namespace
}  // namespace metrobot::pipelines
