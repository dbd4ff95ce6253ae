#pragma once
// `metrobot characterize CONFIG --output DIR` (pipelines/characterize.hpp):
// the configuration's shipped names and defaults resolved, each set-up's
// microphone campaign run as `campaign run` runs one.
#include <atomic>
#include <string>

#include "metrobot/pipelines/characterize.hpp"

namespace metrobot::jobs {

pipelines::CharacterizeSummary characterize(const std::string& config_path, const std::string& output,
                                            const std::atomic<bool>* stop = nullptr);

}  // namespace metrobot::jobs
