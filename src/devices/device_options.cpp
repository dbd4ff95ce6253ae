#include "device_options.hpp"

#include <cmath>

#include <fmt/format.h>

namespace metrobot::dev::detail {

void check_probability(double p, const char* field) {
  if (!(p >= 0 && p < 1)) throw InputError("", 0, field, "must be in [0, 1)", fmt::format("{}", p));
}
void check_positive(double x, const char* field) {
  if (!(x > 0) || !std::isfinite(x)) throw InputError("", 0, field, "must be positive", fmt::format("{}", x));
}
void check_nonnegative(double x, const char* field) {
  if (!(x >= 0) || !std::isfinite(x)) throw InputError("", 0, field, "must be >= 0", fmt::format("{}", x));
}

std::string frequency_text(const std::vector<double>& hz) {
  std::string s;
  for (double x : hz) {
    if (!s.empty()) s += ',';
    s += config::format_value(x);
  }
  return s;
}

}  // namespace metrobot::dev::detail
