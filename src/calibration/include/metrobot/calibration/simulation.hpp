#pragma once
// Simulated hardware for calibration: a "true" robot whose kinematics differ
// from its URDF by seeded errors on every joint origin (6 dof each, fixed
// joints included) and every joint offset, a marker body with manufacturing
// errors, and an optical tracker (frame anywhere in the room, Gaussian noise,
// optional occlusions and outliers). Optionally the true arm is compliant
// (compliance.hpp): its joints deflect under gravity, which no rigid model
// describes; off unless the caller sets TrueRobot::compliance.
#include <string>
#include <vector>

#include "metrobot/calibration/compliance.hpp"
#include "metrobot/calibration/measurements.hpp"

namespace metrobot::calib {

struct SimulationOptions {
  double origin_translation_sigma_m = 1.0e-3;  ///< per axis, every joint origin
  double origin_rotation_sigma_rad = 2.0e-3;   ///< per axis, every joint origin
  double joint_offset_sigma_rad = 2.0e-3;      ///< encoder zero offsets
  double marker_sigma_m = 1.0e-3;              ///< marker body vs its drawing, per axis
  double tracker_noise_m = 0.2e-3;             ///< measurement noise, per axis
  double tracker_distance_m = 2.5;             ///< tracker frame distance from the base
  double occlusion_probability = 0.0;          ///< per marker and configuration
  double outlier_probability = 0.0;            ///< per marker and configuration
  double outlier_magnitude_m = 5e-3;           ///< outlier offset (random direction)
  void validate() const;
};

struct TrueRobot {
  KinematicChain chain;           ///< true origins, offsets folded into them
  Eigen::VectorXd joint_offsets;  ///< rad (also folded into chain)
  std::vector<Vec3> markers;      ///< true marker positions, tool-link frame
  Iso3 T_tracker_base = Iso3::Identity();
  /// Joint compliance of the true arm (off by default; make_true_robot never
  /// sets it, so it draws nothing from the generator).
  JointCompliance compliance;
};

TrueRobot make_true_robot(const KinematicChain& nominal, const std::vector<Vec3>& nominal_markers,
                          const SimulationOptions& options, Rng& rng);

/// Noise-free marker positions of the true robot in the tracker frame at
/// encoder reading q (with compliance: at deflected_configuration(q); the
/// observation records q).
Observation true_observation(const TrueRobot& robot, const Eigen::VectorXd& q);

/// Tracker measurements at `qs` (noise, occlusions, outliers). If `truth` is
/// given it receives the noise-free positions (occluded ones included).
std::vector<Observation> simulate_measurements(const TrueRobot& robot, const std::vector<Eigen::VectorXd>& qs,
                                               const SimulationOptions& options, Rng& rng,
                                               std::vector<Observation>* truth = nullptr);

/// JSON description of the truth (for files written beside the data).
std::string true_robot_json(const TrueRobot& robot, const KinematicChain& nominal, unsigned long seed,
                            const SimulationOptions& options);

}  // namespace metrobot::calib
