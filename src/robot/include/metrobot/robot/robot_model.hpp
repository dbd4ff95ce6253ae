#pragma once
// Immutable robot description read from a URDF (urdfdom), and serial chains
// extracted from it. Frames: every joint's frame is its child link's frame;
// T_parent_child(q) = origin * motion(axis, q). Units: m, rad.
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"

namespace metrobot {

enum class JointType { Fixed, Revolute, Continuous, Prismatic };

struct Joint {
  std::string name, parent_link, child_link;
  JointType type = JointType::Fixed;
  Iso3 origin = Iso3::Identity();   ///< T_parent_joint at q = 0
  Vec3 axis = Vec3::UnitZ();        ///< unit axis in the joint frame
  double lower = 0, upper = 0;      ///< position limits (rad or m); continuous: [-pi, pi]
  double velocity = 0, effort = 0;  ///< limits as in the URDF (0 if absent)
  int source_line = 0;              ///< line of the <joint> element in the URDF
  bool movable() const { return type != JointType::Fixed; }
};

struct CollisionShape {
  enum class Kind { Box, Cylinder, Sphere };
  std::string link;
  Kind kind = Kind::Sphere;
  Vec3 size = Vec3::Zero();        ///< box: x,y,z; cylinder: radius, length (along z), 0; sphere: radius
  Iso3 origin = Iso3::Identity();  ///< T_link_shape
};

/// A link's mass and centre of mass from its URDF <inertial> (the inertia
/// tensor is not kept: only static loads use it). Values as written: the
/// reader checks syntax only; users of the masses validate them.
struct LinkInertial {
  double mass_kg = 0;
  Vec3 com_m = Vec3::Zero();  ///< centre of mass in the link frame (<inertial><origin xyz>)
  int source_line = 0;        ///< line of the <inertial> element
  int mass_line = 0;          ///< line of its <mass> element
};

/// A serial chain from `base_link` to `tip_link`: the joints in order (fixed
/// ones included) and the indices of the movable ones (q order).
struct KinematicChain {
  std::string base_link, tip_link;
  std::vector<Joint> joints;
  std::vector<int> active;  ///< joints[active[i]] is driven by q[i]

  int dof() const { return static_cast<int>(active.size()); }
  Eigen::VectorXd lower() const;
  Eigen::VectorXd upper() const;
  std::vector<std::string> active_joint_names() const;
  /// True when q has dof() finite entries within the limits (tolerance tol).
  bool within_limits(const Eigen::VectorXd& q, double tol = 1e-9) const;
};

class RobotModel {
 public:
  /// Parses a URDF file. InputError (file, line, element) when the file is
  /// not XML, not a <robot>, or urdfdom rejects it.
  static RobotModel from_urdf_file(const std::string& path);
  static RobotModel from_urdf_string(const std::string& xml, const std::string& source);

  const std::string& name() const { return name_; }
  const std::string& root_link() const { return root_; }
  const std::string& source() const { return source_; }
  const std::string& urdf_text() const { return xml_; }
  const std::vector<std::string>& links() const { return links_; }
  bool has_link(const std::string& link) const;
  const std::vector<Joint>& joints() const { return joints_; }
  const std::vector<CollisionShape>& collision_shapes() const { return shapes_; }
  /// The link's <inertial>, or null when the URDF gives it none.
  const LinkInertial* inertial(const std::string& link) const;
  /// Line of the link's <link> element in the URDF (0 if unknown).
  int link_line(const std::string& link) const;

  /// Chain from `base` (default: the root link) to `tip`. InputError naming
  /// `field` (default "tip"; a CLI passes its flag, a YAML reader its key) if
  /// a link is unknown or `tip` is not below `base`.
  KinematicChain chain(const std::string& tip, const std::string& base = {}, const std::string& field = "tip") const;

 private:
  std::string name_, root_, source_, xml_;
  std::vector<std::string> links_;
  std::vector<Joint> joints_;
  std::vector<CollisionShape> shapes_;
  std::map<std::string, LinkInertial> inertials_;
  std::map<std::string, int> link_lines_;
};

}  // namespace metrobot
