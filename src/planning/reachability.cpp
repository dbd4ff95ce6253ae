#include "metrobot/planning/reachability.hpp"

#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace metrobot::plan {

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::Reachable:
      return "reachable";
    case Verdict::OutOfReach:
      return "ik";
    case Verdict::JointLimits:
      return "limits";
    case Verdict::Collision:
      return "collision";
    case Verdict::Singularity:
      return "singularity";
  }
  return "?";
}

void ReachabilityOptions::validate() const {
  if (rotation_samples < 1 || rotation_samples > 360)
    throw InputError("", 0, "rotation_samples", "must be in [1, 360]");
  if (solutions_wanted < 1) throw InputError("", 0, "solutions_wanted", "must be >= 1");
  if (!(min_sigma_translation >= 0) || !(min_sigma_rotation >= 0))
    throw InputError("", 0, "min_sigma_translation", "singularity thresholds must be >= 0");
}

ReachabilityChecker::ReachabilityChecker(const KinematicChain& chain, const CollisionWorld& world,
                                         const ReachabilityOptions& o)
    : chain_(chain), wide_(chain), world_(world), o_(o) {
  o.validate();
  for (Joint& j : wide_.joints)
    if (j.type == JointType::Revolute || j.type == JointType::Continuous) {
      j.lower = std::min(j.lower, -M_PI);
      j.upper = std::max(j.upper, M_PI);
    }
}

WaypointResult ReachabilityChecker::check(const MeasurementPose& pose, const Eigen::VectorXd& q_prev, Rng& rng) const {
  WaypointResult r;
  r.id = pose.id;
  const int samples = o_.free_rotation ? o_.rotation_samples : 1;
  const Iso3 T_sensor_tip = o_.T_tip_sensor.inverse();
  int n_ik = 0, n_collision = 0, n_singular = 0;
  Contact contact;
  double worst_sigma = INFINITY;
  std::vector<WaypointResult> valid;
  for (int s = 0; s < samples && static_cast<int>(valid.size()) < o_.solutions_wanted; ++s) {
    // Alternate around the nominal roll: 0, +d, -d, +2d, ...
    const int k = (s + 1) / 2 * (s % 2 ? 1 : -1);
    const double psi = 2 * M_PI * k / samples;
    const Iso3 target = pose.T_base_sensor * Iso3(Eigen::AngleAxisd(psi, Vec3::UnitZ())) * T_sensor_tip;
    IkResult ik = solve_ik(chain_, target, q_prev, rng, o_.ik);
    if (ik.status != IkStatus::Converged) continue;
    ++n_ik;
    const auto sm = singularity_measures(chain_, ik.q);
    Contact c;
    if (world_.in_collision(ik.q, &c)) {
      if (n_collision++ == 0) contact = c;
      continue;
    }
    if (sm.sigma_min_translation < o_.min_sigma_translation || sm.sigma_min_rotation < o_.min_sigma_rotation) {
      ++n_singular;
      worst_sigma = std::min(worst_sigma, std::min(sm.sigma_min_translation, sm.sigma_min_rotation));
      continue;
    }
    WaypointResult w;
    w.id = pose.id;
    w.verdict = Verdict::Reachable;
    w.q = ik.q;
    w.sigma_translation = sm.sigma_min_translation;
    w.sigma_rotation = sm.sigma_min_rotation;
    valid.push_back(w);
  }
  if (!valid.empty()) {
    size_t best = 0;
    for (size_t i = 1; i < valid.size(); ++i)
      if ((valid[i].q - q_prev).norm() < (valid[best].q - q_prev).norm()) best = i;
    r = valid[best];
    r.clearance_m = world_.environment_distance(r.q);
    return r;
  }
  if (n_collision > 0 && n_collision >= n_singular) {
    r.verdict = Verdict::Collision;
    r.reason = fmt::format("collision: {} ({} of {} IK solutions)", contact.describe(), n_collision, n_ik);
  } else if (n_singular > 0) {
    r.verdict = Verdict::Singularity;
    r.reason = fmt::format("singularity: smallest Jacobian singular value {:.4f} below the threshold", worst_sigma);
  } else {
    // No solution within the limits: is it reachable with wider limits?
    IkOptions wide = o_.ik;
    wide.restarts = 8;
    bool beyond = false;
    for (int s = 0; s < samples && !beyond; s += std::max(1, samples / 4)) {
      const Iso3 target =
          pose.T_base_sensor * Iso3(Eigen::AngleAxisd(2 * M_PI * s / samples, Vec3::UnitZ())) * T_sensor_tip;
      IkResult wr = solve_ik(wide_, target, q_prev, rng, wide);
      beyond = wr.status == IkStatus::Converged && !chain_.within_limits(wr.q);
    }
    r.verdict = beyond ? Verdict::JointLimits : Verdict::OutOfReach;
    r.reason =
        beyond ? "limits: the pose needs joint values outside the limits"
               : fmt::format("ik: no inverse-kinematics solution (pose out of the workspace, {:.3f} m from the base)",
                             pose.T_base_sensor.translation().norm());
  }
  return r;
}

}  // namespace metrobot::plan
