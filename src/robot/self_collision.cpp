#include "metrobot/robot/self_collision.hpp"

#include <algorithm>
#include <map>
#include <set>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include "metrobot/robot/fcl_shapes.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace metrobot {

std::shared_ptr<fcl::CollisionGeometryd> make_fcl_geometry(const CollisionShape& cs, double pad) {
  std::shared_ptr<fcl::CollisionGeometryd> g;
  switch (cs.kind) {
    case CollisionShape::Kind::Box:
      g = std::make_shared<fcl::Boxd>(cs.size.x() + 2 * pad, cs.size.y() + 2 * pad, cs.size.z() + 2 * pad);
      break;
    case CollisionShape::Kind::Cylinder:
      g = std::make_shared<fcl::Cylinderd>(cs.size.x() + pad, cs.size.y() + 2 * pad);
      break;
    case CollisionShape::Kind::Sphere:
      g = std::make_shared<fcl::Sphered>(cs.size.x() + pad);
      break;
  }
  g->computeLocalAABB();
  return g;
}

std::vector<LinkShape> chain_link_shapes(const RobotModel& model, const KinematicChain& chain, double pad) {
  std::map<std::string, int> body_of;
  std::map<int, int> group_of;
  body_of[chain.base_link] = -1;
  group_of[-1] = -1;
  int group = -1;
  for (size_t k = 0; k < chain.joints.size(); ++k) {
    if (chain.joints[k].movable()) group = static_cast<int>(k);
    body_of[chain.joints[k].child_link] = static_cast<int>(k);
    group_of[static_cast<int>(k)] = group;
  }
  std::vector<LinkShape> out;
  for (const CollisionShape& cs : model.collision_shapes()) {
    auto it = body_of.find(cs.link);
    if (it == body_of.end()) continue;
    LinkShape s;
    s.body = it->second;
    s.link = cs.link;
    s.origin = cs.origin;
    s.geometry = make_fcl_geometry(cs, pad);
    s.rigid_group = group_of[s.body];
    out.push_back(s);
  }
  return out;
}

bool fcl_collide(const fcl::CollisionGeometryd& a, const Iso3& Ta, const fcl::CollisionGeometryd& b, const Iso3& Tb) {
  // Geometry-level query: no CollisionObject, so nothing is written into the
  // shared geometries (CollisionObject's constructor recomputes their AABB),
  // which keeps concurrent const queries race-free.
  fcl::CollisionRequestd req;
  fcl::CollisionResultd res;
  fcl::collide(&a, fcl::Transform3d(Ta.matrix()), &b, fcl::Transform3d(Tb.matrix()), req, res);
  return res.isCollision();
}

double fcl_distance(const fcl::CollisionGeometryd& a, const Iso3& Ta, const fcl::CollisionGeometryd& b,
                    const Iso3& Tb) {
  fcl::DistanceRequestd req;
  fcl::DistanceResultd res;
  fcl::distance(&a, fcl::Transform3d(Ta.matrix()), &b, fcl::Transform3d(Tb.matrix()), req, res);
  return res.min_distance;
}

namespace {
bool collide(const LinkShape& a, const Iso3& Ta, const LinkShape& b, const Iso3& Tb) {
  return fcl_collide(*a.geometry, Ta, *b.geometry, Tb);
}
double distance(const LinkShape& a, const Iso3& Ta, const LinkShape& b, const Iso3& Tb) {
  return fcl_distance(*a.geometry, Ta, *b.geometry, Tb);
}
}  // namespace

struct SelfCollisionChecker::Impl {
  KinematicChain chain;
  std::vector<LinkShape> shapes;
  std::vector<std::pair<int, int>> pairs;  // indices into shapes
};

SelfCollisionChecker::SelfCollisionChecker(const RobotModel& model, const KinematicChain& chain,
                                           const Eigen::VectorXd& q_reference)
    : impl_(std::make_unique<Impl>()) {
  impl_->chain = chain;
  impl_->shapes = chain_link_shapes(model, chain);
  // Rigid groups are ordered along the chain: adjacent groups are one movable joint apart.
  std::vector<int> group_ids = {-1};
  for (int k : chain.active) group_ids.push_back(k);
  auto group_rank = [&](int g) { return int(std::find(group_ids.begin(), group_ids.end(), g) - group_ids.begin()); };
  Eigen::VectorXd qr = q_reference;
  if (qr.size() != chain.dof()) qr = Eigen::VectorXd::Zero(chain.dof());
  qr = qr.cwiseMax(chain.lower()).cwiseMin(chain.upper());
  auto frames = link_frames(chain, qr);
  const auto& S = impl_->shapes;
  for (size_t a = 0; a < S.size(); ++a)
    for (size_t b = a + 1; b < S.size(); ++b) {
      if (std::abs(group_rank(S[a].rigid_group) - group_rank(S[b].rigid_group)) <= 1)
        continue;                                                                             // same body or adjacent
      if (collide(S[a], shape_pose(frames, S[a]), S[b], shape_pose(frames, S[b]))) continue;  // touching by design
      impl_->pairs.emplace_back(int(a), int(b));
    }
}

SelfCollisionChecker::~SelfCollisionChecker() = default;
SelfCollisionChecker::SelfCollisionChecker(SelfCollisionChecker&&) noexcept = default;
SelfCollisionChecker& SelfCollisionChecker::operator=(SelfCollisionChecker&&) noexcept = default;

bool SelfCollisionChecker::in_collision(const Eigen::VectorXd& q) const {
  auto frames = link_frames(impl_->chain, q);
  for (auto [a, b] : impl_->pairs) {
    const auto& A = impl_->shapes[a];
    const auto& B = impl_->shapes[b];
    if (collide(A, shape_pose(frames, A), B, shape_pose(frames, B))) return true;
  }
  return false;
}

std::vector<std::pair<std::string, std::string>> SelfCollisionChecker::colliding_pairs(const Eigen::VectorXd& q) const {
  std::vector<std::pair<std::string, std::string>> out;
  auto frames = link_frames(impl_->chain, q);
  for (auto [a, b] : impl_->pairs) {
    const auto& A = impl_->shapes[a];
    const auto& B = impl_->shapes[b];
    if (collide(A, shape_pose(frames, A), B, shape_pose(frames, B))) out.emplace_back(A.link, B.link);
  }
  return out;
}

double SelfCollisionChecker::min_distance(const Eigen::VectorXd& q) const {
  auto frames = link_frames(impl_->chain, q);
  double d = INFINITY;
  for (auto [a, b] : impl_->pairs) {
    const auto& A = impl_->shapes[a];
    const auto& B = impl_->shapes[b];
    d = std::min(d, distance(A, shape_pose(frames, A), B, shape_pose(frames, B)));
  }
  return d;
}

std::size_t SelfCollisionChecker::checked_pair_count() const { return impl_->pairs.size(); }
std::size_t SelfCollisionChecker::shape_count() const { return impl_->shapes.size(); }

}  // namespace metrobot
