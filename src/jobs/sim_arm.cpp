#include "metrobot/jobs/sim_arm.hpp"

#include <cmath>
#include <random>
#include <vector>

#include "metrobot/core/error.hpp"
#include "metrobot/jobs/common.hpp"

namespace metrobot::jobs {

Iso3 TrueArm::tool_pose(const Eigen::VectorXd& q) const {
  return T_world_truebase * forward_kinematics(*chain, q) * T_believedflange_trueflange.inverse();
}

std::shared_ptr<const TrueArm> load_true_arm(const KinematicChain& believed, const std::string& true_urdf,
                                             const std::string& tool_link, unsigned long seed,
                                             const std::string& field) {
  auto arm = std::make_shared<TrueArm>();
  arm->urdf = resolve_robot(true_urdf);
  auto model = std::make_shared<RobotModel>(RobotModel::from_urdf_file(arm->urdf));
  auto chain = std::make_shared<KinematicChain>(model->chain(tool_link, "", field));
  if (chain->active_joint_names() != believed.active_joint_names())
    throw InputError(arm->urdf, 0, field, "its joints differ from the believed robot's (not the same arm)");
  arm->model = model;
  arm->chain = chain;
  // Placement: flange points and points 0.1 m along its axes at 300 random
  // configurations, alternating the base and flange fits.
  Rng rng(seed * 7 + 3);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Eigen::VectorXd lo = believed.lower(), hi = believed.upper();
  std::vector<Iso3> Tt, Tb;
  for (int k = 0; k < 300; ++k) {
    Eigen::VectorXd q(believed.dof());
    for (int i = 0; i < q.size(); ++i) q[i] = lo[i] + (hi[i] - lo[i]) * U(rng);
    Tt.push_back(forward_kinematics(*chain, q));
    Tb.push_back(forward_kinematics(believed, q));
  }
  const std::vector<Vec3> pts = {Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0, 0.1, 0), Vec3(0, 0, 0.1)};
  Iso3& B = arm->T_world_truebase;
  Iso3& E = arm->T_believedflange_trueflange;
  for (int it = 0; it < 30; ++it) {
    std::vector<Vec3> src, dst;
    for (size_t k = 0; k < Tt.size(); ++k)
      for (const Vec3& p : pts) {
        src.push_back(Tt[k] * p);
        dst.push_back(Tb[k] * (E * p));
      }
    MB_DEMAND(fit_rigid(src, dst, B), "true arm placement: degenerate point set");
    src.clear();
    dst.clear();
    for (size_t k = 0; k < Tt.size(); ++k)
      for (const Vec3& p : pts) {
        src.push_back(p);
        dst.push_back(Tb[k].inverse() * (B * (Tt[k] * p)));
      }
    MB_DEMAND(fit_rigid(src, dst, E), "true arm placement: degenerate point set");
  }
  double s2 = 0;
  for (size_t k = 0; k < Tt.size(); ++k)
    for (const Vec3& p : pts) s2 += (B * (Tt[k] * p) - Tb[k] * (E * p)).squaredNorm();
  arm->fit_rms_m = std::sqrt(s2 / double(Tt.size() * pts.size()));
  return arm;
}

}  // namespace metrobot::jobs
