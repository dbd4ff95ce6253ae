#pragma once
// The whole reconstruction of a scan: depth frames (with the flange poses the
// robot reported) + the hand-eye transform -> registered camera poses, a
// TSDF mesh and a fused cloud in the robot base frame, and the object's pose.
//
//   1. back-project every frame (camera frame) and place it by
//      T_base_camera = T_base_flange * T_flange_camera;
//   2. register (registration.hpp: ICP + pose graph with kinematic priors);
//   3. fuse (fusion.hpp: TSDF mesh, fused cloud);
//   4. object pose (fusion.hpp): with a reference, ICP from the given start,
//      or without one global registration (FPFH + seeded RANSAC) then ICP;
//      principal axes without a reference. A failed fit is reported as such
//      (object.ok false), never replaced by the start.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/scan/fusion.hpp"
#include "metrobot/scan/registration.hpp"
#include "metrobot/scan/types.hpp"

namespace metrobot::scan {

struct ReconstructOptions {
  RegistrationOptions registration;
  FusionOptions fusion;
  int reference_samples = 20000;  ///< points sampled on the reference for its ICP
  double reference_icp_distance_m = 0.003;
  unsigned long seed = 1;  ///< reference sampling
  /// SIGINT/SIGTERM flag, checked between the steps' units of work (frames,
  /// ICP edges, RANSAC rounds): reconstruct() then throws StopRequested. Not an option.
  const std::atomic<bool>* stop = nullptr;
  /// Resume after a pause (not options): the corrected poses of a registration
  /// of these same frames with these same options, done before the pause. The
  /// registration step is then only its preprocessing (the result's `reused`).
  const std::vector<Iso3>* registered_T_base_camera = nullptr;
  /// Told the registration as soon as it is done (to keep it across a pause).
  std::function<void(const RegistrationResult&)> on_registered;
  void validate() const;  ///< InputError naming the field
  nlohmann::json to_json() const;
};

struct Reconstruction {
  RegistrationResult registration;
  FusionResult fusion;
  ObjectPose object;
  double time_s = 0;
  std::string brief_report() const;
};

/// InputError (field "frames"): no frames, or no frame with a valid pixel ("empty cloud").
/// `reference_object` (object frame) and `T_base_object_init` are optional;
/// a start without a reference is ignored.
Reconstruction reconstruct(const std::vector<DepthFrame>& frames, const Iso3& T_flange_camera,
                           const ReconstructOptions& options, const TriMesh* reference_object = nullptr,
                           const Iso3* T_base_object_init = nullptr);

/// Poses as CSV `x,y,z,qx,qy,qz,qw` (Hamilton, scalar last; 17 digits).
std::string poses_to_csv(const std::vector<Iso3>& poses);

}  // namespace metrobot::scan
