#include "metrobot/calibration/integration.hpp"

#include <cmath>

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
      o->SetAttribute("xyz", fmt::format("{} {} {}", t.x(), t.y(), t.z()));
      o->SetAttribute("rpy", fmt::format("{} {} {}", rpy.x(), rpy.y(), rpy.z()));
    }
  }
  TiXmlComment comment((" " + note + " ").c_str());
  robot->InsertBeforeChild(robot->FirstChild(), comment);
  TiXmlPrinter printer;
  printer.SetIndent("  ");
  doc.Accept(&printer);
  return printer.CStr();
}

void CompensationOptions::validate() const {
  if (!(max_joint_change_rad > 0 && max_joint_change_rad <= M_PI))
    throw InputError("", 0, "max_joint_change_rad", "must be in (0, pi] rad", std::to_string(max_joint_change_rad));
}

namespace {

// 6D pose error (position, rotation scaled by w metres per radian) and its
// squared norm.
double pose_error(const KinematicChain& chain, const Iso3& target, const Eigen::VectorXd& q, double w,
                  Eigen::Matrix<double, 6, 1>& e) {
  const Iso3 T = forward_kinematics(chain, q);
  e.head<3>() = target.translation() - T.translation();
  e.tail<3>() = rotation_log(target.linear() * T.linear().transpose()) * w;
  return e.squaredNorm();
}

// Damped least squares from the taught command q0 towards the target. Each
// step solves the linearised task J dq = e while minimising |q + dq - q0|:
//   dq = d + J^T (J J^T + lambda I)^-1 (e - J d),  d = q0 - q,
// i.e. the task step plus the null-space pull back to q0 (no pull towards
// mid-range: that is what reconfigured redundant arms). Never throws.
Eigen::VectorXd closest_solution(const KinematicChain& chain, const Iso3& target, const Eigen::VectorXd& q0,
                                 const IkOptions& o, Eigen::Matrix<double, 6, 1>& e) {
  const Eigen::VectorXd lo = chain.lower(), hi = chain.upper();
  const double w = o.rotation_weight_m;
  Eigen::VectorXd q = q0.cwiseMax(lo).cwiseMin(hi);
  double cost = pose_error(chain, target, q, w, e);
  double lambda = 1e-6;
  for (int it = 0; it < o.max_iterations; ++it) {
    if (e.head<3>().norm() < o.position_tolerance_m && e.tail<3>().norm() / w < o.rotation_tolerance_rad) break;
    Jacobian6 J = geometric_jacobian(chain, q);
    J.bottomRows(3) *= w;
    const Eigen::Matrix<double, 6, 6> A = J * J.transpose();
    const Eigen::VectorXd d = q0 - q;
    bool improved = false;
    for (int tries = 0; tries < 12 && !improved; ++tries) {
      Eigen::Matrix<double, 6, 6> Ad = A;
      Ad.diagonal().array() += lambda + o.damping * 1e-6;
      // First with the pull back to q0, then (if that does not reduce the
      // error, far from the solution) the plain minimum-norm task step.
      for (int variant = 0; variant < 2 && !improved; ++variant) {
        const Eigen::VectorXd dn = variant == 0 ? d : Eigen::VectorXd::Zero(q.size());
        const Eigen::VectorXd dq = dn + J.transpose() * Ad.ldlt().solve(e - J * dn);
        const Eigen::VectorXd qn = (q + dq).cwiseMax(lo).cwiseMin(hi);
        Eigen::Matrix<double, 6, 1> en;
        const double cn = pose_error(chain, target, qn, w, en);
        if (cn < cost) {
          q = qn;
          e = en;
          cost = cn;
          lambda = std::max(lambda * 0.3, 1e-12);
          improved = true;
        }
      }
      if (!improved) lambda *= 10;
    }
    if (!improved) break;
  }
  return q;
}

}  // namespace

std::vector<CompensationResult> compensate(const KinematicChain& chain, const std::vector<Iso3>& targets,
                                           const std::vector<Eigen::VectorXd>& seeds, Rng& rng,
                                           const CompensationOptions& options) {
  options.validate();
  const IkOptions& o = options.ik;
  std::vector<CompensationResult> out;
  for (size_t i = 0; i < targets.size(); ++i) {
    CompensationResult c;
    const bool seeded = i < seeds.size();
    bool converged = false;
    if (seeded) {
      Eigen::Matrix<double, 6, 1> e;
      c.q = closest_solution(chain, targets[i], seeds[i], o, e);
      converged = e.head<3>().norm() < 10 * o.position_tolerance_m &&
                  e.tail<3>().norm() / o.rotation_weight_m < 10 * o.rotation_tolerance_rad;
      c.max_joint_change_rad = (c.q - seeds[i]).cwiseAbs().maxCoeff();
    } else {
      IkResult r = solve_ik(chain, targets[i], Eigen::VectorXd(0.5 * (chain.lower() + chain.upper())), rng, o);
      c.q = r.q;
      converged = r.status == IkStatus::Converged;
      c.max_joint_change_rad = NAN;
    }
    const Iso3 T = forward_kinematics(chain, c.q);
    c.position_error_m = (T.translation() - targets[i].translation()).norm();
    c.rotation_error_rad = rotation_angle(T.linear(), targets[i].linear());
    if (!converged) {
      c.reason = fmt::format("target not reached{} (position error {:.3g} mm, rotation error {:.3g} mrad)",
                             seeded ? " from the seed command without leaving its IK branch" : "",
                             1e3 * c.position_error_m, 1e3 * c.rotation_error_rad);
    } else if (!chain.within_limits(c.q)) {
      c.reason = "the compensated command is outside the joint limits";
    } else if (seeded && !(c.max_joint_change_rad <= options.max_joint_change_rad)) {
      int k = 0;
      (c.q - seeds[i]).cwiseAbs().maxCoeff(&k);
      c.reason = fmt::format(
          "needs a joint change of {:.3f} rad on q{} (limit {:.3g} rad, max_joint_change_rad): the "
          "arm would reconfigure (another IK branch); refused",
          c.max_joint_change_rad, k + 1, options.max_joint_change_rad);
    } else if (seeded && chain.dof() == 6) {
      // On a 6-joint arm the IK branches are separated by singularities
      // (det J = 0): a solution with the other determinant sign is another
      // elbow/wrist/shoulder configuration, however close it looks.
      const double d0 = Eigen::MatrixXd(geometric_jacobian(chain, seeds[i])).determinant();
      const double d1 = Eigen::MatrixXd(geometric_jacobian(chain, c.q)).determinant();
      if (d0 * d1 < 0)
        c.reason =
            "the solution lies beyond a singularity (Jacobian determinant changes sign: another "
            "elbow/wrist/shoulder branch than the seed command); refused";
    }
    c.ok = c.reason.empty();
    out.push_back(c);
  }
  return out;
}

}  // namespace metrobot::calib
