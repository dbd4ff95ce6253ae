#pragma once
// Calibration measurements and their CSV format:
//   q1,...,qN,m1_x,m1_y,m1_z,...,mM_x,mM_y,mM_z
// joints in rad (m for prismatic), marker positions in m in the tracker
// frame; NaN or an empty cell = marker not seen.
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::calib {

struct Observation {
  Eigen::VectorXd q;          ///< joint positions
  std::vector<Vec3> markers;  ///< tracker frame, NaN components = not seen
  int source_line = 0;        ///< line in the CSV (0 if synthetic)
  int observed_count() const;
};

std::vector<std::string> measurement_header(int dof, int n_markers);
std::vector<std::string> joint_header(int dof);

/// Reads a measurement CSV for a chain with `chain.dof()` joints and
/// `n_markers` markers. InputError (file, line, column) on missing or
/// unexpected columns, NaN joints, joints outside the limits by more than
/// 0.01 (rad or m: wrong units), marker coordinates beyond 50 m (not metres),
/// or a file without rows.
std::vector<Observation> read_measurements(const std::string& path, const KinematicChain& chain, int n_markers);

/// Reads joint configurations (header q1..qN; extra columns are an error).
std::vector<Eigen::VectorXd> read_configurations(const std::string& path, const KinematicChain& chain);

/// Plain CSV (header row, no comment lines: other tools read these files).
std::string format_measurements(const std::vector<Observation>& obs, int dof, int n_markers);
std::string format_configurations(const std::vector<Eigen::VectorXd>& qs);

}  // namespace metrobot::calib
