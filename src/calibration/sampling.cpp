#include "metrobot/calibration/sampling.hpp"

#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/progress.hpp"
#include "metrobot/core/suggest.hpp"
#include "metrobot/robot/ik.hpp"
#include "metrobot/robot/kinematics.hpp"
#include "metrobot/robot/self_collision.hpp"

namespace metrobot::calib {

const char* to_string(Sampler s) { return s == Sampler::Scan ? "scan" : "random"; }

Sampler sampler_from_string(const std::string& name, const std::string& field) {
  std::vector<std::string> names;
  for (const auto& [v, n] : config::EnumNames<Sampler>::names) {
    if (name == n) return v;
    names.push_back(n);
  }
  throw InputError("", 0, field,
                   "unknown sampler (expected " + config::enum_name_list<Sampler>() + ")" + did_you_mean(name, names),
                   name);
}

void SamplingOptions::validate() const {
  auto num = [](double v) { return fmt::format("{:g}", v); };
  if (!(std::abs(table_height_m) < 5))
    throw InputError("", 0, "table_height_m", "must be within 5 m of the base (metres)", num(table_height_m));
  if (!(clearance_m >= 0 && clearance_m < 1))
    throw InputError("", 0, "clearance_m", "must be in [0, 1) m", num(clearance_m));
  if (!scan_center_m.allFinite() || scan_center_m.norm() > 5)
    throw InputError("", 0, "scan_center_m", "must be finite and within 5 m of the base (metres)",
                     fmt::format("{:g},{:g},{:g}", scan_center_m.x(), scan_center_m.y(), scan_center_m.z()));
  if (!(scan_radius_m > 0.05 && scan_radius_m < 3))
    throw InputError("", 0, "scan_radius_m", "must be in (0.05, 3) m", num(scan_radius_m));
  if (!(scan_min_elevation_rad >= 0 && scan_min_elevation_rad < M_PI / 2))
    throw InputError("", 0, "scan_min_elevation_rad", "must be in [0, pi/2) rad", num(scan_min_elevation_rad));
  if (max_attempts_per_sample < 1) throw InputError("", 0, "max_attempts_per_sample", "must be >= 1");
}

std::string SamplingResult::summary() const {
  return fmt::format(
      "{} configurations from {} attempts (rejected: {} below the table clearance, {} in "
      "self-collision, {} without IK solution)",
      configurations.size(), attempts, rejected_table, rejected_collision, rejected_ik);
}

SamplingResult sample_configurations(const RobotModel& robot, const KinematicChain& chain,
                                     const std::vector<Vec3>& markers, int n, const SamplingOptions& o, Rng& rng,
                                     const std::string& field) {
  o.validate();
  if (n < 1) throw InputError("", 0, field, "must be at least 1", std::to_string(n));
  SamplingResult res;
  std::optional<SelfCollisionChecker> checker;
  if (o.check_self_collision) checker.emplace(robot, chain);
  const Eigen::VectorXd lo = chain.lower(), hi = chain.upper();
  std::uniform_real_distribution<double> U(0.0, 1.0);
  // Distal links: those after the second movable joint.
  int second = chain.active.size() > 1 ? chain.active[1] : chain.active[0];
  auto above_table = [&](const Eigen::VectorXd& q) {
    auto frames = link_frames(chain, q);
    const double zmin = o.table_height_m + o.clearance_m;
    for (size_t k = second + 1; k < frames.size(); ++k)
      if (frames[k].translation().z() < zmin) return false;
    for (const Vec3& m : markers)
      if ((frames.back() * m).z() < zmin) return false;
    return true;
  };
  Progress progress("sampling configurations", n);
  const long budget = long(o.max_attempts_per_sample) * n;
  IkOptions iko;
  iko.restarts = 3;
  iko.max_iterations = 100;
  while (static_cast<int>(res.configurations.size()) < n && res.attempts < budget) {
    ++res.attempts;
    Eigen::VectorXd q(chain.dof());
    for (int i = 0; i < chain.dof(); ++i) q[i] = lo[i] + U(rng) * (hi[i] - lo[i]);
    if (o.sampler == Sampler::Scan) {
      const double az = 2 * M_PI * U(rng);
      // Uniform on the spherical cap above the minimum elevation.
      const double zmin = std::sin(o.scan_min_elevation_rad);
      const double z = zmin + (1 - zmin) * U(rng);
      const double rxy = std::sqrt(std::max(0.0, 1 - z * z));
      const Vec3 d(rxy * std::cos(az), rxy * std::sin(az), z);
      Iso3 T = Iso3::Identity();
      T.translation() = o.scan_center_m + o.scan_radius_m * d;
      const Vec3 zt = -d;
      const Vec3 xt0 = any_orthogonal(zt);
      const double roll = 2 * M_PI * U(rng);
      const Vec3 xt = Eigen::AngleAxisd(roll, zt) * xt0;
      T.linear().col(0) = xt;
      T.linear().col(1) = zt.cross(xt);
      T.linear().col(2) = zt;
      IkResult ik = solve_ik(chain, T, q, rng, iko);
      if (ik.status != IkStatus::Converged) {
        ++res.rejected_ik;
        continue;
      }
      q = ik.q;
    }
    if (!above_table(q)) {
      ++res.rejected_table;
      continue;
    }
    if (checker && checker->in_collision(q)) {
      ++res.rejected_collision;
      continue;
    }
    res.configurations.push_back(q);
    progress.update(static_cast<long>(res.configurations.size()));
  }
  progress.finish();
  if (static_cast<int>(res.configurations.size()) < n)
    throw InputError(
        "", 0, field,
        fmt::format("only {} of {} valid configurations found: {}", res.configurations.size(), n, res.summary()));
  return res;
}

}  // namespace metrobot::calib
