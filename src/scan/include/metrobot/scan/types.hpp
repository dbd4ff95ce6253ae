#pragma once
// Shared data types of the scan module (depth camera, frames, clouds).
//
// Frames: T_a_b maps coordinates in frame b to frame a (docs/ARCHITECTURE.md). The
// camera frame is the optical frame: z along the viewing direction, x to the
// right of the image, y down. Units: metres, radians. Depth is the z
// coordinate of the surface point in the camera frame (not the ray length),
// as a RealSense reports it; 0 means "no return".
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"
#include "metrobot/core/mesh.hpp"

namespace metrobot::scan {

/// Pinhole intrinsics of a depth image (pixel centres at integer coordinates).
struct DepthIntrinsics {
  int width = 848, height = 480;
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< pixels
  double min_range_m = 0.1, max_range_m = 3.0;
};

/// One depth frame as captured at a waypoint, with what the robot reported.
struct DepthFrame {
  DepthIntrinsics intrinsics;
  std::vector<float> depth_m;             ///< row-major width x height, 0 = no return
  std::vector<double> q_rad;              ///< joint state when the frame was taken
  Iso3 T_base_flange = Iso3::Identity();  ///< flange pose from the (nominal or calibrated) kinematics
  int index = 0;                          ///< waypoint index
};

/// Points with optional normals (same length as points or empty), in one frame.
struct Cloud {
  std::vector<Vec3> points_m;
  std::vector<Vec3> normals;
};

/// Back-projects the valid pixels of a frame into the camera frame: pixel
/// (u, v) with depth z > 0 gives ((u - cx) z / fx, (v - cy) z / fy, z).
/// Points only (no normals); row-major pixel order.
Cloud back_project(const DepthFrame& frame);

/// Indexed triangle surface: the core type (core/mesh.hpp), metres, in the
/// frame the owner states.
using TriMesh = metrobot::TriMesh;

}  // namespace metrobot::scan
