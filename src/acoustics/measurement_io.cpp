#include "metrobot/acoustics/measurement_io.hpp"

#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/strings.hpp"

namespace metrobot::acoustics {

namespace {
const std::vector<std::string> kMeasurementHeader = {"x", "y", "z", "frequency", "re", "im"};
const std::vector<std::string> kTargetHeader = {"x", "y", "z"};

double to_number(const std::string& item, const std::string& field, const std::string& whole) {
  const std::string t = trim(item);
  size_t used = 0;
  double x = 0;
  try {
    x = std::stod(t, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (t.empty() || used != t.size() || !std::isfinite(x))
    throw InputError("", 0, field, fmt::format("'{}' is not a finite number", t), whole);
  return x;
}
}  // namespace

std::string format_measurements_csv(const std::vector<PressureSample>& samples) {
  std::vector<std::vector<double>> rows;
  rows.reserve(samples.size());
  for (const auto& s : samples)
    rows.push_back({s.x_m.x(), s.x_m.y(), s.x_m.z(), s.frequency_hz, s.pressure_pa.real(), s.pressure_pa.imag()});
  return format_csv(kMeasurementHeader, rows);
}

std::vector<PressureSample> parse_measurements_csv(const std::string& text, const std::string& source) {
  const CsvTable t = parse_csv(text, source);
  int col[6];
  for (int c = 0; c < 6; ++c) col[c] = t.require_column(kMeasurementHeader[c]);
  std::vector<PressureSample> out;
  out.reserve(t.rows.size());
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    const int line = t.line_of_row[r];
    for (int c : {0, 1, 2, 4, 5})
      if (!std::isfinite(row[col[c]]))
        throw InputError(
            source, line, kMeasurementHeader[c],
            c >= 4 ? "pressure is missing or NaN (every row must be an observation)" : "position is missing or NaN",
            "nan");
    const double f = row[col[3]];
    if (!(std::isfinite(f) && f > 0))
      throw InputError(source, line, "frequency", "frequency must be positive (Hz)", fmt::format("{}", f));
    out.push_back({Vec3(row[col[0]], row[col[1]], row[col[2]]), f, cd(row[col[4]], row[col[5]])});
  }
  return out;
}

std::vector<PressureSample> read_measurements_csv(const std::string& path) {
  return parse_measurements_csv(read_text_file(path), path);
}

std::string format_targets_csv(const std::vector<Vec3>& pts) {
  std::vector<std::vector<double>> rows;
  rows.reserve(pts.size());
  for (const auto& p : pts) rows.push_back({p.x(), p.y(), p.z()});
  return format_csv(kTargetHeader, rows);
}

std::vector<Vec3> parse_targets_csv(const std::string& text, const std::string& source) {
  const CsvTable t = parse_csv(text, source);
  int col[3];
  for (int c = 0; c < 3; ++c) col[c] = t.require_column(kTargetHeader[c]);
  std::vector<Vec3> out;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(t.rows[r][col[c]]))
        throw InputError(source, t.line_of_row[r], kTargetHeader[c], "position is missing or NaN", "nan");
    out.emplace_back(t.rows[r][col[0]], t.rows[r][col[1]], t.rows[r][col[2]]);
  }
  return out;
}

std::vector<Vec3> read_targets_csv(const std::string& path) { return parse_targets_csv(read_text_file(path), path); }

std::vector<double> parse_frequency_list(const std::string& text, const std::string& field) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::vector<std::string> parts;
    std::stringstream p(item);
    std::string part;
    while (std::getline(p, part, ':')) parts.push_back(part);
    if (parts.size() == 1) {
      out.push_back(to_number(parts[0], field, text));
    } else if (parts.size() == 3) {
      const double a = to_number(parts[0], field, text), step = to_number(parts[1], field, text),
                   b = to_number(parts[2], field, text);
      if (!(step > 0)) throw InputError("", 0, field, fmt::format("range '{}': step must be positive", item), text);
      if (b < a) throw InputError("", 0, field, fmt::format("range '{}': stop is below start", item), text);
      const double n = std::floor((b - a) / step + 1e-9);
      if (n > 1e5)
        throw InputError("", 0, field, fmt::format("range '{}' has more than 100000 frequencies", item), text);
      for (int i = 0; i <= static_cast<int>(n); ++i) out.push_back(a + i * step);
    } else {
      throw InputError("", 0, field, fmt::format("'{}' is neither a frequency nor start:step:stop", item), text);
    }
  }
  if (out.empty() || (!text.empty() && text.back() == ','))
    throw InputError("", 0, field, "expected frequencies like 500,1000 or 100:100:1000 (Hz)", text);
  for (double f : out)
    if (!(f > 0)) throw InputError("", 0, field, fmt::format("frequency {} Hz is not positive", f), text);
  return out;
}

Vec3 parse_point(const std::string& text, const std::string& field) {
  std::vector<double> v;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) v.push_back(to_number(item, field, text));
  if (v.size() != 3) throw InputError("", 0, field, "expected x,y,z (m)", text);
  return {v[0], v[1], v[2]};
}

std::string sidecar_path(const std::string& csv_path) {
  const std::string ext = ".csv";
  if (csv_path.size() > ext.size() && csv_path.compare(csv_path.size() - ext.size(), ext.size(), ext) == 0)
    return csv_path.substr(0, csv_path.size() - ext.size()) + ".json";
  return csv_path + ".json";
}

}  // namespace metrobot::acoustics
