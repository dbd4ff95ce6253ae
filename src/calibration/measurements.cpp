#include "metrobot/calibration/measurements.hpp"

#include <cmath>
#include <set>

#include <fmt/format.h>

#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"

namespace metrobot::calib {

int Observation::observed_count() const {
  int n = 0;
  for (const auto& m : markers)
    if (m.allFinite()) ++n;
  return n;
}

std::vector<std::string> joint_header(int dof) {
  std::vector<std::string> h;
  for (int i = 0; i < dof; ++i) h.push_back(fmt::format("q{}", i + 1));
  return h;
}

std::vector<std::string> measurement_header(int dof, int n_markers) {
  auto h = joint_header(dof);
  for (int m = 0; m < n_markers; ++m)
    for (const char* ax : {"x", "y", "z"}) h.push_back(fmt::format("m{}_{}", m + 1, ax));
  return h;
}

namespace {

void check_columns(const CsvTable& t, const std::vector<std::string>& expected, const std::string& what) {
  std::set<std::string> exp(expected.begin(), expected.end());
  for (const auto& h : t.header)
    if (!exp.count(h)) {
      // Count markers/joints in the file to give a useful hint.
      throw InputError(t.path, 1, h,
                       fmt::format("unexpected column: expected exactly {} columns {} ({}...)", expected.size(), what,
                                   expected.front()));
    }
  for (const auto& e : expected) t.require_column(e);
}

Eigen::VectorXd read_q(const CsvTable& t, size_t r, const KinematicChain& chain, const std::vector<int>& qc) {
  Eigen::VectorXd q(chain.dof());
  for (int i = 0; i < chain.dof(); ++i) {
    const double v = t.rows[r][qc[i]];
    const std::string field = fmt::format("q{}", i + 1);
    if (!std::isfinite(v)) throw InputError(t.path, t.line_of_row[r], field, "joint value is missing or NaN");
    const Joint& j = chain.joints[chain.active[i]];
    const double tol = 0.01;
    if (v < j.lower - tol || v > j.upper + tol)
      throw InputError(t.path, t.line_of_row[r], field,
                       fmt::format("outside the limits [{:.4f}, {:.4f}] of joint '{}' (joints are in rad; "
                                   "degrees given?)",
                                   j.lower, j.upper, j.name),
                       fmt::format("{}", v));
    q[i] = v;
  }
  return q;
}

}  // namespace

std::vector<Observation> read_measurements(const std::string& path, const KinematicChain& chain, int n_markers) {
  const CsvTable t = read_csv(path);
  // Marker-count mismatch gets its own message: it is the common mistake.
  int file_markers = 0;
  for (const auto& h : t.header)
    if (h.size() > 3 && h[0] == 'm' && h.substr(h.size() - 2) == "_x") ++file_markers;
  if (file_markers != n_markers && file_markers > 0)
    throw InputError(path, 1, "header",
                     fmt::format("the file has {} markers (m1_x..m{}_z) but the markers file defines {}", file_markers,
                                 file_markers, n_markers));
  check_columns(t, measurement_header(chain.dof(), n_markers),
                fmt::format("q1..q{}, m1_x..m{}_z", chain.dof(), n_markers));
  std::vector<int> qc, mc;
  for (int i = 0; i < chain.dof(); ++i) qc.push_back(t.require_column(fmt::format("q{}", i + 1)));
  for (int m = 0; m < n_markers; ++m)
    for (const char* ax : {"x", "y", "z"}) mc.push_back(t.require_column(fmt::format("m{}_{}", m + 1, ax)));
  if (t.rows.empty()) throw InputError(path, 2, "rows", "no measurement rows after the header");
  std::vector<Observation> out;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    Observation o;
    o.source_line = t.line_of_row[r];
    o.q = read_q(t, r, chain, qc);
    for (int m = 0; m < n_markers; ++m) {
      Vec3 p(t.rows[r][mc[3 * m]], t.rows[r][mc[3 * m + 1]], t.rows[r][mc[3 * m + 2]]);
      const int nfinite = int(std::isfinite(p.x())) + int(std::isfinite(p.y())) + int(std::isfinite(p.z()));
      if (nfinite != 0 && nfinite != 3)
        throw InputError(path, o.source_line, fmt::format("m{}", m + 1),
                         "marker has some coordinates but not all three (leave all three empty when not seen)");
      for (int ax = 0; ax < 3; ++ax)
        if (std::isfinite(p[ax]) && std::abs(p[ax]) > 50.0)
          throw InputError(path, o.source_line, fmt::format("m{}_{}", m + 1, "xyz"[ax]),
                           "marker coordinate beyond 50 m: positions must be in metres", fmt::format("{}", p[ax]));
      o.markers.push_back(p);
    }
    out.push_back(std::move(o));
  }
  return out;
}

std::vector<Eigen::VectorXd> read_configurations(const std::string& path, const KinematicChain& chain) {
  const CsvTable t = read_csv(path);
  check_columns(t, joint_header(chain.dof()), fmt::format("q1..q{}", chain.dof()));
  std::vector<int> qc;
  for (int i = 0; i < chain.dof(); ++i) qc.push_back(t.require_column(fmt::format("q{}", i + 1)));
  if (t.rows.empty()) throw InputError(path, 2, "rows", "no configuration rows after the header");
  std::vector<Eigen::VectorXd> out;
  for (size_t r = 0; r < t.rows.size(); ++r) out.push_back(read_q(t, r, chain, qc));
  return out;
}

std::string format_measurements(const std::vector<Observation>& obs, int dof, int n_markers) {
  std::vector<std::vector<double>> rows;
  for (const auto& o : obs) {
    std::vector<double> r(o.q.data(), o.q.data() + o.q.size());
    for (const auto& m : o.markers)
      for (int ax = 0; ax < 3; ++ax) r.push_back(m[ax]);
    rows.push_back(std::move(r));
  }
  return format_csv(measurement_header(dof, n_markers), rows);
}

std::string format_configurations(const std::vector<Eigen::VectorXd>& qs) {
  std::vector<std::vector<double>> rows;
  for (const auto& q : qs) rows.emplace_back(q.data(), q.data() + q.size());
  return format_csv(joint_header(qs.empty() ? 0 : int(qs.front().size())), rows);
}

}  // namespace metrobot::calib
