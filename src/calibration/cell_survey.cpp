#include "metrobot/calibration/cell_survey.hpp"

#include <cmath>
#include <random>
#include <vector>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/handeye/handeye.hpp"
#include "metrobot/handeye/simulation.hpp"

namespace metrobot::calib {

CellSurvey survey_cell(const KinematicChain& believed, const KinematicChain& truth, const ModelError& model,
                       double robot_sigma_t, double robot_sigma_r, const std::string& source, Rng& rng) {
  // Simulation truths: the tracker 2 m from the true base, a marker body on the flange.
  const Iso3 T_tracker_truebase = make_transform(Vec3(1.6, -1.1, 0.4), Vec3(0.02, -0.03, 2.4));
  const Iso3 T_trueflange_marker = make_transform(Vec3(0.01, 0.03, 0.07), Vec3(0.1, 0.2, 0.3));
  // A regular tetrahedron of markers around the body's origin (rotation std sigma / sqrt(0.02 m^2) = 1.4 mrad).
  const std::vector<Vec3> markers = {Vec3(0.05, 0.05, 0.05), Vec3(0.05, -0.05, -0.05), Vec3(-0.05, 0.05, -0.05),
                                     Vec3(-0.05, -0.05, 0.05)};
  const Eigen::VectorXd lo = believed.lower(), hi = believed.upper();
  std::uniform_real_distribution<double> U(0.1, 0.9);  // away from the limits, as a survey program would be
  handeye::PoseData d;
  d.robot_source = "cell survey: believed FK";
  d.camera_source = "cell survey: tracker";
  for (int k = 0; k < kSurveyConfigurations; ++k) {
    Eigen::VectorXd q(believed.dof());
    for (int i = 0; i < q.size(); ++i) q[i] = lo[i] + (hi[i] - lo[i]) * U(rng);
    const Iso3 flange_true = handeye::perturb_pose(forward_kinematics(truth, q), robot_sigma_r, robot_sigma_t, rng);
    const Iso3 M_true = T_tracker_truebase * flange_true * T_trueflange_marker;
    std::vector<Vec3> measured;
    for (const Vec3& p : markers) measured.push_back(M_true * p + random_normal3(rng, kTrackerNoise_m));
    Iso3 M = Iso3::Identity();
    MB_DEMAND(fit_rigid(markers, measured, M), "cell survey: degenerate marker body");
    d.T_base_flange.push_back(forward_kinematics(believed, q));
    d.T_camera_target.push_back(M);
  }
  handeye::SolveOptions o;
  o.mode = handeye::Mode::EyeToHand;
  o.max_sigma0 = 0;                                    // checked below with the survey's own message
  o.noise.camera_translation_m = kTrackerNoise_m / 2;  // 4 markers
  o.noise.camera_rotation_rad = kTrackerNoise_m / std::sqrt(0.02);
  o.noise.robot_translation_m = std::hypot(robot_sigma_t, model.translation_m);
  o.noise.robot_rotation_rad = std::hypot(robot_sigma_r, model.rotation_rad);
  const handeye::HandEyeResult r = handeye::solve_hand_eye(d, o);
  CellSurvey s;
  s.configurations = kSurveyConfigurations;
  s.sigma0 = r.sigma0;
  s.residual_translation_rms_m = 1e-3 * r.pose_residuals.translation_rms_mm;
  s.residual_rotation_rms_rad = 1e-3 * r.pose_residuals.rotation_rms_mrad;
  s.T_believed_truebase = r.X * T_tracker_truebase;
  s.T_believedflange_trueflange = r.Z * T_trueflange_marker.inverse();
  s.brief = r.brief_report();
  if (r.sigma0 > 5)
    throw InputError(source, 0, "robot.urdf",
                     fmt::format("the cell survey does not fit the believed model: residuals {:.3f} mm / {:.3f} mrad "
                                 "RMS are {:.1f}x what the tracker noise, the robot noise and the model's stated "
                                 "error ({:.3f} mm, {}) allow. The believed URDF is worse than stated: calibrate it, "
                                 "or set robot.model_error_m",
                                 1e3 * s.residual_translation_rms_m, 1e3 * s.residual_rotation_rms_rad, r.sigma0,
                                 1e3 * model.translation_m, model.source));
  return s;
}

Iso3 TrueArm::tool_pose(const Eigen::VectorXd& q) const {
  return survey.T_believed_truebase * forward_kinematics(*chain, q) * survey.T_believedflange_trueflange.inverse();
}

}  // namespace metrobot::calib
