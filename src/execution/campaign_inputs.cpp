// The input files of a campaign, hashed by content (campaign_store.hpp).
#include <filesystem>
#include <map>
#include <set>

#include <fmt/format.h>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/execution/campaign_store.hpp"

using nlohmann::json;

namespace metrobot::exec {

namespace {

constexpr std::pair<InputKind, const char*> kKindNames[] = {
    {InputKind::Yaml, "yaml"}, {InputKind::Text, "text"}, {InputKind::Binary, "binary"}};

bool valid_utf8(const std::string& s) {
  try {
    (void)json(s).dump();
    return true;
  } catch (const json::exception&) {
    return false;
  }
}

json yaml_data(const std::string& text, const std::string& source) {
  return config::yaml_to_json(parse_yaml(text, source));
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

}  // namespace

json InputFile::to_json() const {
  const char* k = "binary";
  for (const auto& [v, name] : kKindNames)
    if (v == kind) k = name;
  json j = {{"role", role}, {"path", path}, {"kind", k}, {"sha256", sha256}};
  if (text) j["text"] = *text;
  return j;
}

InputFile InputFile::from_json(const json& j) {
  InputFile f;
  f.role = j.at("role").get<std::string>();
  f.path = j.at("path").get<std::string>();
  f.sha256 = j.at("sha256").get<std::string>();
  if (j.contains("text")) f.text = j["text"].get<std::string>();
  if (j.contains("kind")) {
    const std::string k = j["kind"].get<std::string>();
    bool known = false;
    for (const auto& [v, name] : kKindNames)
      if (k == name) f.kind = v, known = true;
    if (!known) throw std::invalid_argument("unknown input kind " + k);
  } else {
    f.kind = f.role == "campaign" || f.role == "cell" ? InputKind::Yaml : f.text ? InputKind::Text : InputKind::Binary;
  }
  return f;
}

InputFile hash_input(const std::string& role, const std::string& path, InputKind kind) {
  InputFile f;
  f.role = role;
  f.path = std::filesystem::absolute(path).lexically_normal().string();
  f.kind = kind;
  const std::string text = read_text_file(path);
  f.sha256 = kind == InputKind::Yaml ? sha256_hex(yaml_data(text, path).dump()) : sha256_hex(text);
  if (kind != InputKind::Binary && valid_utf8(text)) f.text = text;
  return f;
}

std::string inputs_hash(const std::vector<InputFile>& files) {
  std::string all;
  for (const auto& f : files) all += f.role + " " + f.sha256 + "\n";
  return sha256_hex(all);
}

std::vector<InputChange> input_changes(const std::vector<InputFile>& recorded, const std::vector<InputFile>& now) {
  std::vector<InputChange> out;
  std::map<std::string, std::vector<const InputFile*>> a, b;
  std::set<std::string> roles;
  for (const auto& f : recorded) a[f.role].push_back(&f), roles.insert(f.role);
  for (const auto& f : now) b[f.role].push_back(&f), roles.insert(f.role);
  for (const auto& role : roles) {
    const auto &x = a[role], &y = b[role];
    for (size_t i = 0; i < std::max(x.size(), y.size()); ++i) {
      if (i < x.size() && i < y.size() && x[i]->sha256 == y[i]->sha256) continue;
      const std::string path = i < y.size() ? y[i]->path : x[i]->path;
      if (i >= x.size() || i >= y.size()) {
        out.push_back({path, role, fmt::format("{} file {} {}", role, path, i >= x.size() ? "added" : "removed")});
      } else if (x[i]->kind == InputKind::Yaml && x[i]->text && y[i]->text) {
        const auto keys = changed_keys(yaml_data(*x[i]->text, path), yaml_data(*y[i]->text, path));
        std::vector<std::string> named;
        for (const auto& k : keys) named.push_back(k + " changed");
        out.push_back(
            {path, keys.empty() ? role : keys.front(),
             fmt::format("{} file {} changed{}", role, path, named.empty() ? "" : " (" + join(named, ", ") + ")")});
      } else {
        out.push_back({path, role,
                       fmt::format("{} file {} changed (sha256 {} recorded, {} now)", role, path,
                                   x[i]->sha256.substr(0, 12), y[i]->sha256.substr(0, 12))});
      }
    }
  }
  return out;
}

}  // namespace metrobot::exec
