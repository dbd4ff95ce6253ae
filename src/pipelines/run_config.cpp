#include "metrobot/pipelines/run_config.hpp"

#include "metrobot/core/error.hpp"

namespace metrobot::pipelines {

void RunConfig::validate() const {
  if (candidates < 10) throw InputError("", 0, "calibration.candidates", "must be at least 10");
  if (select < 1 || select > candidates)
    throw InputError("", 0, "calibration.select", "must be between 1 and calibration.candidates");
  if (validation < 1) throw InputError("", 0, "calibration.validation", "must be at least 1");
  for (int b : budgets)
    if (b < 1 || b > candidates)
      throw InputError("", 0, "calibration.budgets", "each budget must be in [1, candidates]");
  if (random_draws < 1) throw InputError("", 0, "calibration.random_draws", "must be at least 1");
  simulation.validate();
  sampling.validate();
  identify.validate();
}

}  // namespace metrobot::pipelines
