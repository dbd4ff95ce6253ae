#pragma once
// Small pose files of a scan (robot base frame, metres; 4x4 matrices row-major):
//  - a hand-eye JSON: "T_flange_camera" (4x4), optionally its std
//    ("T_flange_camera_std", "std_T_flange_camera" or "std_X":
//    {rotation_rad: [3], translation_m: [3]}) and the camera-pose priors
//    `scan run` used ("prior_sigma_translation_m", "prior_sigma_rotation_rad");
//  - camera poses T_base_camera: CSV x,y,z,qx,qy,qz,qw (Hamilton, scalar
//    last) or a JSON list of 4x4 (or {"T_base_camera": [...]}).
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"

namespace metrobot::scan {

struct HandEyeInput {
  Iso3 T_flange_camera = Iso3::Identity();
  bool has_std = false;
  double std_rotation_rad = 0, std_translation_m = 0;  ///< RMS over the three axes
  bool has_priors = false;
  double prior_sigma_translation_m = 0, prior_sigma_rotation_rad = 0;
};
/// InputError naming the file and the key when malformed.
HandEyeInput read_hand_eye_json(const std::string& path);

/// InputError naming the file, line (CSV) and `field` (no pose at all).
std::vector<Iso3> read_camera_poses(const std::string& path, const std::string& field = "views");

}  // namespace metrobot::scan
