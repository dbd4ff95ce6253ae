#pragma once
// The geometry stage of the whole-system chain (issue 12, steps 1-2): an
// object the software knows nothing about stands on a turntable whose axis it
// knows; the arm scans it at several table angles, and the scans become one
// closed surface at the acoustic resolution, in the robot base frame with
// the table at angle 0.
//
//   make_turntable_world   the simulated object at each angle (truth), the views
//   run_turntable_scan     hand-eye once; per angle the scan campaign stage and
//                          a pose-graph registration of its frames; the angle
//                          sets mapped back by the commanded angle and
//                          registered to each other (ICP); one closed surface
//                          (scan/closed_surface.hpp) on the table's top; decimated
//   evaluate_turntable_scan  against the true object at angle 0 (scoring only)
//
// Simulation: at a commanded angle theta the object really is at
// turntable.rotation(theta + e) * T_base_object(0), e ~ N(0, angle_sigma^2)
// seeded (e = 0 at theta = 0: the object was placed there). The estimator
// reads the commanded angles, the frames and the flange poses the robot
// reports, never the true object or the true angles.
//
// Frames: the robot base; T_a_b maps b to a; units m, rad. The object frame
// has its origin on the table's axis at the centre of its bottom face, z up
// (data/objects/cabinet.ply, scripts/make_cabinet.py).
#include <atomic>
#include <string>
#include <vector>

#include "metrobot/pipelines/scan_stages.hpp"
#include "metrobot/pipelines/turntable_decimate.hpp"
#include "metrobot/planning/coverage.hpp"
#include "metrobot/scan/closed_surface.hpp"
#include "metrobot/scan/registration.hpp"

