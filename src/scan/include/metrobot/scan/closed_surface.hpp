#pragma once
// A closed (watertight) surface of an object standing on a support plane (a
// turntable or a stand), from registered depth frames: what a boundary
// element model and a collision check need, where the TSDF mesh of
// fusion.hpp is open (the part standing on the support is never seen, and
// grazing or occluded patches leave holes).
//
// Method (a TSDF on a uniform grid, then a flood fill that decides what the
// cameras did not see):
//  1. Depth-only TSDF integration (Curless & Levoy 1996; Open3D's
//     UniformTSDFVolume) of every frame in a grid aligned with the support:
//     a box of 2 radius x 2 radius x height above the support plane, about
//     the region's centre.
//  2. Walls: voxels seen behind a surface (tsdf < 0), above a thin layer
//     over the support (`support_layer_m`, where the support itself is
//     seen), dilated by `seal_m` so that holes narrower than about twice it
//     are sealed.
//  3. Outside: a 6-connected flood from the box's sides and top through
//     everything that is not a wall. What the flood cannot reach is inside,
//     seen or not.
//  4. The layer over the support takes the inside of the slice just above it
//     (the lowest seen cross-section extruded down to the plane), and the
//     plane closes the surface: below it everything is outside.
//  5. Marching cubes over the whole grid (observed voxels keep their TSDF,
//     unobserved ones get +-1 by the labels), the largest connected piece
//     kept, triangles oriented outwards.
// Concavities no camera looked into stay filled (the envelope that was
// seen); the bottom face is the support plane under the object's lowest
// seen outline.
//
// Frames: frames and T_base_camera as in fusion.hpp; the support plane and
// the region in the robot base frame; the result in the base frame (m).
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"
#include "metrobot/core/mesh.hpp"
#include "metrobot/scan/types.hpp"

namespace metrobot::scan {

struct ClosedSurfaceOptions {
  Vec3 support_point_m = Vec3::Zero();  ///< a point of the support plane (turntable top)
  Vec3 support_normal = Vec3::UnitZ();  ///< unit, pointing from the support towards the object
  /// Region the object stands in: a point of the support plane under the
  /// object (its projection onto the plane is used) and a half-width and a
  /// height above the plane. The object must stay inside it.
  Vec3 region_center_m = Vec3::Zero();
  double region_radius_m = 0.2;
  double region_height_m = 0.4;
  double voxel_m = 0.0025;         ///< grid spacing
  double truncation_m = 0.0075;    ///< TSDF truncation (a few voxels, > the depth noise)
  double seal_m = 0.0025;          ///< wall dilation: holes narrower than ~2 seal_m are closed
  double support_layer_m = 0.005;  ///< layer over the plane where the support's own returns are ignored
  /// Pixels at depth discontinuities are dropped before integration (as
  /// FusionOptions: threshold + relative * depth; 0 and 0: off).
  double edge_threshold_m = 0.002, edge_relative = 0.01;
  long max_voxels = 40'000'000;  ///< refuses a grid larger than this (memory: ~50 bytes per voxel)
  void validate() const;         ///< InputError naming the field
};

struct ClosedSurfaceResult {
  TriMesh mesh;  ///< closed, oriented outwards, base frame
  int frames_integrated = 0;
  int grid_resolution = 0;            ///< voxels per edge of the cubic grid
  long voxels_inside = 0;             ///< voxels labelled inside (above the layer)
  long voxels_inside_unobserved = 0;  ///< of which no camera saw (filled by the flood)
  int pieces_removed = 0;             ///< disconnected pieces dropped (only the largest is kept)
  double volume_m3 = 0, area_m2 = 0;
  double time_s = 0;
};

/// The closed surface of the object seen in `frames` (one T_base_camera per
/// frame). UsageError when the sizes differ; InputError (naming `source`)
/// when no frame has a valid pixel, nothing is inside, or the object
/// touches the region's sides or top (the region is too small).
ClosedSurfaceResult closed_surface(const std::vector<DepthFrame>& frames, const std::vector<Iso3>& T_base_camera,
                                   const ClosedSurfaceOptions& options, const std::string& source = "frames");

}  // namespace metrobot::scan
