#include "metrobot/calibration/integration.hpp"

#include <fmt/format.h>
#include <tinyxml.h>

#include "metrobot/core/error.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace metrobot::calib {

KinematicChain calibrated_chain(const CalibrationModel& model, const Eigen::VectorXd& values) {
  KinematicChain c = model.chain();
  for (size_t k = 0; k < c.joints.size(); ++k) c.joints[k].origin = model.corrected_origin(static_cast<int>(k), values);
  return c;
}

std::string calibrated_urdf(const RobotModel& nominal, const CalibrationModel& model, const Eigen::VectorXd& values,
                            const std::string& note) {
  return urdf_with_chain_origins(nominal, calibrated_chain(model, values), note, false);
}

std::string urdf_with_chain_origins(const RobotModel& nominal, const KinematicChain& chain, const std::string& note,
                                    bool fixed_joints) {
  TiXmlDocument doc;
  doc.Parse(nominal.urdf_text().c_str());
  MB_DEMAND(!doc.Error(), "nominal URDF parsed before but not now");
  TiXmlElement* robot = doc.RootElement();
  for (const Joint& j : chain.joints) {
    if (!j.movable() && !fixed_joints) continue;
    for (TiXmlElement* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint")) {
      if (j.name != e->Attribute("name")) continue;
      TiXmlElement* o = e->FirstChildElement("origin");
      if (!o) {
        TiXmlElement fresh("origin");
        o = e->InsertEndChild(fresh)->ToElement();
      }
      const Vec3 t = j.origin.translation();
      const Vec3 rpy = matrix_to_rpy(j.origin.linear());
      o->SetAttribute("xyz", fmt::format("{:.17g} {:.17g} {:.17g}", t.x(), t.y(), t.z()));
      o->SetAttribute("rpy", fmt::format("{:.17g} {:.17g} {:.17g}", rpy.x(), rpy.y(), rpy.z()));
    }
  }
  TiXmlComment comment((" " + note + " ").c_str());
  robot->InsertBeforeChild(robot->FirstChild(), comment);
  TiXmlPrinter printer;
  printer.SetIndent("  ");
  doc.Accept(&printer);
  return printer.CStr();
}

std::vector<CompensationResult> compensate(const KinematicChain& chain, const std::vector<Iso3>& targets,
                                           const std::vector<Eigen::VectorXd>& seeds, Rng& rng,
                                           const IkOptions& options) {
  std::vector<CompensationResult> out;
  for (size_t i = 0; i < targets.size(); ++i) {
    const Eigen::VectorXd seed = i < seeds.size() ? seeds[i]
                                                  : Eigen::VectorXd(0.5 * (chain.lower() + chain.upper()));
    IkResult r = solve_ik(chain, targets[i], seed, rng, options);
    CompensationResult c;
    c.q = r.q;
    const Iso3 T = forward_kinematics(chain, r.q);
    c.position_error_m = (T.translation() - targets[i].translation()).norm();
    c.rotation_error_rad = rotation_angle(T.linear(), targets[i].linear());
    c.ok = r.status == IkStatus::Converged && chain.within_limits(r.q);
    out.push_back(c);
  }
  return out;
}

}  // namespace metrobot::calib
