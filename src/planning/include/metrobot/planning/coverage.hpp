#pragma once
// Covering a closed measurement surface from several set-ups of a turntable
// (issue 12.4): the object turns about the table's axis between set-ups, so a
// point the arm cannot reach at one angle (behind the object, under the
// wrist's singular cone, in collision) may be reachable at another. Given the
// reachability of every point at every candidate angle, the set-ups are
// chosen (the fewest that cover every point some candidate reaches, at most
// `max_setups`, each bringing at least `min_gain_fraction` of the points; for
// k set-ups the best k-subset by enumeration while there are at most 2e5 of
// them, else greedily, Chvatal's set cover within 1 + ln n of the fewest) or
// taken as configured, and every point is assigned to the chosen set-up
// where its clearance to the cell is largest.
//
// Frames: the turntable axis in the robot base frame; a point's coordinates
// at angle 0 are rotated by Turntable::rotation(angle) to where it is at that
// angle (the object turns with the table, the arm and the cell do not).
#include <functional>
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"
#include "metrobot/planning/reachability.hpp"

namespace metrobot::plan {

struct Turntable {
  Vec3 axis_point_m = Vec3::Zero();  ///< a point of the axis, base frame
  Vec3 axis = Vec3::UnitZ();         ///< unit; positive angles turn counter-clockwise seen from its tip
  /// T_base(angle) <- base(0): where a point fixed to the table at angle 0 is at `angle_rad`.
  Iso3 rotation(double angle_rad) const;
  void validate() const;  ///< InputError naming axis_point_m / axis
};

struct CoverageOptions {
  int max_setups = 4;               ///< at most this many set-ups when choosing
  double min_gain_fraction = 0.01;  ///< a set-up must add at least this fraction of the points
  void validate() const;            ///< InputError naming the field
};

struct CoveragePlan {
  std::vector<double> candidate_angles_rad;
  std::vector<int> setups;          ///< chosen set-ups: indices into candidate_angles_rad, in the order chosen
  std::vector<int> setup_of_point;  ///< index into `setups`; -1 when no candidate angle reaches the point
  /// per candidate angle, per point (as the reach function returned them)
  std::vector<std::vector<WaypointResult>> reach;
  std::vector<int> points_per_setup;
  int covered = 0;
  double coverage = 0;  ///< covered / points (0-1)
  /// For a point no chosen set-up reaches: the reasons at every candidate
  /// angle, "angle 120 deg: collision: ...; ..." (empty for covered points).
  std::vector<std::string> reason_unreachable;
  /// Points covered if every candidate angle were used (what choosing left out).
  int coverable = 0;
};

/// Reachability of every point at one turntable angle (the caller turns the
/// points and the object's collision mesh by Turntable::rotation(angle)).
using ReachAtAngle = std::function<std::vector<WaypointResult>(double angle_rad)>;

/// Chooses set-ups among `candidate_angles_rad` (or, with `use_all`, uses
/// every candidate in the order given) and assigns the `n_points` points.
/// UsageError when a reach call returns a different number of results.
CoveragePlan plan_coverage(int n_points, const std::vector<double>& candidate_angles_rad, const ReachAtAngle& reach,
                           const CoverageOptions& options, bool use_all = false);

}  // namespace metrobot::plan
