#include "metrobot/acoustics/sources.hpp"

#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/strings.hpp"

namespace metrobot::acoustics {

void Medium::validate() const {
  if (!(std::isfinite(sound_speed_m_s) && sound_speed_m_s > 0))
    throw InputError("", 0, "sound_speed_m_s", "sound speed must be positive (m/s)",
                     fmt::format("{}", sound_speed_m_s));
  if (!(std::isfinite(density_kg_m3) && density_kg_m3 > 0))
    throw InputError("", 0, "density_kg_m3", "density must be positive (kg/m^3)", fmt::format("{}", density_kg_m3));
}

cd green(double k, double r) { return std::exp(cd(0, -k * r)) / (4.0 * M_PI * r); }

cd pressure(const Source& s, const Vec3& x, double f, const Medium& med) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double k = med.wavenumber(f);
  switch (s.kind) {
    case SourceKind::Monopole: {
      const double r = (x - s.position_m).norm();
      return r > 0 ? s.amplitude * green(k, r) : cd(nan, nan);
    }
    case SourceKind::Dipole: {
      const Vec3 h = 0.5 * s.separation_m * s.axis;
      const double rp = (x - s.position_m - h).norm(), rm = (x - s.position_m + h).norm();
      if (!(rp > 0 && rm > 0)) return {nan, nan};
      return s.amplitude * (green(k, rp) - green(k, rm));
    }
    case SourceKind::PointDipole: {
      const Vec3 d = x - s.position_m;
      const double r = d.norm();
      if (!(r > 0)) return {nan, nan};
      const double cos_t = s.axis.dot(d) / r;
      return s.amplitude * cos_t * cd(1.0, k * r) * std::exp(cd(0, -k * r)) / (4.0 * M_PI * r * r);
    }
    case SourceKind::PulsatingSphere: {
      const double r = (x - s.position_m).norm(), a = s.radius_m;
      if (!(r >= a)) return {nan, nan};
      const double rc = med.density_kg_m3 * med.sound_speed_m_s;
      return cd(0, rc * k * a * a * s.velocity_m_s) / cd(1.0, k * a) * std::exp(cd(0, -k * (r - a))) / r;
    }
  }
  return {nan, nan};
}

cd pressure(const std::vector<Source>& sources, const Vec3& x, double f, const Medium& med) {
  cd p = 0;
  for (const auto& s : sources) p += pressure(s, x, f, med);
  return p;
}

namespace {
/// Gradient of a monopole's Green's function about s: g' r^ with
/// g' = -(1 + ikr) g / r.
Vec3c green_gradient(double k, const Vec3& d) {
  const double r = d.norm();
  return (-cd(1.0, k * r) * green(k, r) / (r * r)) * d.cast<cd>();
}
}  // namespace

Vec3c pressure_gradient(const Source& s, const Vec3& x, double f, const Medium& med) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Vec3c bad = Vec3c::Constant(cd(nan, nan));
  const double k = med.wavenumber(f);
  switch (s.kind) {
    case SourceKind::Monopole: {
      const Vec3 d = x - s.position_m;
      return d.norm() > 0 ? Vec3c(s.amplitude * green_gradient(k, d)) : bad;
    }
    case SourceKind::Dipole: {
      const Vec3 h = 0.5 * s.separation_m * s.axis;
      const Vec3 dp = x - s.position_m - h, dm = x - s.position_m + h;
      if (!(dp.norm() > 0 && dm.norm() > 0)) return bad;
      return s.amplitude * (green_gradient(k, dp) - green_gradient(k, dm));
    }
    case SourceKind::PointDipole: {
      // P = A (n.r^) F(r), F = (1 + ikr) e^{-ikr} / (4 pi r^2):
      // grad P = A [F (n - (n.r^) r^) / r + (n.r^) F' r^],
      // F' = e^{-ikr} (k^2 r^2 - 2 - 2ikr) / (4 pi r^3).
      const Vec3 d = x - s.position_m;
      const double r = d.norm();
      if (!(r > 0)) return bad;
      const Vec3 u = d / r;
      const double c = s.axis.dot(u);
      const cd e = std::exp(cd(0, -k * r)) / (4.0 * M_PI);
      const cd F = cd(1.0, k * r) * e / (r * r), dF = cd(k * k * r * r - 2.0, -2.0 * k * r) * e / (r * r * r);
      return s.amplitude * (F / r * (s.axis - c * u).cast<cd>() + c * dF * u.cast<cd>());
    }
    case SourceKind::PulsatingSphere: {
      const Vec3 d = x - s.position_m;
      const double r = d.norm(), a = s.radius_m;
      if (!(r >= a)) return bad;
      const double rc = med.density_kg_m3 * med.sound_speed_m_s;
      const cd C = cd(0, rc * k * a * a * s.velocity_m_s) / cd(1.0, k * a);
      return (C * std::exp(cd(0, -k * (r - a))) * -cd(1.0, k * r) / (r * r * r)) * d.cast<cd>();
    }
  }
  return bad;
}

Vec3c pressure_gradient(const std::vector<Source>& sources, const Vec3& x, double f, const Medium& med) {
  Vec3c g = Vec3c::Zero();
  for (const auto& s : sources) g += pressure_gradient(s, x, f, med);
  return g;
}

Vec3c particle_velocity(const std::vector<Source>& sources, const Vec3& x, double f, const Medium& med) {
  const double w = 2.0 * M_PI * f;
  return cd(0, 1.0 / (w * med.density_kg_m3)) * pressure_gradient(sources, x, f, med);
}

