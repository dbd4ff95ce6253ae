#include "metrobot/robot/gravity.hpp"

#include "metrobot/core/error.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace metrobot {

Eigen::VectorXd gravity_torque(const KinematicChain& chain, const std::vector<ChainMass>& masses,
                               const Eigen::VectorXd& q, const Vec3& g_base) {
  MB_EXPECT(q.size() == chain.dof(), "gravity_torque: q has the wrong size");
  const std::vector<Iso3> frames = link_frames(chain, q);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(chain.dof());
  for (const ChainMass& m : masses) {
    MB_EXPECT(m.joint >= 0 && m.joint < static_cast<int>(chain.joints.size()), "gravity_torque: bad joint index");
    const Vec3 p = frames[m.joint] * m.com_m;
    const Vec3 F = m.mass_kg * g_base;
    for (int i = 0; i < chain.dof() && chain.active[i] <= m.joint; ++i) {
      const Joint& j = chain.joints[chain.active[i]];
      const Iso3& T = frames[chain.active[i]];  // the joint's frame after its motion: the axis is unchanged
      const Vec3 a = T.linear() * j.axis;
      tau[i] += j.type == JointType::Prismatic ? a.dot(F) : a.dot((p - T.translation()).cross(F));
    }
  }
  return tau;
}

}  // namespace metrobot
