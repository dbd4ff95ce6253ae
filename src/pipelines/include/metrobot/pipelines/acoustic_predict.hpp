#pragma once
// `acoustic predict` as a stage: a prepared FieldReconstructor fitted at every
// frequency of the measurements and evaluated at the targets, with the
// targets where the method is not valid and what the fits say is wrong.
// Units m, Hz, Pa; p(t) = Re{P e^{+i w t}} (acoustics/sources.hpp).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/acoustics/field_reconstructor.hpp"
#include "metrobot/acoustics/measurement_io.hpp"

namespace metrobot::pipelines {

struct FieldPrediction {
  std::vector<acoustics::PressureSample> rows;  ///< target-major: every frequency of a target, then the next
  std::vector<double> frequencies_hz;           ///< ascending
  std::vector<acoustics::FitReport> fits;       ///< one per frequency
  std::vector<nlohmann::json> fit_records;      ///< FieldReconstructor::fit_json per frequency
  std::vector<char> valid;                      ///< per target: valid at every frequency
  std::vector<std::string> issues;              ///< the fits' reliability issues, frequency order
  std::string region;                           ///< the reconstructor's validity_region() after every fit
};
/// Groups `measurements` by frequency (ascending, file order within one),
/// fits `reconstructor` at each and predicts at the targets.
FieldPrediction predict_field(acoustics::FieldReconstructor& reconstructor,
                              const std::vector<acoustics::PressureSample>& measurements,
                              const std::vector<Vec3>& targets_m);

/// The same with the frequencies shared out to the MPI ranks under mpirun
/// (metrobot/core/mpi.hpp; higher frequencies first, they cost more): rank
/// 0 gets what predict_field gives but `fits` (the fit records travel as
/// JSON, their numbers exactly), the other ranks an empty prediction. One
/// process: predict_field.
FieldPrediction predict_field_shared(acoustics::FieldReconstructor& reconstructor,
                                     const std::vector<acoustics::PressureSample>& measurements,
                                     const std::vector<Vec3>& targets_m);

/// Per-target validity in words: which targets (with their line in
/// `targets_file`) lie where the method is not valid (`region`), and the
/// reliability verdict; each issue is also logged as a warning.
struct ValidityVerdict {
  std::vector<bool> targets_valid;
  struct Invalid {
    size_t index = 0;
    int line = 0;
    Vec3 x_m = Vec3::Zero();
  };
  std::vector<Invalid> invalid_targets;
  std::vector<std::string> reliability_issues;  ///< the invalid targets first (if any), then the fits'
  bool reliable() const { return reliability_issues.empty(); }
};
ValidityVerdict validity_verdict(const std::vector<Vec3>& targets_m, const std::vector<int>& target_lines,
                                 const std::string& targets_file, const std::vector<char>& valid,
                                 const std::string& region, std::vector<std::string> issues);

}  // namespace metrobot::pipelines
