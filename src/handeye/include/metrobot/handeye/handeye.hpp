#pragma once
// Hand-eye calibration: AX = XB closed forms, the robot-world form AX = ZB,
// and a maximum-likelihood refinement of both transforms on all absolute poses.
//
// Frames (T_a_b maps coordinates in frame b to frame a; metres, radians):
//  - eye-in-hand (camera on the flange, target fixed in the cell):
//      X = T_flange_camera, Z = T_base_target,
//      T_base_flange_i * X * T_camera_target_i = Z for every pose i.
//  - eye-to-hand (camera fixed in the cell, target on the flange):
//      X = T_base_camera, Z = T_flange_target,
//      T_flange_base_i * X * T_camera_target_i = Z  (the same equation with the
//      robot poses inverted).
// Internally every solver sees "robot-side" poses P_i (T_base_flange_i, or its
// inverse for eye-to-hand) and camera poses C_i = T_camera_target_i, with
// P_i X C_i = Z. Relative motions of a pair (i, j):
//      A = P_j^-1 P_i,  B = C_j C_i^-1,  A X = X B.
//
// Noise model (NoiseModel): a measured pose T = (R, t) is (Exp(w) R, t + v) with
// w ~ N(0, s_rot^2 I3), v ~ N(0, s_trans^2 I3), independently for every camera
// pose and every robot pose. The refinement weighs each pose by the effective
// covariance of its camera-frame residual (camera noise plus the robot noise
// propagated to first order), so it is the linearised errors-in-variables ML
// estimator and its covariance is the Cramer-Rao bound at the solution.
//
// Reported uncertainties use the same perturbation as the noise model: the true
// X is (Exp(dw) R_X, t_X + dt) with [dw; dt] ~ N(0, covariance block); the
// standard deviations are [rotation about x, y, z (rad); translation x, y, z (m)]
// in the parent frame of the transform (flange for T_flange_camera, base for
// T_base_target). They are scaled by the fitted noise (the a posteriori
// variance factor max(1, sigma0^2)): residuals 3x the noise model mean
// standard deviations 3x the model's; they never claim less than the model.
// Residuals an order of magnitude beyond the noise model (sigma0 >
// SolveOptions::max_sigma0) are not noise: solve_hand_eye() refuses them
// (InputError) naming the likely causes it can test (the other frame
// convention, quaternions written scalar first) and those it cannot (pose pairing).
//
// Error tiers: solve_hand_eye() throws InputError for bad or degenerate user
// data (fewer than 3 poses, near-zero relative rotations, all relative rotation
// axes parallel); the closed-form kernels return a status and never throw.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "metrobot/core/geometry.hpp"
#include "metrobot/core/robust_loss.hpp"

