#pragma once
// Registration of depth frames into the robot base frame.
//
// Each frame's cloud starts where kinematics and hand-eye put it:
//   T_base_camera = T_base_flange * T_flange_camera.
// Then (Open3D, only in registration.cpp):
//  - preprocessing per frame in its camera frame: voxel downsampling,
//    statistical outlier removal, normals (PCA on a hybrid neighbourhood)
//    oriented towards the camera;
//  - point-to-plane ICP (Chen & Medioni 1992; Open3D's RegistrationICP) between
//    overlapping frames, coarse then fine;
//  - a multiway pose graph (Choi, Zhou & Koltun 2015; Open3D's
//    GlobalOptimization with Levenberg-Marquardt) whose node 0 is the robot
//    base frame (held fixed) and nodes 1..N the cameras. Every camera has a
//    prior edge to the base node carrying its kinematic pose with the
//    information of the kinematic + hand-eye uncertainty, so the result keeps
//    the absolute position (the prior-weighted mean) and not only the shape;
//    ICP edges (ring neighbours and loop closures between any pair that
//    overlaps) carry the relative poses with the ICP information matrix
//    divided by the squared inlier RMSE.
// Frames: T_a_b maps frame b to frame a; metres, radians.
#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "metrobot/core/geometry.hpp"
#include "metrobot/scan/types.hpp"

namespace metrobot::scan {

/// Thrown by the long steps (registration, fusion, object pose) when their
/// stop flag is set (SIGINT/SIGTERM): nothing is half-done, the caller pauses.
class StopRequested : public std::runtime_error {
 public:
  StopRequested() : std::runtime_error("stopped on request") {}
};
/// Throws StopRequested when `stop` is set.
inline void check_stop(const std::atomic<bool>* stop) {
  if (stop && stop->load()) throw StopRequested();
}

struct PreprocessOptions {
  double voxel_m = 0.0005;         ///< voxel downsampling size (0: none)
  int outlier_neighbours = 20;     ///< statistical outlier removal: neighbours (0: off)
  double outlier_std_ratio = 2.0;  ///< ... points beyond mean + ratio * std of the mean distance are removed
  double normal_radius_m = 0.002;  ///< normal estimation radius
  int normal_max_neighbours = 30;
  void validate() const;  ///< InputError naming registration.preprocess.<field>
};

/// Voxel downsampling, outlier removal and normals of a cloud given in a
/// camera frame (normals oriented towards the camera origin). Empty in, empty out.
Cloud preprocess_cloud(const Cloud& camera_cloud, const PreprocessOptions& options);

struct IcpOptions {
  double max_correspondence_m = 0.002;  ///< correspondence distance of the fine stage
  double coarse_factor = 3.0;  ///< coarse stage: distance * factor on a 2x coarser cloud (<= 1: no coarse stage)
  /// Tukey biweight scale of the point-to-plane residual (0: plain least
  /// squares). Partial views make ICP pair points across occlusion
  /// boundaries and sharp edges; their plane distances are large and the
  /// robust kernel removes their pull (a few depth-noise sigmas).
  double tukey_k_m = 0.0006;
  int max_iterations = 30;
  bool information = true;  ///< also compute the 6x6 information matrix (one more neighbour search)
  /// Stop when fitness and inlier RMSE change less than these between
  /// iterations (Open3D compares absolute changes, so relative_rmse_m is in metres).
  double relative_fitness = 1e-6, relative_rmse_m = 1e-9;
  void validate() const;  ///< InputError naming registration.icp.<field>
};

/// Outcome of one point-to-plane ICP: T_target_source maps source
/// coordinates onto the target cloud's frame.
struct IcpResult {
  Iso3 T_target_source = Iso3::Identity();
  double fitness = 0;  ///< inlier correspondences / source points
  double inlier_rmse_m = 0;
  int correspondences = 0;
  /// Open3D's 6x6 information (order: rotation x,y,z then translation), unscaled (sum of J^T J, m^-2 units)
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
};

/// Point-to-plane ICP of `source` onto `target` (target needs normals;
/// both in their own frames), from `T_target_source_init`. Numeric kernel:
/// returns fitness 0 when nothing corresponds; never throws.
IcpResult icp_point_to_plane(const Cloud& source, const Cloud& target, const Iso3& T_target_source_init,
                             const IcpOptions& options);

enum class RegistrationMethod {
  None,        ///< keep the kinematic poses
  Sequential,  ///< chain ICP from frame 0 (frame 0 keeps its kinematic pose): the reference setup's approach
  PoseGraph,   ///< multiway pose graph with kinematic priors (default)
};
const char* to_string(RegistrationMethod m);
/// "none" | "sequential" | "pose-graph"; InputError naming `field` otherwise.
RegistrationMethod registration_method_from_string(const std::string& s, const std::string& field);

struct RegistrationOptions {
  RegistrationMethod method = RegistrationMethod::PoseGraph;
  PreprocessOptions preprocess;
  IcpOptions icp;
  /// Prior of each camera pose (kinematics + hand-eye), 1-sigma per axis in the camera frame.
  double prior_sigma_translation_m = 0.002;
  double prior_sigma_rotation_rad = 0.0045;
  /// ICP edges: pairs whose viewing directions differ by at most this angle are tried.
  double max_view_angle_rad = 1.0;
  double min_fitness = 0.3;  ///< an ICP edge with lower fitness is dropped
  /// An ICP edge whose correction to the prior relative pose exceeds this many
  /// prior sigmas (either translation or rotation) is dropped as a false match.
  double max_correction_sigmas = 6.0;
  double icp_rmse_floor_m = 1e-4;           ///< floor of the RMSE that scales ICP information
  int max_iterations = 100;                 ///< pose graph LM iterations
  const std::atomic<bool>* stop = nullptr;  ///< checked between ICP edges (StopRequested); not an option
  void validate() const;                    ///< InputError naming registration.<field>
};

struct EdgeReport {
  int source = 0, target = 0;  ///< frame indices (0-based)
  bool loop_closure = false;   ///< not between ring neighbours
  bool used = false;           ///< kept in the pose graph / chain
  double fitness = 0, inlier_rmse_m = 0;
  double correction_translation_m = 0, correction_rotation_rad = 0;  ///< ICP vs prior relative pose
  std::string note;                                                  ///< why dropped
};

struct RegistrationResult {
  RegistrationMethod method = RegistrationMethod::PoseGraph;
  std::vector<Iso3> T_base_camera;        ///< corrected, per frame
  std::vector<Iso3> T_base_camera_prior;  ///< the kinematic input
  std::vector<Cloud> clouds;              ///< preprocessed clouds, camera frames (with normals)
  std::vector<EdgeReport> edges;
  int iterations = 0;
  double time_s = 0;
  bool reused = false;  ///< poses kept from before a pause (edges not recomputed)
  /// Per frame: change from the prior (translation m, rotation rad).
  std::vector<double> correction_translation_m, correction_rotation_rad;
  std::string brief_report() const;
};

/// Registers frames (clouds in their camera frames, priors T_base_camera).
/// UsageError (caller misuse) if the sizes differ, InputError if there are
/// no frames; frames with empty
/// clouds keep their prior.
RegistrationResult register_frames(const std::vector<Cloud>& camera_clouds,
                                   const std::vector<Iso3>& T_base_camera_prior, const RegistrationOptions& options);

/// Cloud mapped by T (points and normals).
Cloud transform_cloud(const Cloud& c, const Iso3& T);

}  // namespace metrobot::scan