double clearance(const Source& s, const Vec3& x) {
  switch (s.kind) {
    case SourceKind::Dipole: {
      const Vec3 h = 0.5 * s.separation_m * s.axis;
      return std::min((x - s.position_m - h).norm(), (x - s.position_m + h).norm());
    }
    case SourceKind::PulsatingSphere:
      return (x - s.position_m).norm() - s.radius_m;
    default:
      return (x - s.position_m).norm();
  }
}

namespace {

std::vector<double> parse_numbers(const std::string& list, const std::string& token, const std::string& field) {
  std::vector<double> v;
  std::stringstream in(list);
  std::string item;
  while (std::getline(in, item, ',')) {
    item = trim(item);
    size_t used = 0;
    double x = 0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || !std::isfinite(x))
      throw InputError("", 0, field, fmt::format("source '{}': '{}' is not a finite number", token, item), token);
    v.push_back(x);
  }
  if (!list.empty() && list.back() == ',')
    throw InputError("", 0, field, fmt::format("source '{}': trailing comma", token), token);
  return v;
}

Vec3 unit_axis(double x, double y, double z, const std::string& token, const std::string& field) {
  Vec3 n(x, y, z);
  if (!(n.norm() > 0)) throw InputError("", 0, field, fmt::format("source '{}': axis must be non-zero", token), token);
  return n.normalized();
}

}  // namespace

std::vector<Source> parse_source_spec(const std::string& spec, const std::string& field) {
  // Split at '+' followed by a letter, so "1e+3" stays a number.
  std::vector<std::string> tokens;
  std::string cur;
  for (size_t i = 0; i < spec.size(); ++i) {
    if (spec[i] == '+' && (i + 1 >= spec.size() || std::isalpha(static_cast<unsigned char>(spec[i + 1])) ||
                           trim(cur).empty() || spec[i + 1] == ' ')) {
      tokens.push_back(trim(cur));
      cur.clear();
    } else {
      cur += spec[i];
    }
  }
  tokens.push_back(trim(cur));
  std::vector<Source> out;
  for (const auto& tok : tokens) {
    if (tok.empty()) throw InputError("", 0, field, "empty source in the spec (check the '+' separators)", spec);
    const auto colon = tok.find(':');
    if (colon == std::string::npos)
      throw InputError("", 0, field,
                       fmt::format("source '{}' needs KIND:parameters (monopole, dipole, pointdipole, sphere)", tok),
                       tok);
    const std::string kind = lower(trim(tok.substr(0, colon)));
    const auto v = parse_numbers(tok.substr(colon + 1), tok, field);
    auto need = [&](size_t lo, size_t hi, const char* form) {
      if (v.size() < lo || v.size() > hi)
        throw InputError("", 0, field, fmt::format("source '{}': expected {} ({} numbers given)", tok, form, v.size()),
                         tok);
    };
    Source s;
    if (kind == "monopole") {
      need(3, 4, "monopole:x,y,z[,amp]");
      s.kind = SourceKind::Monopole;
      s.amplitude = v.size() > 3 ? v[3] : 1.0;
    } else if (kind == "dipole") {
      need(7, 8, "dipole:x,y,z,nx,ny,nz,d[,amp]");
      s.kind = SourceKind::Dipole;
      s.axis = unit_axis(v[3], v[4], v[5], tok, field);
      s.separation_m = v[6];
      if (!(s.separation_m > 0))
        throw InputError("", 0, field, fmt::format("source '{}': separation d must be positive (m)", tok), tok);
      s.amplitude = v.size() > 7 ? v[7] : 1.0;
    } else if (kind == "pointdipole") {
      need(6, 7, "pointdipole:x,y,z,nx,ny,nz[,amp]");
      s.kind = SourceKind::PointDipole;
      s.axis = unit_axis(v[3], v[4], v[5], tok, field);
      s.amplitude = v.size() > 6 ? v[6] : 1.0;
    } else if (kind == "sphere") {
      need(5, 5, "sphere:x,y,z,a,u");
      s.kind = SourceKind::PulsatingSphere;
      s.radius_m = v[3];
      s.velocity_m_s = v[4];
      if (!(s.radius_m > 0))
        throw InputError("", 0, field, fmt::format("source '{}': sphere radius a must be positive (m)", tok), tok);
    } else {
      throw InputError("", 0, field,
                       fmt::format("source '{}': unknown kind '{}' (monopole, dipole, pointdipole, sphere)", tok, kind),
                       tok);
    }
    s.position_m = Vec3(v[0], v[1], v[2]);
    out.push_back(s);
  }
  return out;
}

std::string format_source_spec(const std::vector<Source>& sources) {
  std::string s;
  for (const auto& src : sources) {
    if (!s.empty()) s += "+";
    const Vec3& p = src.position_m;
    const Vec3& n = src.axis;
    switch (src.kind) {
      case SourceKind::Monopole:
        s += fmt::format("monopole:{},{},{},{}", p.x(), p.y(), p.z(), src.amplitude.real());
        break;
      case SourceKind::Dipole:
        s += fmt::format("dipole:{},{},{},{},{},{},{},{}", p.x(), p.y(), p.z(), n.x(), n.y(), n.z(), src.separation_m,
                         src.amplitude.real());
        break;
      case SourceKind::PointDipole:
        s += fmt::format("pointdipole:{},{},{},{},{},{},{}", p.x(), p.y(), p.z(), n.x(), n.y(), n.z(),
                         src.amplitude.real());
        break;
      case SourceKind::PulsatingSphere:
        s += fmt::format("sphere:{},{},{},{},{}", p.x(), p.y(), p.z(), src.radius_m, src.velocity_m_s);
        break;
    }
  }
  return s;
}

}  // namespace metrobot::acoustics
