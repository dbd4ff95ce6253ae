#pragma once
// Directory of depth frames (format in docs/SCAN_FILES.md):
//   DIR/frame_NNNNNN.json       index, intrinsics, q_rad, T_base_flange (4x4 row-major)
//   DIR/frame_NNNNNN.depth.f32  depth image, float32 little-endian, row-major, metres, 0 = no return
// NNNNNN is the frame index (zero-padded to 6 digits). Both files are written
// atomically, the depth first, so a frame is complete once its JSON exists.
#include <string>
#include <vector>

#include "metrobot/scan/types.hpp"

namespace metrobot::scan {

/// Writes one frame into `dir` (created if missing). Throws InputError when
/// the frame is inconsistent (image size, non-finite or negative depth,
/// non-rigid T_base_flange, negative index), std::runtime_error on I/O failure.
void write_frame(const std::string& dir, const DepthFrame& frame);

/// Reads one frame from its JSON file (the depth file is found beside it).
/// Every field is validated; InputError names the file and the field.
DepthFrame read_frame(const std::string& path);

/// Reads every frame_*.json of a directory, sorted by index. InputError (field
/// "frames") if the directory is missing, holds no frame, or two frames share
/// an index.
std::vector<DepthFrame> read_frames(const std::string& dir);

/// File names of frame `index` (without the directory).
std::string frame_json_name(int index);
std::string frame_depth_name(int index);

}  // namespace metrobot::scan
