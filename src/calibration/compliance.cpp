#include "metrobot/calibration/compliance.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/suggest.hpp"
#include "metrobot/core/yaml_node.hpp"

namespace metrobot::calib {

namespace {

double yaml_number(const YAML::Node& n, const std::string& path, const std::string& key) {
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    throw InputError(path, n.Mark().line + 1, key, "not a number", n.IsScalar() ? n.Scalar() : std::string());
  }
}

}  // namespace

ToolLoad read_tool_load(const std::string& path) {
  const YAML::Node root = load_yaml_file(path);
  ToolLoad t;
  if (!root.IsMap()) return t;
  // Other keys are the file's own business (markers files have always been
  // free to carry more), but a misspelt load would silently weigh nothing.
  const std::vector<std::string> load_keys = {"mass_kg", "com"};
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string k = it->first.Scalar();
    if (k == "markers" || std::find(load_keys.begin(), load_keys.end(), k) != load_keys.end()) continue;
    const std::string near = did_you_mean(k, load_keys);
    if (!near.empty() || k.find("mass") != std::string::npos)
      throw InputError(path, it->first.Mark().line + 1, k,
                       "unknown key in a markers YAML: the tool load is mass_kg (kg) and com ([x, y, z] m)" +
                           (near.empty() ? std::string() : near));
  }
  if (const YAML::Node m = root["mass_kg"]) {
    t.mass_kg = yaml_number(m, path, "mass_kg");
    if (!(t.mass_kg >= 0 && std::isfinite(t.mass_kg)))
      throw InputError(path, m.Mark().line + 1, "mass_kg", "must be a finite mass >= 0 kg", m.Scalar());
  }
  if (const YAML::Node c = root["com"]) {
    if (!c.IsSequence() || c.size() != 3)
      throw InputError(path, c.Mark().line + 1, "com", "expected [x, y, z] in metres (tool-link frame)");
    for (int i = 0; i < 3; ++i) {
      t.com_m[i] = yaml_number(c[i], path, "com");
      if (!std::isfinite(t.com_m[i]) || std::abs(t.com_m[i]) > 10.0)
        throw InputError(path, c[i].Mark().line + 1, "com", "must be finite and within 10 m (units: metres)",
                         c[i].Scalar());
    }
  }
  return t;
}

Eigen::VectorXd default_joint_stiffness(int dof) {
  Eigen::VectorXd k = Eigen::VectorXd::Constant(dof, 3.0e4);
  for (int i = std::max(0, dof - 3); i < dof; ++i) k[i] = 1.0e4;
  return k;
}

void check_joint_stiffness(const Eigen::VectorXd& k, int dof, const std::string& file, int line,
                           const std::string& field) {
  if (k.size() != dof)
    throw InputError(file, line, field, fmt::format("expected {} stiffnesses (one per joint), got {}", dof, k.size()));
  for (int i = 0; i < dof; ++i)
    if (!(k[i] > 0))  // NaN fails too
      throw InputError(file, line, field,
                       fmt::format("joint {}: a stiffness must be > 0 N m/rad (inf: a rigid joint)", i + 1),
                       fmt::format("{}", k[i]));
}

std::vector<ChainMass> chain_masses(const RobotModel& robot, const KinematicChain& chain, const ToolLoad& tool) {
  std::vector<ChainMass> out;
  for (size_t k = 0; k < chain.joints.size(); ++k) {
    const Joint& j = chain.joints[k];
    const LinkInertial* in = robot.inertial(j.child_link);
    if (!in) {
      if (!j.movable()) continue;  // a frame on a fixed joint: massless
      throw InputError(robot.source(), robot.link_line(j.child_link), fmt::format("link '{}'.inertial", j.child_link),
                       fmt::format("missing: joint compliance needs the mass and centre of mass of every link a "
                                   "joint moves (joint '{}')",
                                   j.name));
    }
    if (!(in->mass_kg >= 0 && std::isfinite(in->mass_kg)))
      throw InputError(robot.source(), in->mass_line, fmt::format("link '{}'.inertial.mass", j.child_link),
                       "must be a finite mass >= 0 kg", fmt::format("{}", in->mass_kg));
    if (!in->com_m.allFinite())
      throw InputError(robot.source(), in->source_line, fmt::format("link '{}'.inertial.origin", j.child_link),
                       "centre of mass not finite");
    out.push_back({static_cast<int>(k), in->mass_kg, in->com_m});
  }
  if (tool.mass_kg > 0) out.push_back({static_cast<int>(chain.joints.size()) - 1, tool.mass_kg, tool.com_m});
  return out;
}

Eigen::VectorXd deflected_configuration(const KinematicChain& chain, const JointCompliance& c,
                                        const Eigen::VectorXd& q) {
  if (!c.enabled()) return q;
  MB_EXPECT(c.stiffness.size() == chain.dof(), "deflected_configuration: one stiffness per joint");
  const Eigen::VectorXd compliance = c.stiffness.cwiseInverse();  // +inf -> exactly 0
  Eigen::VectorXd theta = q;
  for (int it = 0; it < 50; ++it) {
    const Eigen::VectorXd next = q + compliance.cwiseProduct(gravity_torque(chain, c.masses, theta, c.g_base));
    const double step = (next - theta).lpNorm<Eigen::Infinity>();
    theta = next;
    if (step < 1e-13) return theta;
  }
  // No fixed point: the joints are too soft for the load (the deflection's
  // own derivative K^-1 dtau/dtheta exceeds 1). NaN, which the simulation refuses.
  return Eigen::VectorXd::Constant(q.size(), std::numeric_limits<double>::quiet_NaN());
}

}  // namespace metrobot::calib
