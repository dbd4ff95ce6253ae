#include "metrobot/calibration/simulation.hpp"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace metrobot::calib {

void SimulationOptions::validate() const {
  auto nonneg = [](double v, const char* f) {
    if (!(v >= 0 && std::isfinite(v))) throw InputError("", 0, f, "must be a finite value >= 0", std::to_string(v));
  };
  nonneg(origin_translation_sigma_m, "origin_translation_sigma_m");
  nonneg(origin_rotation_sigma_rad, "origin_rotation_sigma_rad");
  nonneg(joint_offset_sigma_rad, "joint_offset_sigma_rad");
  nonneg(marker_sigma_m, "marker_sigma_m");
  nonneg(tracker_noise_m, "tracker_noise_m");
  nonneg(outlier_magnitude_m, "outlier_magnitude_m");
  if (tracker_noise_m > 0.01) throw InputError("", 0, "tracker_noise_m", "above 10 mm: units must be metres");
  if (!(occlusion_probability >= 0 && occlusion_probability < 1))
    throw InputError("", 0, "occlusion_probability", "must be in [0, 1)");
  if (!(outlier_probability >= 0 && outlier_probability < 1))
    throw InputError("", 0, "outlier_probability", "must be in [0, 1)");
  if (!(tracker_distance_m > 0.3 && tracker_distance_m < 50))
    throw InputError("", 0, "tracker_distance_m", "must be in (0.3, 50) m");
}

TrueRobot make_true_robot(const KinematicChain& nominal, const std::vector<Vec3>& markers, const SimulationOptions& o,
                          Rng& rng) {
  o.validate();
  TrueRobot t;
  t.chain = nominal;
  t.joint_offsets = Eigen::VectorXd::Zero(nominal.dof());
  std::normal_distribution<double> N(0.0, 1.0);
  int qi = 0;
  for (Joint& j : t.chain.joints) {
    Iso3 E = Iso3::Identity();
    E.translation() = random_normal3(rng, o.origin_translation_sigma_m);
    E.linear() = random_small_rotation(rng, o.origin_rotation_sigma_rad);
    j.origin = j.origin * E;
    if (j.movable()) {
      const double off = o.joint_offset_sigma_rad * N(rng);
      t.joint_offsets[qi++] = off;
      j.origin = j.origin * joint_motion(j, off);
    }
  }
  for (const Vec3& m : markers) t.markers.push_back(m + random_normal3(rng, o.marker_sigma_m));
  // Tracker somewhere in the room, looking roughly at the robot.
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Vec3 dir(U(rng), U(rng), 0.3 * U(rng));
  if (dir.norm() < 1e-3) dir = Vec3::UnitX();
  dir.normalize();
  Iso3 T_base_tracker = Iso3::Identity();
  T_base_tracker.translation() = o.tracker_distance_m * dir + Vec3(0, 0, 1.0);
  T_base_tracker.linear() = random_rotation(rng);
  t.T_tracker_base = T_base_tracker.inverse();
  return t;
}

Observation true_observation(const TrueRobot& r, const Eigen::VectorXd& q) {
  Observation o;
  o.q = q;
  const Iso3 T = r.T_tracker_base * forward_kinematics(r.chain, deflected_configuration(r.chain, r.compliance, q));
  for (const Vec3& m : r.markers) o.markers.push_back(T * m);
  return o;
}

