#pragma once
// `metrobot scan evaluate`: quality of a reconstruction against a reference mesh.
#include <string>

#include "metrobot/pipelines/scan_evaluate.hpp"

namespace metrobot::jobs {

struct ScanEvaluateJob {
  std::string reconstruction;  ///< PLY: points (a cloud) or a mesh (its surface is sampled), robot base frame, m
  std::string reference;       ///< mesh file (.ply/.stl/.obj/...) or a generated object: bunny, box:SX,SY,SZ, ...
  std::string
      reference_pose;  ///< "x,y,z,qx,qy,qz,qw": T_base_object (m, Hamilton quaternion, scalar last); empty = identity
  double scale = 0;    ///< uniform scale of the reference about its origin (0: none)
  double size_m = 0;   ///< scale the reference so its largest extent is this (0: none); excludes `scale`
  std::string views;   ///< camera poses T_base_camera for the mask: CSV x,y,z,qx,qy,qz,qw or JSON 4x4 list
  std::string camera = "d435";  ///< camera preset giving the intrinsics and range limits of the mask
  int samples = 100000;         ///< reference surface samples (and reconstruction samples for a mesh)
  unsigned long seed = 1;
  bool align = true;  ///< also report the metrics after the best rigid alignment
  double align_max_distance_m = 0.005;
  std::string output;  ///< optional JSON report
};

/// Reads everything, validates (InputError, exit 2), computes the metrics and
/// writes the JSON report (to_json()) when `output` is set.
pipelines::ScanEvaluateSummary run_scan_evaluate(const ScanEvaluateJob& job);

}  // namespace metrobot::jobs
