#include "metrobot/scan/frame_io.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/rotation.hpp"

namespace fs = std::filesystem;

namespace metrobot::scan {

static_assert(std::endian::native == std::endian::little, "frame files are little-endian; add byte swapping");

namespace {

constexpr const char* kFormat = "metrobot depth frame 1";

void check_rigid(const Iso3& T, const std::string& file, const std::string& field) {
  const Eigen::Matrix4d M = T.matrix();
  if (!M.allFinite()) throw InputError(file, 0, field, "not finite");
  const Mat3 R = T.linear();
  const double orth = orthonormality_error(R);
  if (!is_rotation(R))
    throw InputError(
        file, 0, field,
        fmt::format("rotation part is not a rotation (|R^T R - I| = {:.3g}, det = {:.6f})", orth, R.determinant()));
  if (M.row(3).cwiseAbs().maxCoeff() > 1e-12 && (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
    throw InputError(file, 0, field, "last row must be 0 0 0 1");
}

void check_frame(const DepthFrame& f, const std::string& file) {
  const auto& K = f.intrinsics;
  auto bad = [&](const std::string& field, const std::string& m, double v) {
    throw InputError(file, 0, field, m, fmt::format("{}", v));
  };
  if (f.index < 0) bad("index", "must be >= 0", f.index);
  if (K.width < 1 || K.width > 20000) bad("intrinsics.width", "must be 1..20000 px", K.width);
  if (K.height < 1 || K.height > 20000) bad("intrinsics.height", "must be 1..20000 px", K.height);
  if (!(K.fx > 0 && std::isfinite(K.fx))) bad("intrinsics.fx", "must be positive and finite", K.fx);
  if (!(K.fy > 0 && std::isfinite(K.fy))) bad("intrinsics.fy", "must be positive and finite", K.fy);
  if (!std::isfinite(K.cx)) bad("intrinsics.cx", "must be finite", K.cx);
  if (!std::isfinite(K.cy)) bad("intrinsics.cy", "must be finite", K.cy);
  if (!(K.min_range_m >= 0 && std::isfinite(K.min_range_m)))
    bad("intrinsics.min_range_m", "must be >= 0", K.min_range_m);
  if (!(K.max_range_m > K.min_range_m && std::isfinite(K.max_range_m)))
    bad("intrinsics.max_range_m", "must be finite and above min_range_m", K.max_range_m);
  for (size_t i = 0; i < f.q_rad.size(); ++i)
    if (!std::isfinite(f.q_rad[i])) bad(fmt::format("q_rad[{}]", i), "not finite", f.q_rad[i]);
  check_rigid(f.T_base_flange, file, "T_base_flange");
  const size_t n = static_cast<size_t>(K.width) * K.height;
  if (f.depth_m.size() != n)
    throw InputError(file, 0, "depth",
                     fmt::format("{} depth values for a {}x{} image", f.depth_m.size(), K.width, K.height));
  for (size_t i = 0; i < n; ++i)
    if (!(f.depth_m[i] >= 0) || !std::isfinite(f.depth_m[i]))
      throw InputError(
          file, 0, "depth",
          fmt::format("pixel ({}, {}): depth must be finite and >= 0 (0 = no return)", i % K.width, i / K.width),
          fmt::format("{}", f.depth_m[i]));
}

int line_of_byte(const std::string& text, size_t byte) {
  byte = std::min(byte, text.size());
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(byte), '\n'));
}

const nlohmann::json& member(const nlohmann::json& j, const std::string& key, const std::string& file,
                             const std::string& prefix = "") {
  if (!j.is_object() || !j.contains(key)) throw InputError(file, 0, prefix + key, "missing");
  return j[key];
}

double number(const nlohmann::json& j, const std::string& key, const std::string& file,
              const std::string& prefix = "") {
  const auto& v = member(j, key, file, prefix);
  if (!v.is_number()) throw InputError(file, 0, prefix + key, "expected a number", v.dump());
  return v.get<double>();
}

int integer(const nlohmann::json& j, const std::string& key, const std::string& file, const std::string& prefix = "") {
  const auto& v = member(j, key, file, prefix);
  if (!v.is_number_integer()) throw InputError(file, 0, prefix + key, "expected an integer", v.dump());
  const long long x = v.get<long long>();
  if (x < -1000000000LL || x > 1000000000LL) throw InputError(file, 0, prefix + key, "integer out of range", v.dump());
  return static_cast<int>(x);
}

}  // namespace

std::string frame_json_name(int index) { return fmt::format("frame_{:06d}.json", index); }
std::string frame_depth_name(int index) { return fmt::format("frame_{:06d}.depth.f32", index); }

void write_frame(const std::string& dir, const DepthFrame& f) {
  check_frame(f, "frame " + std::to_string(f.index));
  ensure_directory(dir, "frames directory");
  const auto& K = f.intrinsics;
  std::string bytes(f.depth_m.size() * sizeof(float), '\0');
  std::memcpy(bytes.data(), f.depth_m.data(), bytes.size());
  nlohmann::json j;
  j["format"] = kFormat;
  j["index"] = f.index;
  j["intrinsics"] = {{"width", K.width},
                     {"height", K.height},
                     {"fx", K.fx},
                     {"fy", K.fy},
                     {"cx", K.cx},
                     {"cy", K.cy},
                     {"min_range_m", K.min_range_m},
                     {"max_range_m", K.max_range_m}};
  j["q_rad"] = f.q_rad;
  j["T_base_flange"] = to_rows(f.T_base_flange);
  j["depth_file"] = frame_depth_name(f.index);
  j["depth_encoding"] = "float32 little-endian, row-major (width x height), metres, 0 = no return";
  j["depth_bytes"] = bytes.size();
  write_file_atomic((fs::path(dir) / frame_depth_name(f.index)).string(), bytes);
  write_file_atomic((fs::path(dir) / frame_json_name(f.index)).string(), j.dump(2) + "\n");
}

DepthFrame read_frame(const std::string& path) {
  const std::string text = read_text_file(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, line_of_byte(text, e.byte), "", std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(path, 1, "", "expected a JSON object (a depth frame)");
  const auto& fmtv = member(j, "format", path);
  if (!fmtv.is_string() || fmtv.get<std::string>() != kFormat)
    throw InputError(path, 0, "format", std::string("expected \"") + kFormat + "\"", fmtv.dump());
  DepthFrame f;
  f.index = integer(j, "index", path);
  const auto& ki = member(j, "intrinsics", path);
  if (!ki.is_object()) throw InputError(path, 0, "intrinsics", "expected an object");
  auto& K = f.intrinsics;
  K.width = integer(ki, "width", path, "intrinsics.");
  K.height = integer(ki, "height", path, "intrinsics.");
  K.fx = number(ki, "fx", path, "intrinsics.");
  K.fy = number(ki, "fy", path, "intrinsics.");
  K.cx = number(ki, "cx", path, "intrinsics.");
  K.cy = number(ki, "cy", path, "intrinsics.");
  K.min_range_m = number(ki, "min_range_m", path, "intrinsics.");
  K.max_range_m = number(ki, "max_range_m", path, "intrinsics.");
  const auto& q = member(j, "q_rad", path);
  if (!q.is_array()) throw InputError(path, 0, "q_rad", "expected a list of numbers", q.dump());
  for (size_t i = 0; i < q.size(); ++i) {
    if (!q[i].is_number()) throw InputError(path, 0, fmt::format("q_rad[{}]", i), "expected a number", q[i].dump());
    f.q_rad.push_back(q[i].get<double>());
  }
  const auto& T = member(j, "T_base_flange", path);
  if (!T.is_array() || T.size() != 4)
    throw InputError(path, 0, "T_base_flange", "expected 4 rows of 4 numbers (row-major)");
  std::vector<std::vector<double>> rows(4);
  for (int r = 0; r < 4; ++r) {
    if (!T[r].is_array() || T[r].size() != 4)
      throw InputError(path, 0, fmt::format("T_base_flange[{}]", r), "expected a row of 4 numbers", T[r].dump());
    for (int c = 0; c < 4; ++c) {
      if (!T[r][c].is_number())
        throw InputError(path, 0, fmt::format("T_base_flange[{}][{}]", r, c), "expected a number", T[r][c].dump());
      rows[r].push_back(T[r][c].get<double>());
    }
  }
  {
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = rows[r][c];
    if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
      throw InputError(path, 0, "T_base_flange[3]", "last row must be 0 0 0 1");
    f.T_base_flange.matrix() = M;
  }
  const auto& df = member(j, "depth_file", path);
  if (!df.is_string() || df.get<std::string>().empty() || df.get<std::string>().find('/') != std::string::npos)
    throw InputError(path, 0, "depth_file", "expected a file name (in the same directory)", df.dump());
  // Validate the header before reading the image, so the size check is meaningful.
  {
    DepthFrame hdr = f;
    if (K.width >= 1 && K.height >= 1 && K.width <= 20000 && K.height <= 20000)
      hdr.depth_m.assign(static_cast<size_t>(K.width) * K.height, 0.0f);
    check_frame(hdr, path);  // a bad width / height is reported before the size check
  }
  const std::string dpath = (fs::path(path).parent_path() / df.get<std::string>()).string();
  std::ifstream in(dpath, std::ios::binary);
  if (!in) throw InputError(dpath, 0, "depth_file", "cannot open the depth image named in " + path);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t n = static_cast<size_t>(K.width) * K.height;
  if (bytes.size() != n * sizeof(float))
    throw InputError(
        dpath, 0, "depth_file",
        fmt::format("{} bytes, expected {} (float32 x {}x{})", bytes.size(), n * sizeof(float), K.width, K.height));
  f.depth_m.resize(n);
  std::memcpy(f.depth_m.data(), bytes.data(), bytes.size());
  for (size_t i = 0; i < n; ++i)
    if (!(f.depth_m[i] >= 0) || !std::isfinite(f.depth_m[i]))
      throw InputError(
          dpath, 0, "depth",
          fmt::format("pixel ({}, {}): depth must be finite and >= 0 (0 = no return)", i % K.width, i / K.width),
          fmt::format("{}", f.depth_m[i]));
  return f;
}

std::vector<DepthFrame> read_frames(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir, 0, "frames", "not a directory of depth frames");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("frame_", 0) == 0 && name.size() > 11 && name.substr(name.size() - 5) == ".json")
      files.push_back(e.path().string());
  }
  if (ec) throw InputError(dir, 0, "frames", "cannot list the directory: " + ec.message());
  if (files.empty()) throw InputError(dir, 0, "frames", "no frame_*.json files in the directory");
  std::sort(files.begin(), files.end());
  std::vector<DepthFrame> frames;
  std::map<int, std::string> seen;
  for (const auto& p : files) {
    frames.push_back(read_frame(p));
    auto [it, fresh] = seen.emplace(frames.back().index, p);
    if (!fresh)
      throw InputError(p, 0, "index", fmt::format("frame index {} also used by {}", frames.back().index, it->second));
  }
  std::sort(frames.begin(), frames.end(), [](const DepthFrame& a, const DepthFrame& b) { return a.index < b.index; });
  return frames;
}

}  // namespace metrobot::scan
