#pragma once
// Simulated active-stereo depth camera (RealSense-like), rendered by our own
// ray casting (raycast.hpp).
//
// Model, per pixel (u, v) of the optical frame (z forward, x right, y down;
// pixel centres at integer coordinates):
//  1. ray through the pixel centre, closest hit over every scene triangle
//     (occlusion is therefore exact); depth z = z coordinate of the hit.
//  2. range: z outside [min_range_m, max_range_m] gives no return (0).
//  3. grazing incidence: with theta the angle between the ray and the surface
//     normal, the return is dropped with probability
//     ((theta - grazing_start) / (90 deg - grazing_start))^grazing_exponent
//     for theta > grazing_start (no dropout below it, certain at 90 deg).
//  4. flying pixels: a pixel whose clean depth differs from one of its four
//     neighbours by more than edge_jump_m (both with a return) lies on a depth
//     discontinuity; with probability flying_pixel_probability its depth is
//     replaced by a mix z + w (z_neighbour - z), w ~ U(0, 1), of the two sides
//     (what stereo matching produces across an occluding edge).
//  5. stereo noise: z += N(0, sigma_Z^2), sigma_Z = z^2 s / (f_px B) with s the
//     subpixel disparity accuracy (px), f_px = fx and B the baseline (Intel,
//     "Tuning depth cameras for best performance", 2019; Keselman et al. 2017).
//  6. random dropout of any remaining return with probability random_dropout.
// Everything random comes from the Rng passed in (steps 3-6, in row-major
// pixel order), so a seed reproduces a frame exactly, whatever the threads.
#include <string>
#include <vector>

#include "metrobot/scan/raycast.hpp"
#include "metrobot/scan/types.hpp"

namespace metrobot::scan {

struct DepthCameraModel {
  std::string name = "d435";
  DepthIntrinsics intrinsics;  ///< resolution, pinhole, range limits
  double baseline_m = 0.050;
  double subpixel_px = 0.08;  ///< s: RMS disparity error, px
  double grazing_start_rad = 75.0 * M_PI / 180.0;
  double grazing_exponent = 1.0;
  double edge_jump_m = 0.005;  ///< depth step that marks a discontinuity
  double flying_pixel_probability = 0.5;
  double random_dropout = 0.0;
  bool noise = true;  ///< false: steps 3-6 off (ideal depth)

  /// Intel RealSense D435 at 848x480: HFOV 87 deg (fx = 424 / tan(43.5 deg)
  /// = 446.8 px), B = 50 mm, s = 0.08 px, range 0.11-3.0 m. Intel gives Min-Z
  /// ~0.195 m at 848x480 with the default disparity shift; 0.11 m assumes the
  /// disparity shift used for close work (objects at 0.15-0.25 m).
  static DepthCameraModel d435();
  /// Intel RealSense D405 at 1280x720: HFOV 87 deg (fx = 674.4 px),
  /// B = 18 mm, s = 0.08 px, range 0.07-0.50 m (Intel's ideal range).
  static DepthCameraModel d405();
  /// "d435" or "d405"; InputError naming `field` otherwise.
  static DepthCameraModel preset(const std::string& name, const std::string& field = "camera");

  /// Stereo depth noise sigma_Z(z) = z^2 s / (fx B), metres.
  double sigma_z(double z_m) const;
  /// InputError naming the bad field.
  void validate() const;
};

/// Pinhole intrinsics from resolution and horizontal field of view (square
/// pixels, principal point at the image centre ((w-1)/2, (h-1)/2)).
DepthIntrinsics intrinsics_from_hfov(int width, int height, double hfov_rad, double min_range_m, double max_range_m);

/// Renders one frame of the scene (triangles in the base frame) seen from
/// T_base_camera (optical frame). The frame's T_base_flange, q_rad and index
/// are left for the caller. Ray casting runs on `threads` threads over rows.
DepthFrame render(const DepthCameraModel& model, const MeshBvh& scene_base, const Iso3& T_base_camera, Rng& rng,
                  int threads = 2);

/// Unit ray direction through pixel (u, v) in the optical frame.
Vec3 pixel_ray(const DepthIntrinsics& K, double u, double v);

}  // namespace metrobot::scan