namespace metrobot::pipelines {

/// How the angle sets are registered to each other: each set's points
/// (registered within the set, mapped back by the commanded angle,
/// downsampled, above the table's support layer) by point-to-plane ICP onto
/// the sets placed before it (set 0 is the reference: it defines angle 0),
/// `rounds` times over the sets. A correction beyond the limits or with a
/// fitness below min_fitness is refused (the commanded angle is kept).
struct TurntableRegistrationOptions {
  bool enabled = true;
  double voxel_m = 0.002;
  scan::IcpOptions icp = [] {
    scan::IcpOptions o;
    o.max_correspondence_m = 0.004;
    o.coarse_factor = 3.0;
    o.tukey_k_m = 0.0015;
    o.max_iterations = 40;
    o.information = false;
    return o;
  }();
  int rounds = 2;
  double min_fitness = 0.3;
  double max_correction_rad = 0.1, max_correction_m = 0.02;
  void validate() const;  ///< InputError naming registration.<field> (registration.icp.<field>)
};

struct TurntableScanConfig {
  /// The scan at every angle: object (simulation: a closed mesh in the
  /// object frame, object_xyz / object_rpy = T_base_object at angle 0),
  /// camera, hand-eye (truth, initial error, calibration), robot noise,
  /// placement, the registration of each angle's frames, seed. Its
  /// trajectory (ring: latitude; half-sphere: latitudes; radius; count per
  /// ring) gives the views about the aim point, limited to view_sector_rad.
  ScanRunConfig scan;
  /// Known to the software. axis_point_m is the centre of the table's top:
  /// the support plane passes through it, normal to the axis.
  plan::Turntable turntable;
  std::vector<double> angles_rad = {0.0, 2 * M_PI / 3, 4 * M_PI / 3};  ///< commanded, in the order scanned
  double angle_sigma_rad = 0.05 * M_PI / 180;  ///< simulation: error of each turn (seeded by scan.seed)
  /// Views aim at axis_point_m + aim_height_m * axis; per ring, `count`
  /// azimuths spread over this sector centred on the side facing the robot's
  /// base (2 pi: full rings). What one set-up of an arm beside the table sees.
  double aim_height_m = 0.125;
  double view_sector_rad = 2 * M_PI / 3;
  TurntableRegistrationOptions registration;
  /// Voxel, truncation, seal, support layer and the region's size; the
  /// support plane and the region's centre are set from the turntable.
  scan::ClosedSurfaceOptions surface = [] {
    scan::ClosedSurfaceOptions o;
    o.region_radius_m = 0.16;
    o.region_height_m = 0.30;
    o.voxel_m = 0.0025;
    o.truncation_m = 0.0075;
    return o;
  }();
  DecimateOptions decimate;  ///< target_edge_m: the acoustic resolution
  void validate() const;     ///< InputError naming the field (turntable.axis, angles_rad, ...)
};

/// The shipped example (tests, `metrobot characterize`'s defaults): the
/// object `object_path` (data/objects/cabinet.ply) standing at the centre of
/// a table whose top is at (0.55, 0, 0.10) m, axis z, turned 0.3 rad; D435
/// views on rings at 20 and 50 degrees, 0.40 m from a point 0.125 m above
/// the top, 4 per ring over the 120-degree sector facing the robot, direct
/// placement; registration clouds at 3 mm; closed surface at 2.5 mm;
/// decimated to 1 cm.
TurntableScanConfig turntable_example_config(const std::string& object_path);

/// The simulated world: one ScanWorld per commanded angle (the object where
/// it really is; the views, the same at every angle, aimed at the axis).
struct TurntableWorld {
  std::vector<ScanWorld> at_angle;
  std::vector<ScanRunConfig> config_at_angle;  ///< the scan's config with the object where it really is (the camera's)
  std::vector<double> true_angles_rad;         ///< simulation truth (scoring only)
  scan::TriMesh object_base;                   ///< the true object at angle 0, base frame (scoring only)
  Vec3 aim_m = Vec3::Zero();
};
/// InputError naming object.mesh when the object is not a closed,
/// consistently oriented surface, and the fields of cfg.validate().
TurntableWorld make_turntable_world(const TurntableScanConfig& cfg, const std::string& bunny_path = "");

struct TurntableAngleSet {
  double commanded_rad = 0;
  ScanCampaign campaign;
  int frames = 0;
  std::string registration_brief;  ///< of the set's own pose graph
  /// base(0) <- base(0) as mapped back by the commanded angle: what the ICP
  /// between the sets found (identity for set 0 or when refused).
  Iso3 correction = Iso3::Identity();
  bool registered = false;
  double fitness = 0, inlier_rmse_m = 0;
  std::string note;                  ///< why a correction was refused
  std::vector<Iso3> T_base0_camera;  ///< the set's camera poses in the angle-0 frame, as fused
  std::vector<scan::Cloud> clouds;   ///< preprocessed clouds, camera frames
};

struct TurntableScanResult {
  bool paused = false;  ///< stopped during a campaign (the same call resumes on the runner)
  HandEyeStage hand_eye;
  RegistrationPriors priors;
  std::vector<TurntableAngleSet> sets;
  scan::ClosedSurfaceResult surface;  ///< full resolution, base frame at angle 0
  DecimationResult decimated;         ///< the acoustic mesh: closed, outward, base frame at angle 0
  double time_campaign_s = 0, time_registration_s = 0, time_surface_s = 0, time_decimation_s = 0;
  /// {"hand_eye", "priors", "sets": [{commanded_rad, frames, registered, correction_*, fitness, ...}],
  /// "surface", "decimated", "time_s"}: what summary.json reports of the geometry.
  nlohmann::json to_json() const;
};

/// Runs the stage. `output` holds one campaign per angle (output/angle_K/
/// campaign); with `arm` the runner (durable: a stop pauses after the
/// current frame, `paused` is set, the same call resumes), without it direct
/// placement (a folder that already holds frames is refused). One arm for
/// every angle: its collision world is the cell with the table (the software
/// does not know the object). `priors`: those of each set's pose graph
/// (registration_priors()); when null, the hand-eye's std and the robot
/// noise in quadrature (no model error).
TurntableScanResult run_turntable_scan(const TurntableScanConfig& cfg, const TurntableWorld& world, const ScanArm* arm,
                                       const std::string& output, const RegistrationPriors* priors = nullptr,
                                       const std::atomic<bool>* stop = nullptr);

/// The result against the true object at angle 0 (simulation only).
struct TurntableEvaluation {
  /// Two-way mean surface distance (area-uniform samples of each mesh to the
  /// other's surface), full resolution and decimated.
  double chamfer_m = 0, chamfer_decimated_m = 0;
  double accuracy_m = 0, completeness_m = 0;  ///< the two halves of chamfer_m
  double volume_ratio = 0, volume_ratio_decimated = 0;
  /// Fraction of the true surface (bottom face excluded: it stands on the
  /// table) within coverage_tolerance_m of a measured point (every set's
  /// registered cloud): what the cameras saw.
  double coverage = 0, coverage_tolerance_m = 0.002;
  /// Per set: the true angle error, and the angle the cross-set correction
  /// left (rad) and its translation at the aim point (m).
  std::vector<double> angle_error_rad, residual_angle_rad, residual_translation_m;
  nlohmann::json to_json() const;  ///< the fields above, metres and radians
};
TurntableEvaluation evaluate_turntable_scan(const TurntableScanConfig& cfg, const TurntableWorld& world,
                                            const TurntableScanResult& result, int samples = 40000);

}  // namespace metrobot::pipelines
