#include "metrobot/robot/robot_model.hpp"

#include <cmath>
#include <map>
#include <sstream>

#include <console_bridge/console.h>
#include <fmt/format.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"

namespace metrobot {

Eigen::VectorXd KinematicChain::lower() const {
  Eigen::VectorXd v(dof());
  for (int i = 0; i < dof(); ++i) v[i] = joints[active[i]].lower;
  return v;
}
Eigen::VectorXd KinematicChain::upper() const {
  Eigen::VectorXd v(dof());
  for (int i = 0; i < dof(); ++i) v[i] = joints[active[i]].upper;
  return v;
}
std::vector<std::string> KinematicChain::active_joint_names() const {
  std::vector<std::string> n;
  for (int i : active) n.push_back(joints[i].name);
  return n;
}
bool KinematicChain::within_limits(const Eigen::VectorXd& q, double tol) const {
  if (q.size() != dof()) return false;
  for (int i = 0; i < dof(); ++i) {
    const Joint& j = joints[active[i]];
    if (!std::isfinite(q[i]) || q[i] < j.lower - tol || q[i] > j.upper + tol) return false;
  }
  return true;
}

const LinkInertial* RobotModel::inertial(const std::string& link) const {
  auto it = inertials_.find(link);
  return it == inertials_.end() ? nullptr : &it->second;
}

int RobotModel::link_line(const std::string& link) const {
  auto it = link_lines_.find(link);
  return it == link_lines_.end() ? 0 : it->second;
}

bool RobotModel::has_link(const std::string& link) const {
  for (auto& l : links_)
    if (l == link) return true;
  return false;
}

RobotModel RobotModel::from_urdf_file(const std::string& path) { return from_urdf_string(read_text_file(path), path); }

namespace {
Iso3 to_iso(const urdf::Pose& p) {
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(p.position.x, p.position.y, p.position.z);
  T.linear() =
      Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  return T;
}

/// Lines of the <link>, <inertial> and <mass> elements (urdfdom keeps none).
void link_lines(TiXmlElement* robot, std::map<std::string, int>& links, std::map<std::string, LinkInertial>& inert) {
  for (TiXmlElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    const char* name = l->Attribute("name");
    if (!name) continue;
    links[name] = l->Row();
    if (TiXmlElement* i = l->FirstChildElement("inertial")) {
      inert[name].source_line = i->Row();
      TiXmlElement* m = i->FirstChildElement("mass");
      inert[name].mass_line = m ? m->Row() : i->Row();
    }
  }
}
}  // namespace

RobotModel RobotModel::from_urdf_string(const std::string& xml, const std::string& source) {
  // XML-level checks first: urdfdom reports neither lines nor files.
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error())
    throw InputError(source, doc.ErrorRow(), "xml", std::string("not a well-formed URDF/XML file: ") + doc.ErrorDesc());
  TiXmlElement* robot = doc.RootElement();
  if (!robot || std::string(robot->Value()) != "robot")
    throw InputError(source, robot ? robot->Row() : 1, robot ? robot->Value() : "root",
                     "not a URDF file: the root element must be <robot>");
  std::map<std::string, int> joint_line;
  for (TiXmlElement* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    const char* name = j->Attribute("name");
    if (!name) throw InputError(source, j->Row(), "joint.name", "<joint> without a name");
    for (const char* req : {"type"})
      if (!j->Attribute(req))
        throw InputError(source, j->Row(), fmt::format("joint '{}'.{}", name, req), "missing attribute");
    if (!j->FirstChildElement("parent") || !j->FirstChildElement("parent")->Attribute("link"))
      throw InputError(source, j->Row(), fmt::format("joint '{}'.parent", name), "missing <parent link=...>");
    if (!j->FirstChildElement("child") || !j->FirstChildElement("child")->Attribute("link"))
      throw InputError(source, j->Row(), fmt::format("joint '{}'.child", name), "missing <child link=...>");
    if (TiXmlElement* o = j->FirstChildElement("origin")) {
      for (const char* attr : {"xyz", "rpy"}) {
        const char* v = o->Attribute(attr);
        if (!v) continue;
        std::istringstream ss(v);
        double a, b, c;
        std::string rest;
        if (!(ss >> a >> b >> c) || (ss >> rest) || !std::isfinite(a) || !std::isfinite(b) || !std::isfinite(c))
          throw InputError(source, o->Row(), fmt::format("joint '{}'.origin.{}", name, attr),
                           "expected three finite numbers", v);
      }
    }
    joint_line[name] = j->Row();
  }

  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  urdf::ModelInterfaceSharedPtr m = urdf::parseURDF(xml);
  if (!m)
    throw InputError(source, robot->Row(), "robot",
                     "urdfdom rejected the URDF (check links/joints: unknown parent or child link, "
                     "several root links, missing <limit> on a revolute joint)");

