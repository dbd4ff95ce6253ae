#pragma once
// The robust loss of a least-squares fit (kinematic identification, hand-eye
// refinement): ρ(s) of each residual block's squared norm s, with scale a.
//   none:   ρ = s
//   huber:  ρ = s for s <= a², 2a√s - a² beyond (linear growth: outliers pull less)
//   cauchy: ρ = a² log(1 + s / a²)
// (Ceres' HuberLoss / CauchyLoss conventions.)
#include <string>
#include <utility>
#include <vector>

#include "metrobot/core/config_archive.hpp"

namespace metrobot {

enum class RobustLoss { None, Huber, Cauchy };

/// "none", "huber", "cauchy".
const char* to_string(RobustLoss l);
/// The names, in declaration order.
std::vector<std::string> robust_loss_names();
/// InputError naming `field` (line 0), listing the names with a did-you-mean,
/// for a name that is not one of them.
RobustLoss robust_loss_from_string(const std::string& name, const std::string& field = "robust_loss");

namespace config {
template <>
struct EnumNames<RobustLoss> {
  static constexpr std::pair<RobustLoss, const char*> names[] = {
      {RobustLoss::None, "none"}, {RobustLoss::Huber, "huber"}, {RobustLoss::Cauchy, "cauchy"}};
};
}  // namespace config

}  // namespace metrobot
