#include "metrobot/pipelines/calibration_compensate.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "metrobot/calibration/measurements.hpp"
#include "metrobot/core/error.hpp"

namespace metrobot::pipelines {

using nlohmann::json;

namespace {

std::vector<int> joint_columns(const CsvTable& t, int n) {
  std::vector<int> qc;
  for (int i = 0; i < n; ++i) qc.push_back(t.column(fmt::format("q{}", i + 1)));
  return qc;
}

bool all_found(const std::vector<int>& c) {
  return std::all_of(c.begin(), c.end(), [](int k) { return k >= 0; });
}

// Joint values are checked against the calibrated chain's limits (the same
// as the nominal's: calibration changes origins only).
Eigen::VectorXd joint_row(const CsvTable& t, size_t r, const std::vector<int>& qc, const std::string& path,
                          const KinematicChain& cal) {
  Eigen::VectorXd q(qc.size());
  for (size_t i = 0; i < qc.size(); ++i) {
    q[i] = t.rows[r][qc[i]];
    const std::string field = fmt::format("q{}", i + 1);
    if (!std::isfinite(q[i])) throw InputError(path, t.line_of_row[r], field, "missing or NaN");
    const Joint& jt = cal.joints[cal.active[i]];
    if (q[i] < jt.lower - 0.01 || q[i] > jt.upper + 0.01)
      throw InputError(path, t.line_of_row[r], field,
                       fmt::format("outside the limits [{:.4f}, {:.4f}] of joint '{}' ({}joints are in rad; "
                                   "degrees given?)",
                                   jt.lower, jt.upper, jt.name, std::abs(q[i]) > 2 * M_PI ? "more than 2 pi: " : ""),
                       fmt::format("{:g}", q[i]));
  }
  return q;
}

Iso3 pose_row(const CsvTable& t, size_t r, const std::vector<int>& pc, const std::string& path) {
  const auto& row = t.rows[r];
  for (int k = 0; k < 7; ++k)
    if (!std::isfinite(row[pc[k]])) throw InputError(path, t.line_of_row[r], t.header[pc[k]], "missing or NaN");
  Eigen::Quaterniond qt(row[pc[6]], row[pc[3]], row[pc[4]], row[pc[5]]);
  if (std::abs(qt.norm() - 1.0) > 1e-3)
    throw InputError(path, t.line_of_row[r], "qx,qy,qz,qw", "quaternion is not unit (Hamilton, scalar last)",
                     fmt::format("norm {}", qt.norm()));
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(row[pc[0]], row[pc[1]], row[pc[2]]);
  T.linear() = qt.normalized().toRotationMatrix();
  return T;
}

}  // namespace

bool compensation_pose_mode(const CsvTable& t, const std::string& path, int dof) {
  const bool pose_mode = t.column("x") >= 0;
  if (t.rows.empty()) throw InputError(path, 2, "rows", "no target rows");
  if (!pose_mode && !all_found(joint_columns(t, dof)))
    throw InputError(path, 1, "header",
                     fmt::format("expected x,y,z,qx,qy,qz,qw (pose targets) or q1..q{} (nominal joint commands)", dof));
  return pose_mode;
}

CompensationTargets read_compensation_targets(const CsvTable& t, const std::string& path, const KinematicChain& cal,
                                              const KinematicChain* nominal) {
  CompensationTargets out;
  out.pose_mode = compensation_pose_mode(t, path, cal.dof());
  const std::vector<int> qc = joint_columns(t, cal.dof());
  const bool have_q = all_found(qc);
  std::vector<int> pc;
  if (out.pose_mode)
    for (const char* c : {"x", "y", "z", "qx", "qy", "qz", "qw"}) pc.push_back(t.require_column(c));
  for (size_t r = 0; r < t.rows.size(); ++r) {
    Eigen::VectorXd q;
    if (have_q) q = joint_row(t, r, qc, path, cal);
    if (out.pose_mode) {
      out.targets.push_back(pose_row(t, r, pc, path));
    } else {
      MB_DEMAND(nominal != nullptr, "nominal-command targets need the nominal chain");
      out.targets.push_back(forward_kinematics(*nominal, q));
    }
    if (have_q) out.seeds.push_back(q);
    out.lines.push_back(t.line_of_row[r]);
  }
  return out;
}

CompensateSummary compensate_targets(const KinematicChain& cal, const CompensationTargets& t,
                                     const calib::CompensationOptions& o, Rng& rng) {
  CompensateSummary s;
  s.pose_mode = t.pose_mode;
  s.dof = cal.dof();
  s.max_joint_change_rad = o.max_joint_change_rad;
  s.commands = calib::compensate(cal, t.targets, t.seeds, rng, o);
  for (size_t i = 0; i < s.commands.size(); ++i) {
    const auto& c = s.commands[i];
    if (c.ok) {
      ++s.reached;
      s.worst_position_error_m = std::max(s.worst_position_error_m, c.position_error_m);
      if (std::isfinite(c.max_joint_change_rad))
        s.worst_joint_change_rad = std::max(s.worst_joint_change_rad, c.max_joint_change_rad);
    } else {
      s.failed.push_back({static_cast<int>(i + 1), t.lines[i], c.reason});
    }
  }
  return s;
}

std::string CompensateSummary::csv() const {
  std::vector<std::vector<double>> rows;
  for (const auto& c : commands) {
    // A refused command is not written: NaN joints cannot be sent by mistake.
    std::vector<double> r(dof, NAN);
    if (c.ok) r.assign(c.q.data(), c.q.data() + c.q.size());
    r.push_back(1e3 * c.position_error_m);
    r.push_back(1e3 * c.rotation_error_rad);
    r.push_back(c.max_joint_change_rad);
    r.push_back(c.ok ? 1 : 0);
    rows.push_back(r);
  }
  auto header = calib::joint_header(dof);
  header.insert(header.end(), {"position_error_mm", "rotation_error_mrad", "max_joint_change_rad", "ok"});
  return format_csv(header, rows);
}

json CompensateSummary::to_json() const {
  json failed_json = json::array();
  for (const auto& f : failed) failed_json.push_back({{"row", f.row}, {"line", f.line}, {"reason", f.reason}});
  return {{"metrobot", metrobot},
          {"calibration", calibration},
          {"targets_file", targets_file},
          {"mode", pose_mode ? "poses" : "nominal joint commands"},
          {"note",
           "ok = 1 when FK(calibrated, q) reaches the target within the joint limits and, for "
           "seeded targets, on the seed command's IK branch (max |q - seed| <= max_joint_change_rad); "
           "refused rows have NaN joints and their reason under 'failed'"},
          {"targets", commands.size()},
          {"reached", reached},
          {"worst_position_error_mm", 1e3 * worst_position_error_m},
          {"worst_joint_change_rad", worst_joint_change_rad},
          {"max_joint_change_rad", max_joint_change_rad},
          {"failed", failed_json},
          {"seed", seed}};
}

std::string CompensateSummary::brief_report() const {
  return fmt::format(
      "compensated {} targets: {} reached (worst position error {:.2e} mm, largest joint change {:.4f} "
      "rad)",
      targets(), reached, 1e3 * worst_position_error_m, worst_joint_change_rad);
}

}  // namespace metrobot::pipelines
