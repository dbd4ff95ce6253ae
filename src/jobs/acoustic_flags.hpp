#pragma once
// The acoustics, signal and pipelines libraries name the fields of their
// option structs in InputErrors; the acoustic commands' users know the flags.
// One table from field to flag, applied where a job calls a library.
#include <map>
#include <string>
#include <utility>

#include "metrobot/core/error.hpp"

namespace metrobot::jobs::acoustic_flags {

inline const std::map<std::string, std::string>& table() {
  static const std::map<std::string, std::string> t = {{"method", "--method"},
                                                       {"mesh_path", "--mesh"},
                                                       {"match_tolerance_m", "--match-tolerance"},
                                                       {"geometry", "--geometry"},
                                                       {"elements", "--elements"},
                                                       {"eta", "--eta"},
                                                       {"tikhonov_lambda", "--tikhonov"},
                                                       {"quadrature_tolerance", "--quadrature-tolerance"},
                                                       {"gmres_tolerance", "--gmres-tolerance"},
                                                       {"lu_max_unknowns", "--lu-max-unknowns"},
                                                       {"threads", "--threads"},
                                                       {"order", "--order"},
                                                       {"retraction", "--retraction"},
                                                       {"source_radius_m", "--source-radius"},
                                                       {"center_m", "--center"},
                                                       {"regularisation", "--regularisation"},
                                                       {"sound_speed_m_s", "--sound-speed"},
                                                       {"density_kg_m3", "--density"},
                                                       {"sigma_position_m", "--sigma-position"},
                                                       {"sigma_measure", "--sigma-measure"},
                                                       {"biased_phase_sigma_rad", "--biased-phase-sigma"},
                                                       {"diameter_m", "--diameter"},
                                                       {"target_edge_m", "--resolution"},
                                                       {"distance_m", "--distance"},
                                                       {"smoothing_iterations", "--smoothing"},
                                                       {"tolerance_m", "--tolerance"},
                                                       {"circle_radius_m", "--circle-radius"},
                                                       {"circle_points", "--circle-points"},
                                                       {"source", "--source"},
                                                       {"frequencies", "--frequencies"},
                                                       {"output_path", "--output"}};
  return t;
}

/// The error with its field replaced by the flag (unchanged when the field has none).
inline InputError flagged(const InputError& e) {
  const auto it = table().find(e.field());
  if (it == table().end()) return e;
  return InputError(e.file(), e.line(), it->second, e.message(), e.value());
}

/// Runs f(); an InputError from it is rethrown naming the flag.
template <class F>
decltype(auto) run(F&& f) {
  try {
    return std::forward<F>(f)();
  } catch (const InputError& e) {
    throw flagged(e);
  }
}

}  // namespace metrobot::jobs::acoustic_flags
