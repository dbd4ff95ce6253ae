#include "metrobot/pipelines/calibration_simulate.hpp"

#include <fmt/format.h>

namespace metrobot::pipelines {

SimulateSummary simulate_tracker(const KinematicChain& chain, const std::vector<Vec3>& markers,
                                 const std::vector<Eigen::VectorXd>& qcal, const std::vector<Eigen::VectorXd>& qval,
                                 const calib::SimulationOptions& options, Rng& rng,
                                 const calib::JointCompliance& compliance) {
  SimulateSummary s;
  s.truth = calib::make_true_robot(chain, markers, options, rng);
  s.truth.compliance = compliance;
  s.calibration = calib::simulate_measurements(s.truth, qcal, options, rng, &s.calibration_truth);
  s.validation = calib::simulate_measurements(s.truth, qval, options, rng, &s.validation_truth);
  return s;
}

nlohmann::json SimulateSummary::to_json() const {
  return {{"seed", seed},
          {"calibration_configs", calibration.size()},
          {"validation_configs", validation.size()},
          {"compliance", truth.compliance.enabled()},
          {"output", output}};
}

std::string SimulateSummary::brief_report() const {
  std::string c;
  if (truth.compliance.enabled()) {
    c = fmt::format(
        "the true arm is compliant (joint stiffness {:.3g}..{:.3g} N m/rad, tool load {:g} kg; truth.json)\n",
        truth.compliance.stiffness.minCoeff(), truth.compliance.stiffness.maxCoeff(), truth.compliance.tool.mass_kg);
  }
  return c + fmt::format(
                 "simulated {} calibration and {} validation configurations (seed {}); wrote {}/{{calibration.csv, "
                 "validation.csv, calibration_truth.csv, validation_truth.csv, truth.json}}\n",
                 calibration.size(), validation.size(), seed, output);
}

}  // namespace metrobot::pipelines
