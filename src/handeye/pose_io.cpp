#include "metrobot/handeye/pose_io.hpp"

#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"

namespace metrobot::handeye {
namespace {
const std::vector<std::string> kHeader = {"x", "y", "z", "qx", "qy", "qz", "qw"};
const char* kHeaderText = "x,y,z,qx,qy,qz,qw";
}  // namespace

// The header line (first non-blank, non-comment line) split on commas, and its line number.
std::vector<std::string> header_of(const std::string& text, int& line) {
  std::istringstream in(text);
  std::string l;
  line = 0;
  while (std::getline(in, l)) {
    ++line;
    const size_t b = l.find_first_not_of(" \t\r");
    if (b == std::string::npos || l[b] == '#') continue;
    std::vector<std::string> cells;
    std::string cur;
    std::istringstream ls(l);
    while (std::getline(ls, cur, ',')) {
      const size_t s0 = cur.find_first_not_of(" \t\r"), s1 = cur.find_last_not_of(" \t\r");
      cells.push_back(s0 == std::string::npos ? "" : cur.substr(s0, s1 - s0 + 1));
    }
    if (!l.empty() && l.back() == ',') cells.push_back("");
    return cells;
  }
  return {};
}

PoseFile parse_pose_csv(const std::string& text, const std::string& source) {
  int header_line = 0;
  const std::vector<std::string> head = header_of(text, header_line);
  CsvTable t;
  if (head == kHeader) {
    t = parse_csv(text, source);
  } else {
    t.header = head;
    if (head.empty())
      throw InputError(source, 0, "header", fmt::format("file is empty: expected the header {}", kHeaderText));
  }
  if (t.header != kHeader) {
    // Name the first offending or missing column.
    std::string field = "header";
    for (size_t k = 0; k < kHeader.size(); ++k)
      if (k >= t.header.size() || t.header[k] != kHeader[k]) {
        field = k < t.header.size() ? t.header[k] : kHeader[k];
        break;
      }
    if (t.header.size() > kHeader.size() && field == "header") field = t.header[kHeader.size()];
    if (field.empty()) field = "header";
    std::string got;
    for (size_t k = 0; k < t.header.size(); ++k) got += (k ? "," : "") + t.header[k];
    throw InputError(source, header_line, field, fmt::format("pose files need the header exactly {}", kHeaderText),
                     got);
  }
  PoseFile f;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    const int line = t.line_of_row[r];
    for (size_t k = 0; k < row.size(); ++k)
      if (!std::isfinite(row[k]))
        throw InputError(source, line, kHeader[k], "missing value (NaN or empty): every pose must be complete");
    Eigen::Quaterniond q(row[6], row[3], row[4], row[5]);
    const double nq = q.norm();
    if (!(std::abs(nq - 1.0) <= kQuaternionNormTolerance))
      throw InputError(
          source, line, "qx,qy,qz,qw",
          fmt::format("quaternion is not unit (|q| - 1 = {:.3g}, tolerance {:g})", nq - 1.0, kQuaternionNormTolerance),
          fmt::format("|q| = {:.9g}", nq));
    q.normalize();
    Iso3 T = Iso3::Identity();
    T.linear() = q.toRotationMatrix();
    T.translation() = Vec3(row[0], row[1], row[2]);
    f.poses.push_back(T);
    f.lines.push_back(line);
  }
  return f;
}

PoseFile read_pose_csv(const std::string& path) { return parse_pose_csv(read_text_file(path), path); }

std::string format_pose_csv(const std::vector<Iso3>& poses) {
  std::vector<std::vector<double>> rows;
  rows.reserve(poses.size());
  for (const Iso3& T : poses) {
    Eigen::Quaterniond q(T.linear());
    q.normalize();
    if (q.w() < 0) q.coeffs() *= -1;
    const Vec3 t = T.translation();
    rows.push_back({t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()});
  }
  return format_csv(kHeader, rows);
}

PoseData read_pose_data(const std::string& robot_csv, const std::string& camera_csv) {
  if (robot_csv.empty()) throw InputError("", 0, "robot_csv", "a robot pose CSV (T_base_flange) is required");
  if (camera_csv.empty()) throw InputError("", 0, "camera_csv", "a camera pose CSV (T_camera_target) is required");
  PoseFile r = read_pose_csv(robot_csv);
  PoseFile c = read_pose_csv(camera_csv);
  if (r.poses.size() != c.poses.size()) {
    const bool camera_longer = c.poses.size() > r.poses.size();
    const std::string& file = camera_longer ? camera_csv : robot_csv;
    const PoseFile& longer = camera_longer ? c : r;
    throw InputError(file, longer.lines[std::min(r.poses.size(), c.poses.size())], "rows",
                     fmt::format("row count mismatch: {} has {} poses, {} has {} (one camera pose per robot pose)",
                                 robot_csv, r.poses.size(), camera_csv, c.poses.size()));
  }
  PoseData d;
  d.T_base_flange = std::move(r.poses);
  d.T_camera_target = std::move(c.poses);
  d.robot_lines = std::move(r.lines);
  d.camera_lines = std::move(c.lines);
  d.robot_source = robot_csv;
  d.camera_source = camera_csv;
  return d;
}

}  // namespace metrobot::handeye
