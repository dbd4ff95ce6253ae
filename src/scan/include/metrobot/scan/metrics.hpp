#pragma once
// Quality of a reconstruction (points in the robot base frame) against a
// reference mesh (also in the base frame).
//
// Definitions (Knapitsch et al. 2017, "Tanks and Temples"; Jensen et al. 2014, DTU):
//  - accuracy: for each reconstruction point, the exact distance to the
//    reference surface (point-triangle distance through a BVH).
//  - completeness: for each reference surface sample (uniform by area, seeded),
//    the distance to the nearest reconstruction point (kd-tree); with an
//    observability mask, only the samples some view could see count.
//  - Chamfer distance = (mean accuracy + mean completeness) / 2.
//  - precision(tau) = fraction of reconstruction points with accuracy < tau;
//    recall(tau) = fraction of (observable) reference samples with
//    completeness < tau; F(tau) = 2 P R / (P + R) (0 when both are 0).
//  - Hausdorff 95 = max(95th percentile of accuracy, 95th of completeness).
// Reported twice: absolute (as given, robot frame) and after the best rigid
// alignment of the reconstruction onto the reference (point-to-plane ICP from
// the given pose, shape only); the alignment transform is returned.
//
// Observability: a reference sample p with outward normal n is visible from a
// camera at T_base_camera when it projects inside the image, its depth lies
// within the range limits, the surface faces the camera with incidence below
// max_incidence_rad, and the ray from the camera meets no other surface
// before p (ray cast against the reference mesh and any extra occluders).
#include <cstdint>
#include <string>
#include <vector>

#include "metrobot/scan/raycast.hpp"
#include "metrobot/scan/types.hpp"

namespace metrobot::scan {

struct DistanceStats {
  size_t count = 0;
  double mean_m = 0, median_m = 0, p95_m = 0, max_m = 0, rms_m = 0;
};
DistanceStats distance_stats(std::vector<double> d);

struct FScore {
  double threshold_m = 0;
  double precision = 0, recall = 0, fscore = 0;
};

struct QualityMetrics {
  DistanceStats accuracy;      ///< reconstruction -> reference
  DistanceStats completeness;  ///< (observable) reference samples -> reconstruction
  double chamfer_m = 0;
  double hausdorff95_m = 0;
  std::vector<FScore> fscores;
};

struct MetricsOptions {
  std::vector<double> thresholds_m = {0.5e-3, 1e-3, 2e-3};  ///< F-score thresholds
  int reference_samples = 100000;                           ///< uniform samples of the reference surface
  std::uint64_t seed = 1;                                   ///< sampling seed (echoed in outputs)
  bool align = true;                                        ///< also compute the aligned (shape-only) metrics
  double align_max_distance_m = 0.005;                      ///< ICP correspondence rejection
  int align_iterations = 60;
  int align_max_points = 50000;                    ///< ICP uses an even subset of at most this many points
  double max_incidence_rad = 85.0 * M_PI / 180.0;  ///< observability: grazing limit
  double visibility_tolerance_m = 2e-4;            ///< observability: hit within this of the sample counts as visible
  void validate() const;                           ///< InputError naming the field
};

/// Camera poses and intrinsics that define the observability mask.
struct ViewSet {
  DepthIntrinsics intrinsics;
  std::vector<Iso3> T_base_camera;
};

struct SurfaceSamples {
  std::vector<Vec3> points_m;
  std::vector<Vec3> normals;  ///< unit, from each sample's triangle
  std::vector<int> triangle;
};
/// `n` points uniformly distributed by area over the mesh (seeded).
SurfaceSamples sample_surface(const TriMesh& mesh, int n, Rng& rng);

/// Which samples at least one view sees (see the header comment). `scene`
/// holds every surface that can occlude (normally the reference itself).
std::vector<bool> observability_mask(const SurfaceSamples& samples, const MeshBvh& scene, const ViewSet& views,
                                     const MetricsOptions& opt = {});

struct EvaluationResult {
  QualityMetrics absolute;
  QualityMetrics aligned;  ///< valid when `has_aligned`
  bool has_aligned = false;
  Iso3 T_reference_reconstruction = Iso3::Identity();  ///< alignment applied to the reconstruction
  double alignment_rmse_m = 0;                         ///< point-to-plane RMS over inlier correspondences at the end
  int alignment_iterations = 0;
  size_t reconstruction_points = 0;
  size_t reference_samples = 0;
  size_t observed_samples = 0;  ///< samples in the mask (all when no views)
  bool masked = false;
  double reference_area_m2 = 0;
  double observed_area_m2 = 0;  ///< reference area times the observed fraction
  std::string brief_report() const;
};

/// Evaluates `points_base` against `reference_base`. With `views` (non-null,
/// non-empty) completeness and recall use only observable samples. Throws
/// InputError for an empty or non-finite cloud or a zero-area reference.
EvaluationResult evaluate_reconstruction(const std::vector<Vec3>& points_base, const TriMesh& reference_base,
                                         const MetricsOptions& opt = {}, const ViewSet* views = nullptr);

/// Metrics for fixed point sets (no alignment): accuracy distances of the
/// reconstruction and completeness distances of the samples given.
QualityMetrics quality_from_distances(const std::vector<double>& accuracy_m, const std::vector<double>& completeness_m,
                                      const std::vector<double>& thresholds_m);

/// Rigid point-to-plane ICP of `points` onto the mesh (exact closest points,
/// triangle normals), starting from the identity. Returns T_reference_points.
Iso3 align_to_mesh(const std::vector<Vec3>& points, const MeshBvh& reference, double max_distance_m, int iterations,
                   double* rmse_m = nullptr, int* iterations_done = nullptr);

}  // namespace metrobot::scan
