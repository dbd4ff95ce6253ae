#include "metrobot/planning/collision_world.hpp"

#include <cmath>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/halfspace.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include "metrobot/core/error.hpp"
#include "metrobot/robot/fcl_shapes.hpp"
#include "metrobot/robot/kinematics.hpp"
#include "metrobot/robot/self_collision.hpp"

namespace metrobot::plan {

void CollisionOptions::validate() const {
  if (!(environment_margin_m >= 0 && environment_margin_m < 0.5))
    throw InputError("", 0, "environment_margin_m", "must be in [0, 0.5) m");
}

namespace {
std::shared_ptr<fcl::CollisionGeometryd> mesh_geometry(const TriMesh& m) {
  auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Vector3d> v(m.vertices_m.begin(), m.vertices_m.end());
  std::vector<fcl::Triangle> t;
  for (const auto& tri : m.triangles) t.emplace_back(tri[0], tri[1], tri[2]);
  bvh->beginModel();
  bvh->addSubModel(v, t);
  bvh->endModel();
  bvh->computeLocalAABB();
  return bvh;
}

struct Obj {
  std::string name;
  Iso3 pose;
  std::shared_ptr<fcl::CollisionGeometryd> geom;
  bool base_ok;
};

}  // namespace

struct CollisionWorld::Impl {
  KinematicChain chain;
  std::vector<LinkShape> robot;  // chain links, padded by the margin
  std::vector<LinkShape> tool;   // body = last chain joint
  std::vector<Obj> objects;
  std::unique_ptr<SelfCollisionChecker> self;
  CollisionOptions options;
};

CollisionWorld::CollisionWorld(const RobotModel& robot, const KinematicChain& chain, const Environment& env,
                               const ToolGeometry& tool, const CollisionOptions& o)
    : impl_(std::make_unique<Impl>()) {
  o.validate();
  impl_->chain = chain;
  impl_->options = o;
  impl_->robot = chain_link_shapes(robot, chain, o.environment_margin_m);
  const int tip = static_cast<int>(chain.joints.size()) - 1;
  for (const auto& p : tool.primitives) {
    LinkShape s;
    s.body = tip;
    s.link = tool.name;
    s.origin = p.origin;
    s.geometry = make_fcl_geometry(p, o.environment_margin_m);
    impl_->tool.push_back(s);
  }
  if (!tool.mesh.triangles.empty()) {
    LinkShape s;
    s.body = tip;
    s.link = tool.name;
    s.geometry = mesh_geometry(tool.mesh);
    impl_->tool.push_back(s);
  }
  for (const auto& c : env.objects) {
    if (!c.collision) continue;
    Obj ob{c.name, c.pose, nullptr, c.allowed_base_contact};
    switch (c.type) {
      case CellObject::Type::Box:
        ob.geom = std::make_shared<fcl::Boxd>(c.size.x(), c.size.y(), c.size.z());
        break;
      case CellObject::Type::Sphere:
        ob.geom = std::make_shared<fcl::Sphered>(c.size.x());
        break;
      case CellObject::Type::Cylinder:
        ob.geom = std::make_shared<fcl::Cylinderd>(c.size.x(), c.size.y());
        break;
      case CellObject::Type::Mesh:
        ob.geom = mesh_geometry(c.mesh);
        break;
      case CellObject::Type::Border:
        // Forbidden side: z < 0 in the border frame. FCL's halfspace n.x <= d is solid.
        ob.geom = std::make_shared<fcl::Halfspaced>(fcl::Vector3d(0, 0, 1), 0.0);
        break;
    }
    ob.geom->computeLocalAABB();
    impl_->objects.push_back(std::move(ob));
  }
  if (o.check_self) impl_->self = std::make_unique<SelfCollisionChecker>(robot, chain);
}

CollisionWorld::~CollisionWorld() = default;
CollisionWorld::CollisionWorld(CollisionWorld&&) noexcept = default;

std::size_t CollisionWorld::robot_shape_count() const { return impl_->robot.size() + impl_->tool.size(); }
std::size_t CollisionWorld::object_count() const { return impl_->objects.size(); }

bool CollisionWorld::in_collision(const Eigen::VectorXd& q, Contact* first) const {
  const auto frames = link_frames(impl_->chain, q);
  auto check = [&](const std::vector<LinkShape>& shapes, bool is_tool) {
    for (const auto& s : shapes) {
      const Iso3 Ts = shape_pose(frames, s);
      for (const auto& ob : impl_->objects) {
        if (!is_tool && ob.base_ok && s.rigid_group < 0) continue;  // base resting on its table
        // Mesh shapes cannot be grown like primitives: the margin becomes a distance test.
        const bool hit = s.geometry->getNodeType() == fcl::BV_OBBRSS && impl_->options.environment_margin_m > 0
                             ? fcl_distance(*s.geometry, Ts, *ob.geom, ob.pose) < impl_->options.environment_margin_m
                             : fcl_collide(*s.geometry, Ts, *ob.geom, ob.pose);
        if (hit) {
          if (first) *first = {is_tool ? "tool " + s.link : "link " + s.link, "object " + ob.name};
          return true;
        }
      }
    }
    return false;
  };
  if (check(impl_->robot, false) || check(impl_->tool, true)) return true;
  if (impl_->self) {
    auto pairs = impl_->self->colliding_pairs(q);
    if (!pairs.empty()) {
      if (first) *first = {"link " + pairs[0].first, "link " + pairs[0].second};
      return true;
    }
  }
  return false;
}

double CollisionWorld::environment_distance(const Eigen::VectorXd& q, Contact* pair) const {
  const auto frames = link_frames(impl_->chain, q);
  double best = INFINITY;
  auto scan = [&](const std::vector<LinkShape>& shapes, bool is_tool) {
    for (const auto& s : shapes) {
      const Iso3 Ts = shape_pose(frames, s);
      for (const auto& ob : impl_->objects) {
        if (!is_tool && ob.base_ok && s.rigid_group < 0) continue;
        const double d = fcl_distance(*s.geometry, Ts, *ob.geom, ob.pose);
        if (d < best) {
          best = d;
          if (pair) *pair = {is_tool ? "tool " + s.link : "link " + s.link, "object " + ob.name};
        }
      }
    }
  };
  scan(impl_->robot, false);
  scan(impl_->tool, true);
  return best;
}

}  // namespace metrobot::plan
