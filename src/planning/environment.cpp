#include "metrobot/planning/environment.hpp"

#include <array>
#include <cmath>
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/mesh_io.hpp"
#include "metrobot/core/yaml_node.hpp"

namespace fs = std::filesystem;

namespace metrobot::plan {

const char* to_string(CellObject::Type t) {
  switch (t) {
    case CellObject::Type::Box:
      return "box";
    case CellObject::Type::Sphere:
      return "sphere";
    case CellObject::Type::Cylinder:
      return "cylinder";
    case CellObject::Type::Mesh:
      return "mesh";
    case CellObject::Type::Border:
      return "border";
  }
  return "?";
}

TriMesh load_mesh(const std::string& path, const std::string& field) {
  TriMesh m = welded(read_mesh_file(path, field).mesh);
  if (m.triangles.empty()) throw InputError(path, 0, field, "mesh has no triangles");
  return m;
}

namespace {

int line_of(const YAML::Node& n) { return n.Mark().line + 1; }

std::vector<double> numbers(const YAML::Node& n, const std::string& src, const std::string& field) {
  if (!n.IsSequence()) throw InputError(src, line_of(n), field, "expected a list of numbers");
  std::vector<double> v;
  for (size_t i = 0; i < n.size(); ++i) {
    try {
      v.push_back(n[i].as<double>());
    } catch (const YAML::Exception&) {
      throw InputError(src, line_of(n[i]), field, "not a number", n[i].Scalar());
    }
    if (!std::isfinite(v.back())) throw InputError(src, line_of(n[i]), field, "not finite", n[i].Scalar());
  }
  return v;
}

Iso3 pose_of(const YAML::Node& n, const std::string& src, const std::string& field) {
  auto v = numbers(n, src, field);
  if (v.size() != 6) throw InputError(src, line_of(n), field, "expected [x, y, z, roll, pitch, yaw] (m, rad)");
  for (int i = 0; i < 3; ++i)
    if (std::abs(v[i]) > 100) throw InputError(src, line_of(n), field, "position beyond 100 m: units must be metres");
  return make_transform(Vec3(v[0], v[1], v[2]), Vec3(v[3], v[4], v[5]));
}

bool flag(const YAML::Node& obj, const char* key, bool def, const std::string& src, const std::string& field) {
  if (!obj[key]) return def;
  try {
    return obj[key].as<bool>();
  } catch (const YAML::Exception&) {
    throw InputError(src, line_of(obj[key]), field + "." + key, "expected true or false", obj[key].Scalar());
  }
}

}  // namespace

Environment Environment::from_yaml_file(const std::string& path) {
  return from_yaml_string(read_text_file(path), path, fs::path(path).parent_path().string());
}

Environment Environment::from_yaml_string(const std::string& text, const std::string& src,
                                          const std::string& base_dir) {
  YAML::Node root = parse_yaml(text, src);
  // yaml-cpp exceptions (a scalar where a mapping is expected...) -> InputError with file:line:key
  return read_yaml_checked(root, src, [&]() -> Environment {
    Environment env;
    env.source = src;
    if (root.IsNull()) return env;
    if (!root.IsMap()) throw InputError(src, 1, "", "expected a mapping with 'objects' and 'studied_object'");
    for (auto it = root.begin(); it != root.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (k != "objects" && k != "studied_object")
        throw InputError(src, line_of(it->first), k, "unknown key (expected objects, studied_object)");
    }
    if (YAML::Node objs = root["objects"]) {
      if (!objs.IsSequence()) throw InputError(src, line_of(objs), "objects", "expected a list");
      for (size_t i = 0; i < objs.size(); ++i) {
        const YAML::Node o = objs[i];
        const std::string f = fmt::format("objects[{}]", i);
        if (!o.IsMap()) throw InputError(src, line_of(o), f, "expected a mapping");
        for (auto it = o.begin(); it != o.end(); ++it) {
          const std::string k = it->first.as<std::string>();
          static const char* known[] = {"name", "type", "pose", "size", "file", "collision", "allowed_base_contact"};
          if (std::find(std::begin(known), std::end(known), k) == std::end(known))
            throw InputError(src, line_of(it->first), f + "." + k, "unknown key");
        }
        CellObject c;
        c.source_line = line_of(o);
        c.name = o["name"] ? o["name"].as<std::string>() : fmt::format("object{}", i);
        if (!o["type"]) throw InputError(src, line_of(o), f + ".type", "missing (box, sphere, cylinder, mesh, border)");
        const std::string t = o["type"].as<std::string>();
        if (t == "box")
          c.type = CellObject::Type::Box;
        else if (t == "sphere")
          c.type = CellObject::Type::Sphere;
        else if (t == "cylinder")
          c.type = CellObject::Type::Cylinder;
        else if (t == "mesh")
          c.type = CellObject::Type::Mesh;
        else if (t == "border")
          c.type = CellObject::Type::Border;
        else
          throw InputError(src, line_of(o["type"]), f + ".type",
                           "unknown object type (box, sphere, cylinder, mesh, border)", t);
        if (!o["pose"]) throw InputError(src, line_of(o), f + ".pose", "missing [x, y, z, roll, pitch, yaw]");
        c.pose = pose_of(o["pose"], src, f + ".pose");
        std::vector<double> sz;
        if (o["size"]) sz = numbers(o["size"], src, f + ".size");
        const int need = c.type == CellObject::Type::Box        ? 3
                         : c.type == CellObject::Type::Sphere   ? 1
                         : c.type == CellObject::Type::Cylinder ? 2
                                                                : 0;
        if (need > 0 && int(sz.size()) != need)
          throw InputError(src, o["size"] ? line_of(o["size"]) : line_of(o), f + ".size",
                           fmt::format("a {} needs {} size value(s)", t, need));
        for (double s : sz)
          if (!(s > 0))
            throw InputError(src, line_of(o["size"]), f + ".size", "sizes must be positive (m)", fmt::format("{}", s));
        for (size_t k = 0; k < sz.size() && k < 3; ++k) c.size[k] = sz[k];
        if (c.type == CellObject::Type::Mesh) {
          if (!o["file"]) throw InputError(src, line_of(o), f + ".file", "a mesh object needs a file");
          fs::path p = o["file"].as<std::string>();
          if (p.is_relative()) p = fs::path(base_dir) / p;
          c.file = p.string();
          try {
            c.mesh = load_mesh(c.file, f + ".file");
          } catch (const InputError& e) {
            throw InputError(src, line_of(o["file"]), f + ".file", e.message(), c.file);
          }
          Vec3 scale = Vec3::Ones();
          if (sz.size() == 1)
            scale.setConstant(sz[0]);
          else if (sz.size() == 3)
            scale = Vec3(sz[0], sz[1], sz[2]);
          else if (!sz.empty())
            throw InputError(src, line_of(o["size"]), f + ".size", "mesh scale is [s] or [sx, sy, sz]");
          for (auto& v : c.mesh.vertices_m) v = v.cwiseProduct(scale);
          c.size = scale;
        }
        c.collision = flag(o, "collision", true, src, f);
        c.allowed_base_contact = flag(o, "allowed_base_contact", false, src, f);
        env.objects.push_back(std::move(c));
      }
    }
    if (YAML::Node s = root["studied_object"]) {
      if (!s["pose"]) throw InputError(src, line_of(s), "studied_object.pose", "missing");
      env.studied.pose = pose_of(s["pose"], src, "studied_object.pose");
      if (s["size"]) {
        auto sz = numbers(s["size"], src, "studied_object.size");
        if (sz.size() == 1) sz = {sz[0], sz[0], sz[0]};
        if (sz.size() != 3)
          throw InputError(src, line_of(s["size"]), "studied_object.size", "expected [sx, sy, sz] or [d]");
        for (double v : sz)
          if (!(v > 0)) throw InputError(src, line_of(s["size"]), "studied_object.size", "sizes must be positive");
        env.studied.size = Vec3(sz[0], sz[1], sz[2]);
      }
      env.studied.defined = true;
    }
    return env;
  });
}

}  // namespace metrobot::plan
