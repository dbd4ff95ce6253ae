#include "metrobot/core/robust_loss.hpp"

#include "metrobot/core/error.hpp"
#include "metrobot/core/suggest.hpp"

namespace metrobot {

const char* to_string(RobustLoss l) {
  for (const auto& [v, n] : config::EnumNames<RobustLoss>::names)
    if (v == l) return n;
  return "unknown";
}

std::vector<std::string> robust_loss_names() {
  std::vector<std::string> out;
  for (const auto& [v, n] : config::EnumNames<RobustLoss>::names) out.push_back(n);
  return out;
}

RobustLoss robust_loss_from_string(const std::string& name, const std::string& field) {
  for (const auto& [v, n] : config::EnumNames<RobustLoss>::names)
    if (name == n) return v;
  throw InputError("", 0, field,
                   "unknown robust loss (expected " + config::enum_name_list<RobustLoss>() + ")" +
                       did_you_mean(name, robust_loss_names()),
                   name);
}

}  // namespace metrobot
