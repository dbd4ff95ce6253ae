#pragma once
// Private to the devices module: typed reading of one `device:` / `driver:`
// section given as JSON (the campaign reader converts the YAML; errors name
// `<prefix>.<key>` and the caller adds the line).
#include <set>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

namespace metrobot::dev::detail {

class JsonSection {
 public:
  /// InputError naming `prefix` when `j` is not an object.
  JsonSection(const nlohmann::json& j, std::string prefix, std::string source);
  void get(const std::string& key, double& out);         ///< finite number
  void get(const std::string& key, unsigned long& out);  ///< non-negative integer
  void get(const std::string& key, int& out);
  void get(const std::string& key, bool& out);
  void get(const std::string& key, std::string& out);  ///< a number is taken as its text (`frequencies: 1000`)
  /// [x, y, z, roll, pitch, yaw] (m, rad) -> transform.
  void get_pose(const std::string& key, Eigen::Isometry3d& out);
  bool has(const std::string& key) const { return j_.contains(key); }
  /// InputError naming the first key that no get() asked for, listing the
  /// accepted keys of `what` (with did-you-mean). "type" is always accepted.
  void check_unknown(const std::string& what) const;
  std::string field(const std::string& key) const { return prefix_ + "." + key; }
  const std::string& source() const { return source_; }

 private:
  const nlohmann::json* find(const std::string& key);
  const nlohmann::json& j_;
  std::string prefix_, source_;
  std::vector<std::string> asked_;
};

/// Range checks of the options' validate(): InputError naming `field`.
void check_probability(double p, const char* field);  ///< in [0, 1)
void check_positive(double x, const char* field);     ///< finite, > 0
void check_nonnegative(double x, const char* field);  ///< finite, >= 0

}  // namespace metrobot::dev::detail
