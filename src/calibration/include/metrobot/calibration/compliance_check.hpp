#pragma once
// Does joint compliance explain what a rigid identification leaves? After a
// rigid fit, the residual r is regressed on the marker displacements that a
// compliance c_i = 1 / k_i of each joint would cause, dp/dq_i tau_i(q), with
// tau the gravity torque of the links (the URDF's <inertial>s, as the user's
// robot description states them) and of the tool (the markers YAML's
// `mass_kg`, `com`), after removing from those columns what the rigid
// parameters can already absorb (projection onto the orthogonal complement of
// the identification Jacobian). One Gauss-Newton step of the joint
// rigid + compliance problem from the rigid solution: linear in c to first
// order, so close to the joint least-squares estimate while the deflections
// are small (mrad). The stiffness the simulation gave the true arm is never
// read. Units: rad/(N m), N m/rad.
#include <string>
#include <vector>

#include "metrobot/calibration/identification.hpp"
#include "metrobot/calibration/measurements.hpp"
#include "metrobot/calibration/model.hpp"
#include "metrobot/robot/gravity.hpp"

namespace metrobot::calib {

struct ComplianceCheck {
  bool tested = false;              ///< false without masses, a stated noise or residuals
  std::vector<std::string> joints;  ///< active joint names
  Eigen::VectorXd compliance;       ///< rad/(N m) per joint (0 where held)
  Eigen::VectorXd compliance_std;   ///< its standard deviation (a posteriori)
  std::vector<bool> identified;     ///< false: held (reason in held_reason)
  std::vector<std::string> held_reason;
  int n_identified = 0;
  double chi2_drop = 0;              ///< drop of sum r^2 / sigma^2 that the compliances bring
  double p_value = 1;                ///< of that drop under a rigid arm (chi-square, n_identified dof)
  double excess_explained = 0;       ///< chi2_drop / (chi2 - dof) of the rigid fit, clipped to [0, 1]
  double residual_rms_after_mm = 0;  ///< per coordinate, rigid + compliance
  /// Significant (p < 1e-3) and explains at least half the rigid fit's excess.
  bool explains() const { return tested && p_value < 1e-3 && excess_explained >= 0.5; }
  /// N m/rad; +inf where the compliance estimate is <= 0 or held.
  double stiffness(int i) const;
  double stiffness_std(int i) const;  ///< std of 1 / c (first order: std_c / c^2)
};

/// The check for `result` (a rigid identification of `data` on `model`)
/// with `masses` of model.chain() (chain_masses()) and the stated noise per
/// axis (`adequacy` of the rigid fit gives chi2 and dof). A joint whose
/// column is zero (gravity exerts no torque about it, e.g. a vertical first
/// axis) or is absorbed by the rigid parameters (less than 1e-3 of its norm
/// remains after the projection) is held, with the reason.
ComplianceCheck check_compliance(const CalibrationModel& model, const IdentificationResult& result,
                                 const std::vector<Observation>& data, const std::vector<ChainMass>& masses,
                                 const Adequacy& adequacy);

}  // namespace metrobot::calib
