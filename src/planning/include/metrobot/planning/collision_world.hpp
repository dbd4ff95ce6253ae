#pragma once
// Collision checking of a robot (chain link primitives from the URDF, plus an
// optional tool) against itself and the cell, with FCL. Model/data split:
// the world is immutable after construction; queries are const and
// thread-safe (FCL objects are created per query).
#include <memory>
#include <string>
#include <vector>

#include "metrobot/planning/environment.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::plan {

/// Collision geometry rigidly attached to the tip link (a tool).
struct ToolGeometry {
  std::string name = "tool";
  std::vector<CollisionShape> primitives;  ///< origins in the tip-link frame
  TriMesh mesh;                            ///< optional, tip-link frame
};

struct CollisionOptions {
  /// Clearance required between the robot (and tool) and cell objects, m.
  double environment_margin_m = 0.0;
  bool check_self = true;
  void validate() const;
};

struct Contact {
  std::string a, b;  ///< "link panda_link4", "object table", "tool"
  std::string describe() const { return a + " / " + b; }
};

class CollisionWorld {
 public:
  CollisionWorld(const RobotModel& robot, const KinematicChain& chain, const Environment& env,
                 const ToolGeometry& tool = {}, const CollisionOptions& options = {});
  ~CollisionWorld();
  CollisionWorld(CollisionWorld&&) noexcept;

  /// True if q collides (self, robot-cell or tool-cell); `first` names the pair.
  bool in_collision(const Eigen::VectorXd& q, Contact* first = nullptr) const;
  /// Smallest robot/tool-to-cell distance at q (m) and the pair.
  double environment_distance(const Eigen::VectorXd& q, Contact* pair = nullptr) const;
  std::size_t robot_shape_count() const;
  std::size_t object_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace metrobot::plan
