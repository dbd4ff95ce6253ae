#pragma once
// Joint-space motion planning between configurations: a straight joint-space
// segment when it is valid, otherwise OMPL (RRTConnect by default) with the
// collision world as validity checker; path simplification; dense
// re-validation of the final path (collisions and singularities); time
// parameterisation under velocity and acceleration scaling.
#include <string>
#include <vector>

#include "metrobot/planning/collision_world.hpp"

namespace metrobot::plan {

struct PlannerOptions {
  std::string planner = "RRTConnect";  ///< RRTConnect | RRT | PRM
  /// Per planning attempt: the sampling planner stops after this many
  /// iterations (deterministic: the same path on a fast or a loaded machine)...
  int max_iterations = 20000;
  /// ... or after this wall-clock time, a safety cap only (it makes the result
  /// depend on the machine's speed if reached; a timed-out attempt says so).
  double time_limit_s = 30.0;
  int simplify_iterations =
      100000;  ///< path-simplification budget (condition checks, deterministic; it usually converges long before)
  int attempts = 3;
  double resolution_rad = 0.02;  ///< max joint step between checked states
  bool simplify = true;
  /// Along the path: smallest singular value of the translation rows of the
  /// Jacobian below which a state counts as singular (0 disables).
  double min_sigma_translation = 0.005;
  double velocity_scaling = 0.3;         ///< fraction of the URDF joint velocity limits
  double acceleration_scaling = 0.3;     ///< fraction of `max_acceleration_rad_s2`
  double max_acceleration_rad_s2 = 5.0;  ///< nominal joint acceleration limit
  unsigned long seed = 1;
  void validate() const;
};

struct PlannedPath {
  bool ok = false;
  std::string reason;                   ///< why planning failed
  std::vector<Eigen::VectorXd> points;  ///< joint path, front = start, back = goal
  std::vector<double> times_s;          ///< time stamp of each point (trapezoidal profiles)
  double length_rad = 0;                ///< joint-space length
  double min_sigma_translation = 0;     ///< along the densely checked path
  double planning_time_s = 0;
  bool used_sampling_planner = false;
  long planner_iterations = 0;  ///< of the sampling planner, over all attempts
};

class MotionPlanner {
 public:
  MotionPlanner(const KinematicChain& chain, const CollisionWorld& world, const PlannerOptions& options = {});
  PlannedPath plan(const Eigen::VectorXd& from, const Eigen::VectorXd& to) const;
  /// Dense validity of a polyline (collision; singularity threshold if set).
  bool path_valid(const std::vector<Eigen::VectorXd>& points, std::string* why, double* min_sigma = nullptr) const;

 private:
  KinematicChain chain_;
  const CollisionWorld& world_;
  PlannerOptions o_;
};

/// Time stamps for a joint path: each segment is a synchronised trapezoidal
/// profile (rest to rest) under per-joint velocity and acceleration limits.
std::vector<double> time_parameterize(const std::vector<Eigen::VectorXd>& points, const Eigen::VectorXd& vmax,
                                      const Eigen::VectorXd& amax);
/// Duration of a rest-to-rest trapezoidal (or triangular) move of `distance`.
double trapezoid_duration(double distance, double vmax, double amax);

}  // namespace metrobot::plan
