#pragma once
// FCL geometry of a chain's URDF collision primitives, shared by the
// self-collision checker and the planning collision world. Includes FCL's
// (light) geometry headers: include it from .cpp files only.
#include <memory>
#include <string>
#include <vector>

#include <fcl/geometry/collision_geometry.h>

#include "metrobot/robot/robot_model.hpp"

namespace metrobot {

struct LinkShape {
  int body = -1;  ///< -1: chain base link, else index into chain.joints (its child link)
  std::string link;
  Iso3 origin = Iso3::Identity();  ///< T_link_shape
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
  int rigid_group = -1;  ///< index of the last movable joint at or before the body (-1: base)
};

/// FCL geometry of a primitive, grown by `padding_m` (box: each half-extent;
/// cylinder: radius and half-length; sphere: radius).
std::shared_ptr<fcl::CollisionGeometryd> make_fcl_geometry(const CollisionShape& shape, double padding_m = 0.0);

/// Shapes of the links on the chain, with their body indices.
std::vector<LinkShape> chain_link_shapes(const RobotModel& model, const KinematicChain& chain, double padding_m = 0.0);

/// Collision / distance of two geometries at poses, without CollisionObject
/// (safe for concurrent queries on shared geometries). Geometries must have
/// their local AABB computed once (make_fcl_geometry does).
bool fcl_collide(const fcl::CollisionGeometryd& a, const Iso3& Ta, const fcl::CollisionGeometryd& b, const Iso3& Tb);
double fcl_distance(const fcl::CollisionGeometryd& a, const Iso3& Ta, const fcl::CollisionGeometryd& b, const Iso3& Tb);

/// World pose of a shape given link_frames(chain, q).
inline Iso3 shape_pose(const std::vector<Iso3>& frames, const LinkShape& s) {
  return (s.body < 0 ? Iso3::Identity() : frames[s.body]) * s.origin;
}

}  // namespace metrobot
