#include "metrobot/acoustics/pu_probe.hpp"

#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/strings.hpp"

namespace metrobot::acoustics {

namespace {
const std::vector<std::string> kPuHeader = {"x", "y", "z", "frequency", "re", "im", "ax", "ay", "az", "u_re", "u_im"};
}  // namespace

ProbeKind parse_probe_kind(const std::string& text, const std::string& field) {
  const std::string t = lower(trim(text));
  if (t == "pressure") return ProbeKind::Pressure;
  if (t == "pu") return ProbeKind::Pu;
  throw InputError("", 0, field, "unknown probe (pressure, pu)", text);
}

const char* to_string(ProbeKind kind) { return kind == ProbeKind::Pu ? "pu" : "pressure"; }

void PuProbeOptions::validate() const {
  microphone.validate();
  if (!(std::isfinite(sigma_velocity) && sigma_velocity >= 0))
    throw InputError("", 0, "sigma_velocity", "must be >= 0 (relative, 0.01 = 1 %)", fmt::format("{}", sigma_velocity));
}

PuReading pu_probe_reading(const std::vector<Source>& sources, const Vec3& x, const Vec3& axis, double f,
                           const Medium& medium, const PuProbeOptions& o, Rng& rng) {
  PuReading r;
  r.pressure_pa = add_measurement_noise(pressure(sources, x, f, medium), o.microphone, rng);
  const cd u = axis.cast<cd>().dot(particle_velocity(sources, x, f, medium));  // dot() conjugates the (real) axis
  MicrophoneOptions vel;
  vel.sigma_measure = o.sigma_velocity;
  r.velocity_m_s = add_measurement_noise(u, vel, rng);
  return r;
}

std::string format_pu_csv(const std::vector<PuSample>& samples) {
  std::vector<std::vector<double>> rows;
  rows.reserve(samples.size());
  for (const auto& s : samples)
    rows.push_back({s.x_m.x(), s.x_m.y(), s.x_m.z(), s.frequency_hz, s.pressure_pa.real(), s.pressure_pa.imag(),
                    s.axis.x(), s.axis.y(), s.axis.z(), s.velocity_m_s.real(), s.velocity_m_s.imag()});
  return format_csv(kPuHeader, rows);
}

std::vector<PuSample> parse_pu_csv(const std::string& text, const std::string& source) {
  const CsvTable t = parse_csv(text, source);
  int col[11];
  for (int c = 0; c < 11; ++c) col[c] = t.require_column(kPuHeader[size_t(c)]);
  std::vector<PuSample> out;
  out.reserve(t.rows.size());
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    const int line = t.line_of_row[r];
    for (int c = 0; c < 11; ++c)
      if (!std::isfinite(row[size_t(col[c])]))
        throw InputError(source, line, kPuHeader[size_t(c)], "missing or NaN (every row must be an observation)",
                         "nan");
    auto at = [&](int c) { return row[size_t(col[c])]; };
    PuSample s;
    s.x_m = Vec3(at(0), at(1), at(2));
    s.frequency_hz = at(3);
    if (!(s.frequency_hz > 0))
      throw InputError(source, line, "frequency", "frequency must be positive (Hz)", fmt::format("{}", s.frequency_hz));
    s.pressure_pa = cd(at(4), at(5));
    s.axis = Vec3(at(6), at(7), at(8));
    if (std::abs(s.axis.norm() - 1.0) > 1e-6)
      throw InputError(source, line, "ax", "the probe axis (ax, ay, az) must be a unit vector",
                       fmt::format("|a| = {}", s.axis.norm()));
    s.velocity_m_s = cd(at(9), at(10));
    out.push_back(s);
  }
  return out;
}

}  // namespace metrobot::acoustics
