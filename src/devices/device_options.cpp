#include "json_section.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/geometry.hpp"
#include "metrobot/core/suggest.hpp"

namespace metrobot::dev::detail {

using json = nlohmann::json;

void check_probability(double p, const char* field) {
  if (!(p >= 0 && p < 1)) throw InputError("", 0, field, "must be in [0, 1)", fmt::format("{}", p));
}
void check_positive(double x, const char* field) {
  if (!(x > 0) || !std::isfinite(x)) throw InputError("", 0, field, "must be positive", fmt::format("{}", x));
}
void check_nonnegative(double x, const char* field) {
  if (!(x >= 0) || !std::isfinite(x)) throw InputError("", 0, field, "must be >= 0", fmt::format("{}", x));
}

JsonSection::JsonSection(const json& j, std::string prefix, std::string source)
    : j_(j), prefix_(std::move(prefix)), source_(std::move(source)) {
  if (!j_.is_object()) throw InputError(source_, 0, prefix_, "expected a mapping", j_.dump());
}

const json* JsonSection::find(const std::string& key) {
  asked_.push_back(key);
  const auto it = j_.find(key);
  return it == j_.end() ? nullptr : &*it;
}

void JsonSection::get(const std::string& key, double& out) {
  const json* v = find(key);
  if (!v) return;
  if (!v->is_number()) throw InputError(source_, 0, field(key), "wrong type (expected a number)", v->dump());
  out = v->get<double>();
  if (!std::isfinite(out)) throw InputError(source_, 0, field(key), "must be finite", v->dump());
}

void JsonSection::get(const std::string& key, unsigned long& out) {
  const json* v = find(key);
  if (!v) return;
  if (!v->is_number_integer() || v->get<long>() < 0)
    throw InputError(source_, 0, field(key), "wrong type (expected a non-negative integer)", v->dump());
  out = v->get<unsigned long>();
}

void JsonSection::get(const std::string& key, int& out) {
  const json* v = find(key);
  if (!v) return;
  if (!v->is_number_integer()) throw InputError(source_, 0, field(key), "wrong type (expected an integer)", v->dump());
  out = v->get<int>();
}

void JsonSection::get(const std::string& key, bool& out) {
  const json* v = find(key);
  if (!v) return;
  if (!v->is_boolean()) throw InputError(source_, 0, field(key), "wrong type (expected true or false)", v->dump());
  out = v->get<bool>();
}

void JsonSection::get(const std::string& key, std::string& out) {
  const json* v = find(key);
  if (!v) return;
  if (v->is_string())
    out = v->get<std::string>();
  else if (v->is_number())
    out = v->dump();
  else
    throw InputError(source_, 0, field(key), "wrong type (expected a string)", v->dump());
}

void JsonSection::get_pose(const std::string& key, Eigen::Isometry3d& out) {
  const json* v = find(key);
  if (!v) return;
  if (!v->is_array() || v->size() != 6 ||
      !std::all_of(v->begin(), v->end(), [](const json& x) { return x.is_number(); }))
    throw InputError(source_, 0, field(key), "expected [x, y, z, roll, pitch, yaw] (m, rad)", v->dump());
  double a[6];
  for (int i = 0; i < 6; ++i) a[i] = (*v)[i].get<double>();
  if (!std::all_of(a, a + 6, [](double x) { return std::isfinite(x); }))
    throw InputError(source_, 0, field(key), "must be finite", v->dump());
  out = make_transform(Vec3(a[0], a[1], a[2]), Vec3(a[3], a[4], a[5]));
}

void JsonSection::check_unknown(const std::string& what) const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    const std::string& k = it.key();
    if (k == "type" || std::find(asked_.begin(), asked_.end(), k) != asked_.end()) continue;
    std::string list;
    for (const auto& a : asked_) list += (list.empty() ? "" : ", ") + a;
    throw InputError(source_, 0, field(k), "unknown key for " + what + " (" + list + ")" + did_you_mean(k, asked_));
  }
}

}  // namespace metrobot::dev::detail
