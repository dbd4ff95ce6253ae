#include "metrobot/core/config_archive.hpp"

#include "metrobot/core/suggest.hpp"

namespace metrobot::config {

namespace detail {
std::string format_scalar(double x) { return fmt::format("{}", x); }
}  // namespace detail

YamlReader::YamlReader(YAML::Node root, std::string path) : path_(std::move(path)) {
  if (root && root.IsNull()) root = YAML::Node();
  frames_.push_back(Frame{root, "", {}});
}

std::string YamlReader::qualified(const char* key) const {
  const std::string& p = frames_.back().prefix;
  return p.empty() ? std::string(key) : p + "." + key;
}

void YamlReader::check_unknown(const Frame& f) const {
  if (!f.node || !f.node.IsMap()) return;
  for (auto it = f.node.begin(); it != f.node.end(); ++it) {
    const std::string k = it->first.as<std::string>();
    if (f.declared.count(k)) continue;
    const std::vector<std::string> known(f.declared.begin(), f.declared.end());
    throw InputError(path_, it->first.Mark().line + 1, f.prefix.empty() ? k : f.prefix + "." + k,
                     "unknown key" + did_you_mean(k, known));
  }
}

void YamlReader::finish() { check_unknown(frames_.front()); }

void YamlReader::wrong_type(const YAML::Node& n, const std::string& field, const char* expected) const {
  std::string found = n.IsScalar() ? n.Scalar() : n.IsSequence() ? "a list" : n.IsMap() ? "a mapping" : "nothing";
  throw InputError(path_, n.Mark().line + 1, field, std::string("wrong type (expected a ") + expected + ")", found);
}

YamlWriter::YamlWriter() { out_ << YAML::BeginMap; }

std::string YamlWriter::str() {
  if (!closed_) {
    out_ << YAML::EndMap;
    closed_ = true;
  }
  return std::string(out_.c_str()) + "\n";
}

std::string KeyLister::qualified(const char* key) const {
  std::string s;
  for (const auto& p : prefix_) s += p + ".";
  return s + key;
}

}  // namespace metrobot::config