  RobotModel r;
  link_lines(robot, r.link_lines_, r.inertials_);
  r.name_ = m->getName();
  r.source_ = source;
  r.xml_ = xml;
  r.root_ = m->getRoot()->name;
  for (auto& [name, link] : m->links_) {
    r.links_.push_back(name);
    if (link->inertial) {
      LinkInertial& li = r.inertials_[name];
      li.mass_kg = link->inertial->mass;
      const auto& p = link->inertial->origin.position;
      li.com_m = Vec3(p.x, p.y, p.z);
    } else {
      r.inertials_.erase(name);
    }
    for (auto& col : link->collision_array) {
      if (!col || !col->geometry) continue;
      CollisionShape s;
      s.link = name;
      s.origin = to_iso(col->origin);
      switch (col->geometry->type) {
        case urdf::Geometry::BOX: {
          auto* b = static_cast<urdf::Box*>(col->geometry.get());
          s.kind = CollisionShape::Kind::Box;
          s.size = Vec3(b->dim.x, b->dim.y, b->dim.z);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          auto* c = static_cast<urdf::Cylinder*>(col->geometry.get());
          s.kind = CollisionShape::Kind::Cylinder;
          s.size = Vec3(c->radius, c->length, 0);
          break;
        }
        case urdf::Geometry::SPHERE: {
          auto* c = static_cast<urdf::Sphere*>(col->geometry.get());
          s.kind = CollisionShape::Kind::Sphere;
          s.size = Vec3(c->radius, 0, 0);
          break;
        }
        default:
          continue;  // meshes: not used for self-collision here
      }
      r.shapes_.push_back(s);
    }
  }
  for (auto& [name, uj] : m->joints_) {
    Joint j;
    j.name = name;
    j.parent_link = uj->parent_link_name;
    j.child_link = uj->child_link_name;
    j.origin = to_iso(uj->parent_to_joint_origin_transform);
    j.axis = Vec3(uj->axis.x, uj->axis.y, uj->axis.z);
    j.source_line = joint_line.count(name) ? joint_line[name] : 0;
    switch (uj->type) {
      case urdf::Joint::REVOLUTE:
        j.type = JointType::Revolute;
        break;
      case urdf::Joint::CONTINUOUS:
        j.type = JointType::Continuous;
        break;
      case urdf::Joint::PRISMATIC:
        j.type = JointType::Prismatic;
        break;
      case urdf::Joint::FIXED:
        j.type = JointType::Fixed;
        break;
      default:
        throw InputError(source, j.source_line, fmt::format("joint '{}'.type", name),
                         "unsupported joint type (only revolute, continuous, prismatic, fixed)");
    }
    if (j.movable()) {
      if (j.axis.norm() < 1e-9)
        throw InputError(source, j.source_line, fmt::format("joint '{}'.axis", name), "zero axis");
      j.axis.normalize();
    }
    if (uj->limits) {
      j.lower = uj->limits->lower;
      j.upper = uj->limits->upper;
      j.velocity = uj->limits->velocity;
      j.effort = uj->limits->effort;
    }
    if (j.type == JointType::Continuous) {
      j.lower = -M_PI;
      j.upper = M_PI;
    }
    if (j.movable() && !(j.lower < j.upper))
      throw InputError(source, j.source_line, fmt::format("joint '{}'.limit", name),
                       fmt::format("lower limit {} must be below upper limit {}", j.lower, j.upper));
    r.joints_.push_back(j);
  }
  return r;
}

KinematicChain RobotModel::chain(const std::string& tip, const std::string& base_in, const std::string& field) const {
  const std::string base = base_in.empty() ? root_ : base_in;
  if (!has_link(tip)) throw InputError(source_, 0, field, "no such link in the URDF", tip);
  if (!has_link(base)) throw InputError(source_, 0, "base link", "no such link in the URDF", base);
  std::map<std::string, const Joint*> parent_joint;
  for (auto& j : joints_) parent_joint[j.child_link] = &j;
  std::vector<Joint> rev;
  std::string cur = tip;
  while (cur != base) {
    auto it = parent_joint.find(cur);
    if (it == parent_joint.end()) throw InputError(source_, 0, field, fmt::format("link is not below '{}'", base), tip);
    rev.push_back(*it->second);
    cur = it->second->parent_link;
  }
  KinematicChain c;
  c.base_link = base;
  c.tip_link = tip;
  c.joints.assign(rev.rbegin(), rev.rend());
  for (size_t i = 0; i < c.joints.size(); ++i)
    if (c.joints[i].movable()) c.active.push_back(static_cast<int>(i));
  if (c.active.empty()) throw InputError(source_, 0, field, "the chain to this link has no movable joint", tip);
  return c;
}

}  // namespace metrobot