std::vector<Observation> simulate_measurements(const TrueRobot& r, const std::vector<Eigen::VectorXd>& qs,
                                               const SimulationOptions& o, Rng& rng, std::vector<Observation>* truth) {
  o.validate();
  std::vector<Observation> out;
  std::uniform_real_distribution<double> U(0.0, 1.0);
  if (truth) truth->clear();
  for (const auto& q : qs) {
    Observation t = true_observation(r, q);
    if (r.compliance.enabled() && !t.markers.empty() && !t.markers.front().allFinite())
      throw InputError("", 0, "joint_stiffness",
                       fmt::format("no equilibrium under gravity at configuration {} of {}: the joints are too soft "
                                   "for the load (typical arms: 1e4 to 1e5 N m/rad)",
                                   &q - qs.data() + 1, qs.size()));
    Observation m = t;
    for (auto& p : m.markers) {
      p += random_normal3(rng, o.tracker_noise_m);
      if (o.outlier_probability > 0 && U(rng) < o.outlier_probability)
        p += o.outlier_magnitude_m * random_normal3(rng, 1.0).normalized();
      if (o.occlusion_probability > 0 && U(rng) < o.occlusion_probability) p.setConstant(NAN);
    }
    out.push_back(std::move(m));
    if (truth) truth->push_back(std::move(t));
  }
  return out;
}

namespace {
nlohmann::json compliance_json(const JointCompliance& c, const KinematicChain& chain) {
  nlohmann::json masses = nlohmann::json::array();
  for (const ChainMass& m : c.masses)
    masses.push_back({{"link", chain.joints[m.joint].child_link},
                      {"mass_kg", m.mass_kg},
                      {"com_m", {m.com_m.x(), m.com_m.y(), m.com_m.z()}}});
  nlohmann::json k = nlohmann::json::array();
  for (int i = 0; i < c.stiffness.size(); ++i)
    k.push_back(std::isfinite(c.stiffness[i]) ? nlohmann::json(c.stiffness[i]) : nlohmann::json("inf"));
  return {{"joints", chain.active_joint_names()},
          {"stiffness_Nm_per_rad", k},
          {"masses", masses},
          {"tool", {{"mass_kg", c.tool.mass_kg}, {"com_m", {c.tool.com_m.x(), c.tool.com_m.y(), c.tool.com_m.z()}}}},
          {"gravity_base_m_s2", {c.g_base.x(), c.g_base.y(), c.g_base.z()}},
          {"note", "the true arm's joints deflect by K^-1 tau_gravity (simulation truth; no estimator reads it)"}};
}
}  // namespace

std::string true_robot_json(const TrueRobot& r, const KinematicChain& nominal, unsigned long seed,
                            const SimulationOptions& o) {
  nlohmann::json j;
  j["seed"] = seed;
  j["T_tracker_base"] = to_rows(r.T_tracker_base);
  j["markers"] = nlohmann::json::array();
  for (const auto& m : r.markers) j["markers"].push_back({m.x(), m.y(), m.z()});
  j["joints"] = nlohmann::json::array();
  for (size_t k = 0; k < r.chain.joints.size(); ++k) {
    const Iso3 E = nominal.joints[k].origin.inverse() * r.chain.joints[k].origin;
    j["joints"].push_back(
        {{"name", r.chain.joints[k].name},
         {"origin_error_xyz_m", {E.translation().x(), E.translation().y(), E.translation().z()}},
         {"origin_error_rotvec_rad",
          {rotation_log(E.linear()).x(), rotation_log(E.linear()).y(), rotation_log(E.linear()).z()}}});
  }
  j["joint_offsets_rad"] = std::vector<double>(r.joint_offsets.data(), r.joint_offsets.data() + r.joint_offsets.size());
  if (r.compliance.enabled()) j["compliance"] = compliance_json(r.compliance, r.chain);
  j["options"] = {{"origin_translation_sigma_m", o.origin_translation_sigma_m},
                  {"origin_rotation_sigma_rad", o.origin_rotation_sigma_rad},
                  {"joint_offset_sigma_rad", o.joint_offset_sigma_rad},
                  {"marker_sigma_m", o.marker_sigma_m},
                  {"tracker_noise_m", o.tracker_noise_m},
                  {"occlusion_probability", o.occlusion_probability},
                  {"outlier_probability", o.outlier_probability},
                  {"outlier_magnitude_m", o.outlier_magnitude_m}};
  return j.dump(2);
}

}  // namespace metrobot::calib