namespace metrobot::handeye {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat12 = Eigen::Matrix<double, 12, 12>;

enum class Mode { EyeInHand, EyeToHand };

/// park | daniilidis | shah (closed forms alone) | refined (every closed form,
/// the best one on the absolute poses as the start, then the ML refinement).
enum class Method { Park, Daniilidis, Shah, Refined };
/// "park", "daniilidis", "shah", "refined".
const char* to_string(Method m);
/// The names, in declaration order.
std::vector<std::string> method_names();
/// InputError naming `field` (line 0), listing the names with a did-you-mean.
Method method_from_string(const std::string& name, const std::string& field = "method");

/// "eye_in_hand" / "eye_to_hand".
std::string mode_name(Mode m);
/// Names of X and Z in this mode: T_flange_camera / T_base_target (eye-in-hand),
/// T_base_camera / T_flange_target (eye-to-hand).
std::string x_name(Mode m);
std::string z_name(Mode m);

/// Per-axis standard deviations of the pose measurements (see the file comment).
struct NoiseModel {
  double camera_rotation_rad = 2e-3;    ///< camera (target-in-camera) rotation noise, rad per axis
  double camera_translation_m = 1e-3;   ///< camera translation noise, m per axis
  double robot_rotation_rad = 0.5e-3;   ///< robot (flange-in-base) rotation noise, rad per axis
  double robot_translation_m = 0.1e-3;  ///< robot translation noise, m per axis
  /// Camera sigmas must be > 0 (they set the weights), robot sigmas >= 0.
  void validate() const;
};

/// The user's poses: one robot pose and one camera pose per station.
struct PoseData {
  std::vector<Iso3> T_base_flange;           ///< flange in base (robot forward kinematics)
  std::vector<Iso3> T_camera_target;         ///< target in camera (e.g. from a calibration board)
  std::string robot_source = "robot poses";  ///< names used in messages (file paths)
  std::string camera_source = "camera poses";
  std::vector<int> robot_lines, camera_lines;  ///< 1-based source lines (optional)
};

struct SolveOptions {
  Mode mode = Mode::EyeInHand;
  Method method = Method::Refined;
  NoiseModel noise;
  /// Robust loss of the refinement on whitened pose residuals.
  RobustLoss loss = RobustLoss::None;
  double loss_scale = 3.0;   ///< robust loss scale, in units of the pose's own sigma
  int max_iterations = 100;  ///< Levenberg-Marquardt iterations per pass
  /// Degeneracy tests on the relative robot motions of all pose pairs:
  double min_rotation_rad = 0.05;     ///< the largest relative rotation must exceed this
  double min_axis_spread_rad = 0.03;  ///< RMS angle of the rotation axes off their main direction
  /// Pairs rotating by more than this are left out of the AX = XB closed forms
  /// (their rotation axis and quaternion sign become ambiguous near pi).
  double max_pair_angle_rad = 2.8;
  /// A pair's robot and camera motions rotate by the same angle; a median
  /// disagreement above this means the rows do not correspond (InputError).
  double max_rotation_mismatch_rad = 0.1;
  /// Residuals above this many times the noise model (sigma0) are refused
  /// (InputError with the likely causes); 0 disables the check.
  double max_sigma0 = 10.0;
  void validate() const;  ///< InputError naming the bad field
};

/// A closed-form solution (kernels never throw).
struct ClosedFormResult {
  bool ok = false;
  std::string message;  ///< why it failed, if it did
  Iso3 X = Iso3::Identity();
  Iso3 Z = Iso3::Identity();
};

/// Relative motion pairs (i < j) whose robot rotation lies in
/// [min_angle, max_angle]; A = P_j^-1 P_i, B = C_j C_i^-1.
struct MotionPairs {
  std::vector<Iso3> A, B;
  std::vector<std::pair<int, int>> index;
};
MotionPairs make_pairs(const std::vector<Iso3>& P, const std::vector<Iso3>& C, double min_angle_rad,
                       double max_angle_rad);

/// Park & Martin 1994: R_X from the rotation logs (orthogonal Procrustes of
/// log R_A = R_X log R_B), t_X by linear least squares; Z by averaging P_i X C_i.
ClosedFormResult solve_park(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const SolveOptions& o);
/// Daniilidis 1999: dual quaternions, quaternion signs chosen per pair so that
/// the scalar parts agree, SVD of the 6N x 8 system, and the unit / orthogonal
/// combination of the two null-space vectors; Z by averaging.
ClosedFormResult solve_daniilidis(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const SolveOptions& o);
/// Robot-world-hand-eye P_i X = Z C_i^-1 in Kronecker form (Li, Wang & Wu 2010;
/// Shah 2013): null vector of the 9N x 18 rotation system, orthonormalised,
/// then X and Z translations by linear least squares on the absolute poses.
ClosedFormResult solve_shah(const std::vector<Iso3>& P, const std::vector<Iso3>& C);

/// Robot-side poses for the mode (T_base_flange or its inverse).
std::vector<Iso3> robot_side(const std::vector<Iso3>& T_base_flange, Mode m);

/// Result of the degeneracy tests.
struct Conditioning {
  bool ok = false;
  std::string reason;  ///< human-readable, set when !ok
  std::string field;   ///< the data field at fault (for InputError)
  int n_poses = 0;
  int n_pairs = 0;                   ///< pairs used by the AX = XB closed forms
  double max_rotation_rad = 0;       ///< largest relative robot rotation
  double axis_spread_rad = 0;        ///< RMS angle of the axes off their main direction
  double rotation_mismatch_rad = 0;  ///< median |angle(A) - angle(B)| over pairs (data consistency)
};
Conditioning check_conditioning(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const SolveOptions& o);

struct ResidualStats {
  int count = 0;
  double rotation_rms_mrad = 0, rotation_max_mrad = 0;
  double translation_rms_mm = 0, translation_max_mm = 0;
};

struct HandEyeResult {
  Mode mode = Mode::EyeInHand;
  std::string method;          ///< method asked for (to_string(Method))
  std::string initial_method;  ///< closed form that started the refinement ("" for closed forms)
  Iso3 X = Iso3::Identity();   ///< T_flange_camera (eye-in-hand) or T_base_camera
  Iso3 Z = Iso3::Identity();   ///< T_base_target (eye-in-hand) or T_flange_target
  /// Covariance of [dw_X, dt_X, dw_Z, dt_Z] (see the file comment); only for
  /// "refined". Scaled by variance_factor, as are std_X and std_Z.
  bool has_covariance = false;
  double variance_factor = 1;  ///< max(1, sigma0^2): the noise model's covariance times this
  Mat12 covariance = Mat12::Zero();
  Vec6 std_X = Vec6::Zero(), std_Z = Vec6::Zero();
  /// Camera-frame residuals of every absolute pose: measured T_camera_target_i
  /// against X^-1 P_i^-1 Z.
  ResidualStats pose_residuals;
  double chi2 = 0;    ///< sum of whitened squared pose residuals
  int dof = 0;        ///< 6 N - 12
  double sigma0 = 0;  ///< sqrt(chi2 / dof): about 1 when the noise model fits
  /// The classic "reprojection" figure of other tools: inconsistency of A X
  /// against X B over the motion pairs. It is NOT the error of X (it mixes the
  /// noise of two poses per pair and overstates the true error several-fold).
  ResidualStats motion_consistency;
  Conditioning conditioning;
  int iterations = 0;
  bool converged = true;
  std::string termination;
  double time_s = 0;
  std::string brief_report() const;
};

/// Checks the options and the data (InputError naming file and field for
/// degenerate pose sets), then solves with `o.method`.
HandEyeResult solve_hand_eye(const PoseData& data, const SolveOptions& o);

/// The refinement alone (Ceres), from X0, Z0 on robot-side poses P and camera
/// poses C; fills X, Z, covariance, stds, pose residuals, chi2, iterations and
/// termination of `out`. Two passes: the second re-linearises the weights.
void refine(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const Iso3& X0, const Iso3& Z0,
            const SolveOptions& o, HandEyeResult& out);

/// Whitened chi-square of every absolute pose at (X, Z) under the noise model
/// (fills chi2, dof = 6 N - 12 and sigma0 of `out`).
void noise_model_fit(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const Iso3& X, const Iso3& Z,
                     const SolveOptions& o, HandEyeResult& out);

/// Effective 6x6 covariance of the camera-frame residual [log(R_meas R_pred^T);
/// t_meas - t_pred] of pose i at (X, Z): camera noise plus the robot noise
/// propagated to first order (numeric Jacobian).
Eigen::Matrix<double, 6, 6> effective_covariance(const Iso3& P, const Iso3& X, const Iso3& Z, Mode m,
                                                 const NoiseModel& n);

/// Camera-frame pose residuals and A X vs X B consistency at (X, Z).
ResidualStats pose_residual_stats(const std::vector<Iso3>& P, const std::vector<Iso3>& C, const Iso3& X, const Iso3& Z);
ResidualStats motion_consistency_stats(const MotionPairs& pairs, const Iso3& X);

/// Error of an estimate against the truth: rotation angle (rad) and
/// translation distance (m).
struct PoseError {
  double rotation_rad = 0;
  double translation_m = 0;
};
PoseError pose_error(const Iso3& estimate, const Iso3& truth);

}  // namespace metrobot::handeye
