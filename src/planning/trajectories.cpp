#include "metrobot/planning/trajectories.hpp"

#include <cmath>
#include <filesystem>
#include <map>
#include <type_traits>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "config_lines.hpp"
#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/config_json.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/yaml_node.hpp"

namespace fs = std::filesystem;

namespace metrobot::plan {

namespace {

int line_of(const YAML::Node& n) { return n.Mark().line + 1; }

/// An [x, y, z] key (m) into a vector: given as a list of three numbers.
template <class A>
void vec3(A& a, const char* key, Vec3& v, const char* doc) {
  std::vector<double> x = {v.x(), v.y(), v.z()};
  a(key, x, doc);
  if (x.size() != 3) throw InputError("", 0, key, "expected [x, y, z] (m)");
  v = Vec3(x[0], x[1], x[2]);
}

/// The `trajectory:` section around a spec (TrajectorySpec::to_yaml).
struct TrajectorySection {
  TrajectorySpec& spec;
  template <class A>
  void serialize(A& a) {
    a.section("trajectory", [&] { spec.serialize(a); });
  }
};

}  // namespace

template <class A>
void TrajectorySpec::serialize(A& a) {
  a.required("type", type, "sphere, circle, line, rings or mesh");
  // The centre: given, or the cell's studied object (then not written).
  std::vector<double> c;
  if (center_given) c = {center.x(), center.y(), center.z()};
  if (!std::is_same_v<A, config::YamlWriter> || center_given)
    a("center", c, "[x, y, z] (m); default: the cell's studied object centre");
  if (!c.empty()) {
    if (c.size() != 3) throw InputError("", 0, "center", "expected [x, y, z] (m)");
    center = Vec3(c[0], c[1], c[2]);
    center_given = true;
  }
  a("diameter", diameter, "sphere: diameter (m)");
  a("resolution", resolution, "sphere: target spacing between points (m)");
  a("min_elevation", min_elevation, "sphere: drop points below this elevation (rad)");
  a("latitude", latitude, "circle: elevation of the circle (rad)");
  a("radius", radius, "circle, rings: distance from the centre (m)");
  a("count", count, "circle, line, rings (per ring): number of points");
  if (count < 1) throw InputError("", 0, "count", "must be a positive integer", std::to_string(count));
  a("latitudes", latitudes, "rings: elevations (rad)");
  vec3(a, "start", start, "line: first point [x, y, z] (m)");
  vec3(a, "end", end, "line: last point [x, y, z] (m)");
  a("file", file, "mesh: its vertices are the measurement points (relative to the YAML file)");
  config::pose6(a, "pose", "pose", mesh_pose, "mesh: placement in the base frame [x, y, z, roll, pitch, yaw]");
  a("offset", offset, "mesh: stand-off along the outward normal (m)");
}

template void TrajectorySpec::serialize(config::YamlReader&);
template void TrajectorySpec::serialize(config::YamlWriter&);
template void TrajectorySpec::serialize(config::KeyLister&);

TrajectorySpec TrajectorySpec::from_yaml_file(const std::string& path) {
  return from_yaml_string(read_text_file(path), path, fs::path(path).parent_path().string());
}

TrajectorySpec TrajectorySpec::from_yaml_string(const std::string& text, const std::string& src,
                                                const std::string& base_dir) {
  YAML::Node root = parse_yaml(text, src);
  // yaml-cpp exceptions (a scalar where a mapping is expected...) -> InputError with file:line:key
  return read_yaml_checked(root, src, [&]() -> TrajectorySpec {
    // A `trajectory:` section (the file's other sections are other readers'), or the file's mapping.
    const bool section = root.IsMap() && root["trajectory"];
    YAML::Node t = section ? root["trajectory"] : root;
    const std::string pre = section ? "trajectory." : "";
    if (!t.IsMap()) throw InputError(src, line_of(t), "trajectory", "expected a mapping");
    if (!t["type"]) throw InputError(src, line_of(t), pre + "type", "missing (sphere, circle, line, rings, mesh)");
    TrajectorySpec s;
    s.source = src;
    s.source_line = line_of(t);
    config::YamlReader r(root, src);
    // The checks name the key: its line, else the section's.
    const auto rethrow = [&](const InputError& e) {
      const std::string f = pre + e.field();
      throw InputError(src, plan::detail::line_near(r, f, line_of(t)), f, e.message(), e.value());
    };
    try {
      if (section) {
        r.section("trajectory", [&] { s.serialize(r); });
      } else {
        s.serialize(r);
        r.finish();
      }
    } catch (const InputError& e) {
      if (e.line() != 0) throw;
      rethrow(e);
    }
    if (!s.file.empty()) {
      fs::path p = s.file;
      if (p.is_relative()) p = fs::path(base_dir) / p;
      s.file = p.string();
    }
    try {
      s.validate();
    } catch (const InputError& e) {
      rethrow(e);
    }
    return s;
  });
}

std::string TrajectorySpec::to_yaml() const {
  TrajectorySpec copy = *this;
  return config::write_config(TrajectorySection{copy});
}

void TrajectorySpec::validate() const {
  if (type != "sphere" && type != "circle" && type != "line" && type != "rings" && type != "mesh")
    throw InputError("", 0, "type", "unknown trajectory type (sphere, circle, line, rings, mesh)", type);
  if (type == "sphere") {
    if (!(diameter > 0 && diameter < 10))
      throw InputError("", 0, "diameter", "must be in (0, 10) m", fmt::format("{}", diameter));
    if (!(resolution > 0 && resolution < diameter))
      throw InputError("", 0, "resolution", "must be positive and below the diameter (m)",
                       fmt::format("{}", resolution));
    if (diameter / resolution > 2000) throw InputError("", 0, "resolution", "too fine: more than ~10 million points");
  }
  if ((type == "circle" || type == "rings") && !(radius > 0 && radius < 10))
    throw InputError("", 0, "radius", "must be in (0, 10) m", fmt::format("{}", radius));
  if (type == "rings" && latitudes.empty()) throw InputError("", 0, "latitudes", "needs at least one latitude (rad)");
  for (double l : latitudes)
    if (std::abs(l) > M_PI / 2 + 1e-9)
      throw InputError("", 0, "latitudes", "latitudes must be within +-pi/2 rad (not degrees)", fmt::format("{}", l));
  if (std::abs(latitude) > M_PI / 2 + 1e-9)
    throw InputError("", 0, "latitude", "must be within +-pi/2 rad (not degrees)");
  if (type == "line" && (end - start).norm() < 1e-9) throw InputError("", 0, "end", "line start and end coincide");
  if (type == "mesh" && file.empty()) throw InputError("", 0, "file", "a mesh trajectory needs a file");
}

std::vector<MeasurementPose> generate_trajectory(const TrajectorySpec& s, const Environment& env) {
  s.validate();
  if (!s.center_given && !env.studied.defined && s.type != "mesh")
    throw InputError(s.source, s.source_line, "center",
                     "no centre: give trajectory.center or a studied_object in the cell");
  const Vec3 c = s.center_given ? s.center : env.studied.center();
  std::vector<MeasurementPose> out;
  auto add = [&](const Vec3& p, const Vec3& dir, const Vec3& xh) {
    MeasurementPose m;
    m.id = static_cast<int>(out.size());
    m.T_base_sensor = look_frame(p, dir, xh);
    out.push_back(m);
  };
  auto on_sphere = [&](double r, double elev, double az) -> Vec3 {
    return c + r * Vec3(std::cos(elev) * std::cos(az), std::cos(elev) * std::sin(az), std::sin(elev));
  };
  if (s.type == "sphere") {
    // Triangular-lattice spacing: rings h*sqrt(3)/2 apart, points h apart on
    // each ring (about area / (sqrt(3)/2 h^2) points: 0.5 m, 5 cm -> ~370).
    const double r = s.diameter / 2;
    const int rings = std::max(2, static_cast<int>(std::lround(M_PI * r / (s.resolution * std::sqrt(3.0) / 2))));
    for (int i = 0; i <= rings; ++i) {
      const double elev = M_PI / 2 - M_PI * i / rings;  // top to bottom
      if (elev < s.min_elevation - 1e-12) continue;
      const int n = (i == 0 || i == rings)
                        ? 1
                        : std::max(1, static_cast<int>(std::lround(2 * M_PI * r * std::cos(elev) / s.resolution)));
      for (int k = 0; k < n; ++k) {
        const int kk = (i % 2 == 0) ? k : n - 1 - k;  // serpentine
        const double az = 2 * M_PI * (kk + 0.5 * (i % 2)) / n;
        const Vec3 p = on_sphere(r, elev, az);
        add(p, c - p, Vec3(-std::sin(az), std::cos(az), 0));
      }
    }
  } else if (s.type == "circle" || s.type == "rings") {
    std::vector<double> lats = s.type == "circle" ? std::vector<double>{s.latitude} : s.latitudes;
    for (size_t i = 0; i < lats.size(); ++i)
      for (int k = 0; k < s.count; ++k) {
        const int kk = (i % 2 == 0) ? k : s.count - 1 - k;
        const double az = 2 * M_PI * kk / s.count;
        const Vec3 p = on_sphere(s.radius, lats[i], az);
        add(p, c - p, Vec3(-std::sin(az), std::cos(az), 0));
      }
  } else if (s.type == "line") {
    const int n = std::max(1, s.count);
    for (int k = 0; k < n; ++k) {
      const Vec3 p = n == 1 ? s.start : Vec3(s.start + (s.end - s.start) * (double(k) / (n - 1)));
      add(p, c - p, s.end - s.start);
    }
  } else {  // mesh: vertices, probe along the inward normal
    TriMesh m = load_mesh(s.file, "trajectory.file");
    std::vector<Vec3> n(m.vertices_m.size(), Vec3::Zero());
    for (const auto& t : m.triangles) {  // angle-weighted vertex normals (independent of the triangulation)
      const Vec3 fn = (m.vertices_m[t[1]] - m.vertices_m[t[0]]).cross(m.vertices_m[t[2]] - m.vertices_m[t[0]]);
      if (fn.norm() < 1e-300) continue;
      for (int j = 0; j < 3; ++j) {
        const Vec3 e1 = m.vertices_m[t[(j + 1) % 3]] - m.vertices_m[t[j]],
                   e2 = m.vertices_m[t[(j + 2) % 3]] - m.vertices_m[t[j]];
        const double ang = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
        n[t[j]] += ang * fn.normalized();
      }
    }
    Vec3 centroid = Vec3::Zero();
    for (const auto& v : m.vertices_m) centroid += v;
    centroid /= double(m.vertices_m.size());
    double outward = 0;  // orientation check: normals should point away from the centroid
    for (size_t i = 0; i < n.size(); ++i) outward += n[i].dot(m.vertices_m[i] - centroid);
    const double sign = outward >= 0 ? 1.0 : -1.0;
    for (size_t i = 0; i < m.vertices_m.size(); ++i) {
      if (n[i].norm() < 1e-12) continue;
      const Vec3 nn = sign * n[i].normalized();
      const Vec3 p = s.mesh_pose * Vec3(m.vertices_m[i] + s.offset * nn);
      add(p, -(s.mesh_pose.linear() * nn), Vec3::UnitZ());
    }
  }
  return out;
}

}  // namespace metrobot::plan
