#pragma once
// Coverage of the measurement surface around the scanned object from the
// turntable's set-ups (issue 12, steps 3-4), as a stage. The software knows
// the cell without the object, the turntable axis and the mesh it scanned
// (at turntable angle 0, base frame); it grows that mesh by a safety
// distance into a collision object of the cell, so the arm never touches
// what it just scanned, turns the object (and the probe poses on the
// measurement surface with it) to every candidate angle, checks every pose's
// reachability (IK, joint limits, collisions, singularities) and lets
// plan::plan_coverage choose the set-ups and assign every point to one.
// Nothing here reads a simulated truth: the mesh is the scanned one.
//
// Frames: the robot base; poses given at angle 0 are turned by
// plan::Turntable::rotation(angle) to where the probe must be at that angle.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "metrobot/core/geometry.hpp"
#include "metrobot/core/mesh.hpp"
#include "metrobot/planning/collision_world.hpp"
#include "metrobot/planning/coverage.hpp"
#include "metrobot/planning/environment.hpp"
#include "metrobot/planning/reachability.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::pipelines {

/// `mesh` (closed, outward-oriented) with every vertex moved outward so that
/// each face it touches moves by at least `distance_m`: along its
/// area-weighted normal by distance_m / min over its faces of (n_v . n_f),
/// capped at 3 x distance_m (a sharp spike). A convex mesh's faces move by
/// exactly distance_m where their vertices agree; a box's edges and corners
/// stay sharp. UsageError on a negative or non-finite distance.
TriMesh grown_mesh(const TriMesh& mesh, double distance_m);

struct CoverageRequest {
  const RobotModel* robot = nullptr;
  const KinematicChain* chain = nullptr;
  plan::Environment cell;                    ///< the cell without the object
  TriMesh object_base;                       ///< the scanned object at angle 0, base frame (closed, outward)
  double safety_distance_m = 0.01;           ///< the object's collision mesh grows by this
  std::vector<plan::MeasurementPose> poses;  ///< probe poses at angle 0 (z: the probe axis)
  plan::Turntable turntable;
  std::vector<double> candidate_angles_rad = {0.0};
  bool use_all = false;  ///< configured angles: every one is a set-up, in the order given
  plan::ToolGeometry tool;
  plan::CollisionOptions collision;
  plan::ReachabilityOptions reach;
  plan::CoverageOptions coverage;
  Eigen::VectorXd home;  ///< IK starts from here at every angle (empty: the chain's mid-range)
  unsigned long seed = 1;
  int threads = 0;  ///< reachability checks in parallel (<= 0: every core); results do not depend on it
  /// InputError naming the field (safety_distance_m, candidate_angles_rad,
  /// turntable.*, poses, object_base); UsageError on missing robot/chain.
  void validate() const;
};

struct CoverageStage {
  plan::CoveragePlan plan;
  std::vector<double> setup_angles_rad;  ///< per chosen set-up
  /// Per chosen set-up: the points assigned to it (indices into the
  /// request's poses, visiting order) and their probe poses at its angle.
  std::vector<std::vector<int>> setup_points;
  std::vector<std::vector<plan::MeasurementPose>> setup_poses;
  std::vector<std::vector<Eigen::VectorXd>> setup_configurations;  ///< IK solution per assigned point
  std::vector<int> unreachable;                                    ///< points no chosen set-up reaches
  int points = 0;
  double safety_distance_m = 0;
  double time_s = 0;
  /// {"points", "covered", "coverage", "coverable", "setups": [{"angle_deg",
  /// "points"}], "candidates_deg", "unreachable": [{"point", "reason"}], ...}
  nlohmann::json to_json() const;
  std::string brief_report() const;
};

/// Reachability at every candidate angle, then the set-ups. Progress is
/// logged per angle (spdlog info).
CoverageStage plan_measurement_coverage(const CoverageRequest& request);

/// Top and side views (base frame, at angle 0) of the measurement points,
/// coloured by the set-up that measures them, unreachable ones in red, with
/// the object's outline: what the report shows beside the coverage figure.
std::string coverage_svg(const CoverageStage& stage, const std::vector<plan::MeasurementPose>& poses_at_angle0,
                         const TriMesh& object_base);

}  // namespace metrobot::pipelines
