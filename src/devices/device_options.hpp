#pragma once
// Private to the devices module: the option sections' reading (one
// `serialize(A&)` per options struct, walked by core/config_json.hpp's
// JsonReader and JsonWriter; the campaign reader hands the `device:` /
// `driver:` section over as JSON, errors name `<prefix>.<key>` and the caller
// adds the line) and the range checks of their validate().
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/core/config_json.hpp"
#include "metrobot/core/error.hpp"

namespace metrobot::dev::detail {

/// Reads options strictly from a section (config::JsonReader): InputError
/// naming `source` and `<prefix>.<key>` (line 0); "type" and `ignored` are
/// the registry's selectors. `what` names the options in the unknown-key message.
template <class O>
O read_options(const nlohmann::json& section, const std::string& prefix, const std::string& source,
               const std::string& what, std::vector<std::string> ignored = {}) {
  try {
    return config::read_json_config<O>(section, prefix, source, what, O{}, std::move(ignored));
  } catch (const InputError& e) {
    if (!e.file().empty()) throw;
    throw InputError(source, e.line(), e.field(), e.message(), e.value());
  }
}

/// Range checks of the options' validate(): InputError naming `field`.
void check_probability(double p, const char* field);  ///< in [0, 1)
void check_positive(double x, const char* field);     ///< finite, > 0
void check_nonnegative(double x, const char* field);  ///< finite, >= 0

/// "500,1000,2000": a `frequencies` key as written back (Hz).
std::string frequency_text(const std::vector<double>& hz);

}  // namespace metrobot::dev::detail
