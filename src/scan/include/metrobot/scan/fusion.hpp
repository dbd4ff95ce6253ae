#pragma once
// Fusion of registered depth frames into a surface in the robot base frame,
// and the object's pose relative to the robot.
//
//  - TSDF (Curless & Levoy 1996) in Open3D's ScalableTSDFVolume (Zhou &
//    Koltun 2013), depth-only integration of every frame at its corrected
//    T_base_camera, then marching cubes to a triangle mesh. Before
//    integration, pixels at depth discontinuities (flying pixels) are
//    dropped; after extraction, small disconnected mesh pieces are removed.
//  - The fused point cloud: the frames' clouds mapped to the base frame,
//    voxel-downsampled and cleaned by statistical outlier removal.
//  - The object pose: with a reference model, point-to-plane ICP of the
//    model onto the reconstruction from its nominal pose; without, the
//    centroid and principal axes of the reconstruction.
// Frames: everything returned is in the robot base frame (m).
#include <string>
#include <vector>

#include <Eigen/Core>

#include <atomic>

#include "metrobot/core/geometry.hpp"
#include "metrobot/scan/types.hpp"

namespace metrobot::scan {

struct FusionOptions {
  double voxel_m = 0.0005;         ///< TSDF voxel edge
  double truncation_m = 0.002;     ///< TSDF truncation distance (a few voxels, > the depth noise)
  int volume_unit_resolution = 8;  ///< voxels per block edge (Open3D ScalableTSDFVolume)
  int depth_sampling_stride = 4;   ///< stride used to find touched blocks
  /// A pixel whose depth differs from a 4-neighbour by more than
  /// edge_threshold_m + edge_relative * depth is dropped (0 and 0: off).
  double edge_threshold_m = 0.002, edge_relative = 0.01;
  /// Mesh pieces with fewer triangles than this fraction of the largest piece are removed (0: keep all).
  double min_component_fraction = 0.05;
  double cloud_voxel_m = 0.0005;  ///< fused cloud downsampling (0: none)
  int cloud_outlier_neighbours = 20;
  double cloud_outlier_std_ratio = 2.0;
  const std::atomic<bool>* stop = nullptr;  ///< checked between frames (StopRequested); not an option
  void validate() const;                    ///< InputError naming fusion.<field>
};

struct FusionResult {
  TriMesh mesh;                    ///< base frame
  std::vector<Vec3> mesh_normals;  ///< unit vertex normals (outward: towards the cameras)
  Cloud cloud;                     ///< base frame, with normals
  int frames_integrated = 0;
  long pixels_integrated = 0, pixels_dropped_at_edges = 0;
  double time_s = 0;
};

/// Depth image with pixels at depth discontinuities set to 0 (see FusionOptions).
DepthFrame drop_depth_edges(const DepthFrame& frame, const FusionOptions& options, long* dropped = nullptr);

/// TSDF fusion of `frames` at `T_base_camera` (one per frame) into a mesh.
/// InputError if the sizes differ or no frame has a valid pixel.
/// Fills result.mesh, mesh_normals and the statistics.
TriMesh fuse_tsdf(const std::vector<DepthFrame>& frames, const std::vector<Iso3>& T_base_camera,
                  const FusionOptions& options, FusionResult* stats = nullptr);

/// Clouds (camera frames) mapped by T_base_camera, merged, downsampled and cleaned.
Cloud fuse_clouds(const std::vector<Cloud>& camera_clouds, const std::vector<Iso3>& T_base_camera,
                  const FusionOptions& options);

/// Both of the above.
FusionResult fuse(const std::vector<DepthFrame>& frames, const std::vector<Cloud>& camera_clouds,
                  const std::vector<Iso3>& T_base_camera, const FusionOptions& options);

/// Pose of the object in the robot base frame.
struct ObjectPose {
  Iso3 T_base_object = Iso3::Identity();
  /// "reference-icp" (ICP from a given start), "global+icp" (FPFH features,
  /// seeded RANSAC, then ICP: no start needed) or "principal-axes".
  std::string method;
  /// False when the registration could not run or does not fit (fitness or
  /// RMSE below the thresholds): T_base_object is then not an estimate.
  bool ok = true;
  std::string failure;                    ///< why, when !ok
  double fitness = 0, inlier_rmse_m = 0;  ///< reference-icp only
  Vec3 centroid_m = Vec3::Zero();         ///< of the reconstruction
  Vec3 extent_m = Vec3::Zero();           ///< principal-axes only: spread (2 sigma) along the axes, descending
};

/// Registers the reference model (points with normals, object frame) onto the
/// reconstructed cloud (base frame) by point-to-plane ICP from
/// T_base_object_init, with correspondences up to max_correspondence_m.
ObjectPose object_pose_from_reference(const Cloud& reference_object, const Cloud& reconstruction_base,
                                      const Iso3& T_base_object_init, double max_correspondence_m);
/// The reference's pose without a start, as a user without the truth gets it:
/// FPFH features (Rusu 2009; Open3D) of both clouds downsampled at voxel_m,
/// mutual nearest-feature correspondences, RANSAC over them (3-point rigid
/// fits, edge-length check; draws from Rng(seed): deterministic, single
/// thread), then the reference ICP above from the best hypothesis. `ok` is
/// false (with the reason) when there are too few correspondences or the ICP
/// fitness / RMSE fail min_fitness / max_correspondence_m / 2.
struct GlobalPoseOptions {
  double voxel_m = 0.004;
  int ransac_iterations = 20000;
  double min_fitness = 0.3;  ///< ICP inliers / reference points (partial views see a part)
  double max_correspondence_m = 0.003;
  unsigned long seed = 1;
  const std::atomic<bool>* stop = nullptr;  ///< checked every 1000 RANSAC rounds (StopRequested)
};
ObjectPose object_pose_global(const Cloud& reference_object, const Cloud& reconstruction_base,
                              const GlobalPoseOptions& options);

/// Centroid and principal axes (descending spread, right-handed) of the reconstruction.
ObjectPose object_pose_principal_axes(const Cloud& reconstruction_base);

/// Binary little-endian PLY: vertices x, y, z as double (sub-micrometre
/// positions survive), normals (nx, ny, nz) when given, faces as uchar + int.
std::string mesh_to_ply(const TriMesh& mesh, const std::vector<Vec3>& normals = {});
std::string cloud_to_ply(const Cloud& cloud);

/// Points sampled uniformly on the surface (area-weighted), with the face normals; seeded.
Cloud sample_surface_points(const TriMesh& mesh, int count, Rng& rng);

}  // namespace metrobot::scan
