#pragma once
// Inverse kinematics by damped least squares (Levenberg-Marquardt on the 6D
// pose error; Wampler 1986 / Nakamura-Hanafusa damping), multi-start from
// random seeds within the joint limits. Numeric kernel: never throws.
#include <optional>

#include "metrobot/robot/kinematics.hpp"

namespace metrobot {

struct IkOptions {
  double position_tolerance_m = 1e-7;
  double rotation_tolerance_rad = 1e-7;
  int max_iterations = 150;
  int restarts = 30;               ///< random restarts after the given seed
  double damping = 1e-3;           ///< lambda^2 floor
  double rotation_weight_m = 0.2;  ///< metres per radian when mixing errors
  /// Weight of the pull towards the middle of the joint ranges in the null
  /// space (redundant arms), 0 to disable.
  double centering_gain = 0.05;
};

enum class IkStatus { Converged, NotConverged };

struct IkResult {
  IkStatus status = IkStatus::NotConverged;
  Eigen::VectorXd q;
  double position_error_m = 0, rotation_error_rad = 0;
  int iterations = 0;
};

/// Solves T_base_tip(q) = target within the joint limits, starting from
/// `q_seed` and then from random seeds (rng). Among converged solutions it
/// returns the closest to q_seed.
IkResult solve_ik(const KinematicChain& chain, const Iso3& T_base_target, const Eigen::VectorXd& q_seed, Rng& rng,
                  const IkOptions& options = {});

}  // namespace metrobot
