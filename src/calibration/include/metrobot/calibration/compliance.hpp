#pragma once
// Joint compliance of a serial arm under its own weight and a tool load: each
// joint is a torsional spring between its motor (whose encoder reads q) and
// its link, so at rest the links stand at theta = q + K^-1 tau(theta), with
// tau the generalised gravity force (robot/gravity.hpp) of the links (URDF
// <inertial>) and the tool (markers YAML `mass_kg`, `com`) and K the joint
// stiffnesses. Used by the simulated true robot (simulation.hpp): the
// estimators never read it. Units: kg, m, rad, N m/rad.
#include <string>
#include <vector>

#include "metrobot/robot/gravity.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::calib {

/// The tool's static load, as the markers YAML may state it.
struct ToolLoad {
  double mass_kg = 0;
  Vec3 com_m = Vec3::Zero();  ///< centre of mass in the tool-link frame
};

/// Reads the optional keys `mass_kg` (kg, finite, >= 0; default 0) and `com`
/// ([x, y, z] m in the tool-link frame; default the origin) of a markers YAML.
/// InputError (file, line, key) on a value that is not a number, negative,
/// NaN, a `com` that is not three finite numbers within 10 m, or a key other
/// than `markers`, `mass_kg`, `com` (a misspelt `mass` would weigh nothing).
ToolLoad read_tool_load(const std::string& markers_yaml);

/// Typical stiffnesses (N m/rad) of the strain-wave (Harmonic Drive type)
/// joints of a collaborative arm like the Panda: 3e4 for joints 1..N-3, 1e4
/// for the three wrist joints. The order of magnitude of the catalogued K3
/// torsional stiffness of size 17-25 CSF/CSG gear sets (about 1e4 to 5e4
/// N m/rad), not a measurement of any one arm.
Eigen::VectorXd default_joint_stiffness(int dof);

/// InputError (file, line, field) unless `k` has `dof` entries, each > 0 and
/// not NaN (+inf is a rigid joint).
void check_joint_stiffness(const Eigen::VectorXd& k, int dof, const std::string& file, int line,
                           const std::string& field);

/// The chain's masses: the <inertial> of every link the chain moves, plus
/// the tool load on the tip link. A link driven by a movable joint without
/// <inertial> is an InputError (the URDF, the link's line, "link 'NAME'.inertial");
/// a link on a fixed joint without one is a massless frame (a flange, tool0).
/// Links off the chain (a branch such as a gripper's fingers) are not
/// counted: include them in the tool's mass. A negative or NaN mass, or a
/// non-finite centre of mass, is an InputError naming the <mass> line.
std::vector<ChainMass> chain_masses(const RobotModel& robot, const KinematicChain& chain, const ToolLoad& tool);

struct JointCompliance {
  Eigen::VectorXd stiffness;      ///< per active joint, N m/rad (N/m prismatic); +inf: rigid; empty: rigid arm
  std::vector<ChainMass> masses;  ///< chain_masses() (the tool's included)
  ToolLoad tool;                  ///< the tool load inside `masses`, for the record
  Vec3 g_base = Vec3(0, 0, -kStandardGravity);
  bool enabled() const { return stiffness.size() > 0; }
};

/// The configuration the links take at motor positions q: the fixed point of
/// theta = q + K^-1 tau(theta), iterated from theta = q until a step is below
/// 1e-13 rad (K^-1 dtau/dtheta is of order 1e-3, so a few iterations; at most
/// 30). Exactly q when the compliance is off or every stiffness is +inf.
Eigen::VectorXd deflected_configuration(const KinematicChain& chain, const JointCompliance& compliance,
                                        const Eigen::VectorXd& q);

}  // namespace metrobot::calib
