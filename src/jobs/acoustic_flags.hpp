#pragma once
// The acoustics, signal and pipelines libraries name the fields of their
// option structs in InputErrors (and in messages, in backquotes); the
// acoustic commands' users know the flags. One table from field to flag,
// applied where a job calls a library.
#include <string>
#include <utility>

#include "metrobot/jobs/common.hpp"

namespace metrobot::jobs::acoustic_flags {

inline const FlagNames& table() {
  static const FlagNames t = {{"method", "--method"},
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
                              {"output_path", "--output"},
                              {"incident", "--incident"},
                              {"coupling", "--coupling"},
                              {"compression_tolerance", "--compression-tolerance"}};
  return t;
}

/// `text` with the fields the libraries name in backquotes (`geometry`) as flags (--geometry).
inline std::string words(std::string text) {
  for (const auto& [field, flag] : table())
    for (size_t at; (at = text.find('`' + field + '`')) != std::string::npos;) text.replace(at, field.size() + 2, flag);
  return text;
}

/// Runs f(); an InputError from it is rethrown naming the flag, in the flags' words.
template <class F>
decltype(auto) run(F&& f) {
  try {
    return with_flag_names(std::forward<F>(f), table());
  } catch (const InputError& e) {
    throw InputError(e.file(), e.line(), e.field(), words(e.message()), e.value());
  }
}

}  // namespace metrobot::jobs::acoustic_flags
