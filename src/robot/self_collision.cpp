#include "metrobot/robot/self_collision.hpp"

#include <map>
#include <set>

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>

#include "metrobot/robot/kinematics.hpp"

namespace metrobot {

struct SelfCollisionChecker::Impl {
  KinematicChain chain;
  struct Shape {
    int body;  // -1 = base link, else index into chain.joints (its child link)
    std::string link;
    Iso3 origin;
    std::shared_ptr<fcl::CollisionGeometryd> geom;
  };
  std::vector<Shape> shapes;
  std::vector<std::pair<int, int>> pairs;  // indices into shapes

  std::vector<Iso3> body_frames(const Eigen::VectorXd& q) const {
    std::vector<Iso3> f = link_frames(chain, q);
    return f;
  }
  Iso3 shape_pose(const std::vector<Iso3>& frames, const Shape& s) const {
    return (s.body < 0 ? Iso3::Identity() : frames[s.body]) * s.origin;
  }
  bool collide(const Shape& a, const Iso3& Ta, const Shape& b, const Iso3& Tb) const {
    fcl::CollisionObjectd oa(a.geom, Ta.linear(), Ta.translation());
    fcl::CollisionObjectd ob(b.geom, Tb.linear(), Tb.translation());
    fcl::CollisionRequestd req;
    fcl::CollisionResultd res;
    fcl::collide(&oa, &ob, req, res);
    return res.isCollision();
  }
  double distance(const Shape& a, const Iso3& Ta, const Shape& b, const Iso3& Tb) const {
    fcl::CollisionObjectd oa(a.geom, Ta.linear(), Ta.translation());
    fcl::CollisionObjectd ob(b.geom, Tb.linear(), Tb.translation());
    fcl::DistanceRequestd req;
    fcl::DistanceResultd res;
    fcl::distance(&oa, &ob, req, res);
    return res.min_distance;
  }
};

SelfCollisionChecker::SelfCollisionChecker(const RobotModel& model, const KinematicChain& chain,
                                           const Eigen::VectorXd& q_reference)
    : impl_(std::make_unique<Impl>()) {
  impl_->chain = chain;
  // Body index of each link on the chain; rigid groups: links joined by fixed joints.
  std::map<std::string, int> body_of;
  std::map<int, int> group_of;  // body -> rigid group id (index of last movable joint)
  body_of[chain.base_link] = -1;
  group_of[-1] = -1;
  int group = -1;
  for (size_t k = 0; k < chain.joints.size(); ++k) {
    if (chain.joints[k].movable()) group = static_cast<int>(k);
    body_of[chain.joints[k].child_link] = static_cast<int>(k);
    group_of[static_cast<int>(k)] = group;
  }
  for (const CollisionShape& cs : model.collision_shapes()) {
    auto it = body_of.find(cs.link);
    if (it == body_of.end()) continue;
    Impl::Shape s;
    s.body = it->second;
    s.link = cs.link;
    s.origin = cs.origin;
    switch (cs.kind) {
      case CollisionShape::Kind::Box:
        s.geom = std::make_shared<fcl::Boxd>(cs.size.x(), cs.size.y(), cs.size.z());
        break;
      case CollisionShape::Kind::Cylinder:
        s.geom = std::make_shared<fcl::Cylinderd>(cs.size.x(), cs.size.y());
        break;
      case CollisionShape::Kind::Sphere:
        s.geom = std::make_shared<fcl::Sphered>(cs.size.x());
        break;
    }
    impl_->shapes.push_back(s);
  }
  // Rigid group order along the chain: adjacent groups are one movable joint apart.
  std::vector<int> group_ids;
  for (auto& [b, g] : group_of)
    if (std::find(group_ids.begin(), group_ids.end(), g) == group_ids.end()) group_ids.push_back(g);
  std::sort(group_ids.begin(), group_ids.end());
  auto group_rank = [&](int g) { return int(std::find(group_ids.begin(), group_ids.end(), g) - group_ids.begin()); };

  Eigen::VectorXd qr = q_reference;
  if (qr.size() != chain.dof()) qr = Eigen::VectorXd::Zero(chain.dof());
  qr = qr.cwiseMax(chain.lower()).cwiseMin(chain.upper());
  auto frames = impl_->body_frames(qr);
  for (size_t a = 0; a < impl_->shapes.size(); ++a) {
    for (size_t b = a + 1; b < impl_->shapes.size(); ++b) {
      const auto& A = impl_->shapes[a];
      const auto& B = impl_->shapes[b];
      int ra = group_rank(group_of[A.body]), rb = group_rank(group_of[B.body]);
      if (std::abs(ra - rb) <= 1) continue;  // same rigid body or adjacent
      if (impl_->collide(A, impl_->shape_pose(frames, A), B, impl_->shape_pose(frames, B))) continue;
      impl_->pairs.emplace_back(int(a), int(b));
    }
  }
}

SelfCollisionChecker::~SelfCollisionChecker() = default;
SelfCollisionChecker::SelfCollisionChecker(SelfCollisionChecker&&) noexcept = default;
SelfCollisionChecker& SelfCollisionChecker::operator=(SelfCollisionChecker&&) noexcept = default;

bool SelfCollisionChecker::in_collision(const Eigen::VectorXd& q) const {
  auto frames = impl_->body_frames(q);
  for (auto [a, b] : impl_->pairs) {
    const auto& A = impl_->shapes[a];
    const auto& B = impl_->shapes[b];
    if (impl_->collide(A, impl_->shape_pose(frames, A), B, impl_->shape_pose(frames, B))) return true;
  }
  return false;
}

std::vector<std::pair<std::string, std::string>> SelfCollisionChecker::colliding_pairs(
    const Eigen::VectorXd& q) const {
  std::vector<std::pair<std::string, std::string>> out;
  auto frames = impl_->body_frames(q);
  for (auto [a, b] : impl_->pairs) {
    const auto& A = impl_->shapes[a];
    const auto& B = impl_->shapes[b];
    if (impl_->collide(A, impl_->shape_pose(frames, A), B, impl_->shape_pose(frames, B)))
      out.emplace_back(A.link, B.link);
  }
  return out;
}

double SelfCollisionChecker::min_distance(const Eigen::VectorXd& q) const {
  auto frames = impl_->body_frames(q);
  double d = INFINITY;
  for (auto [a, b] : impl_->pairs) {
    const auto& A = impl_->shapes[a];
    const auto& B = impl_->shapes[b];
    d = std::min(d, impl_->distance(A, impl_->shape_pose(frames, A), B, impl_->shape_pose(frames, B)));
  }
  return d;
}

std::size_t SelfCollisionChecker::checked_pair_count() const { return impl_->pairs.size(); }
std::size_t SelfCollisionChecker::shape_count() const { return impl_->shapes.size(); }

}  // namespace metrobot
