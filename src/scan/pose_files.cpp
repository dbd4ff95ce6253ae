#include "metrobot/scan/pose_files.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/config_json.hpp"
#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/rotation.hpp"
#include "metrobot/core/strings.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::scan {

HandEyeInput read_hand_eye_json(const std::string& path) {
  json j;
  try {
    j = json::parse(read_text_file(path));
  } catch (const json::exception& e) {
    throw InputError(path, 0, "", std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("T_flange_camera"))
    throw InputError(path, 0, "T_flange_camera", "missing (expected a 4x4 row-major matrix)");
  HandEyeInput h;
  h.T_flange_camera = config::transform_from_json(j["T_flange_camera"], path, "T_flange_camera");
  for (const char* key : {"T_flange_camera_std", "std_T_flange_camera", "std_X"}) {
    if (!j.contains(key) || !j[key].is_object()) continue;
    try {
      const auto r = j[key].at("rotation_rad").get<std::vector<double>>();
      const auto t = j[key].at("translation_m").get<std::vector<double>>();
      if (r.size() == 3 && t.size() == 3) {
        h.has_std = true;
        h.std_rotation_rad = std::sqrt((r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) / 3);
        h.std_translation_m = std::sqrt((t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) / 3);
      }
    } catch (const json::exception&) {
      throw InputError(path, 0, key, "expected {rotation_rad: [3], translation_m: [3]}");
    }
    break;
  }
  if (j.contains("prior_sigma_translation_m") || j.contains("prior_sigma_rotation_rad")) {
    try {
      h.prior_sigma_translation_m = j.at("prior_sigma_translation_m").get<double>();
      h.prior_sigma_rotation_rad = j.at("prior_sigma_rotation_rad").get<double>();
    } catch (const json::exception&) {
      throw InputError(path, 0, "prior_sigma_translation_m",
                       "expected both prior_sigma_translation_m and "
                       "prior_sigma_rotation_rad as numbers (m, rad)");
    }
    if (!(h.prior_sigma_translation_m > 0 && h.prior_sigma_rotation_rad > 0 &&
          std::isfinite(h.prior_sigma_translation_m) && std::isfinite(h.prior_sigma_rotation_rad)))
      throw InputError(path, 0, "prior_sigma_translation_m", "prior sigmas must be finite and > 0");
    h.has_priors = true;
  }
  return h;
}

namespace {

Iso3 pose_from(const double* v, const std::string& file, int line, const std::string& field) {
  for (int k = 0; k < 7; ++k)
    if (!std::isfinite(v[k])) throw InputError(file, line, field, "missing or not finite");
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-3)
    throw InputError(file, line, field, "quaternion is not unit (Hamilton, scalar last)",
                     fmt::format("norm {}", q.norm()));
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(v[0], v[1], v[2]);
  T.linear() = q.normalized().toRotationMatrix();
  return T;
}

Iso3 matrix_pose(const json& m, const std::string& path, const std::string& f) {
  if (!m.is_array() || m.size() != 4) throw InputError(path, 0, f, "expected 4 rows of 4 numbers");
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    if (!m[r].is_array() || m[r].size() != 4) throw InputError(path, 0, f, "expected 4 rows of 4 numbers");
    for (int c = 0; c < 4; ++c) {
      if (!m[r][c].is_number()) throw InputError(path, 0, f, "expected numbers", m[r][c].dump());
      M(r, c) = m[r][c].get<double>();
    }
  }
  const Mat3 R = M.topLeftCorner<3, 3>();
  if (!M.allFinite() || !is_rotation(R) || (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
    throw InputError(path, 0, f, "not a rigid transform (orthonormal rotation, last row 0 0 0 1)");
  Iso3 T = Iso3::Identity();
  T.matrix() = M;
  return T;
}

}  // namespace

std::vector<Iso3> read_camera_poses(const std::string& path, const std::string& field) {
  const std::string ext = lower(fs::path(path).extension().string());
  std::vector<Iso3> out;
  if (ext == ".json") {
    const std::string text = read_text_file(path);
    json j;
    try {
      j = json::parse(text);
    } catch (const json::parse_error& e) {
      const size_t b = std::min<size_t>(e.byte, text.size());
      throw InputError(path, 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(b), '\n')),
                       "", std::string("not valid JSON: ") + e.what());
    }
    const json* list = &j;
    if (j.is_object()) {
      if (!j.contains("T_base_camera"))
        throw InputError(path, 0, "T_base_camera", "missing (a list of 4x4 row-major matrices)");
      list = &j["T_base_camera"];
    }
    if (!list->is_array()) throw InputError(path, 0, "T_base_camera", "expected a list of 4x4 row-major matrices");
    for (size_t i = 0; i < list->size(); ++i)
      out.push_back(matrix_pose((*list)[i], path, fmt::format("T_base_camera[{}]", i)));
  } else {
    const CsvTable t = read_csv(path);
    std::vector<int> c;
    for (const char* n : {"x", "y", "z", "qx", "qy", "qz", "qw"}) c.push_back(t.require_column(n));
    for (size_t r = 0; r < t.rows.size(); ++r) {
      double v[7];
      for (int k = 0; k < 7; ++k) v[k] = t.rows[r][c[k]];
      out.push_back(pose_from(v, path, t.line_of_row[r], "x,y,z,qx,qy,qz,qw"));
    }
  }
  if (out.empty()) throw InputError(path, 0, field, "no camera poses");
  return out;
}

}  // namespace metrobot::scan
