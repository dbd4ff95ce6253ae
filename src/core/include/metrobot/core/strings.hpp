#pragma once
// Small string helpers shared by the readers (ASCII only, no locale).
#include <string>
#include <string_view>

namespace metrobot {

/// `s` without leading and trailing spaces, tabs and carriage returns.
std::string trim(std::string_view s);
/// ASCII lower case (other bytes unchanged).
std::string lower(std::string_view s);
/// Extension of the path's last component, lower case, with its dot
/// (".ply"); empty when the file name has none ("dir.d/file" -> "").
std::string lower_extension(std::string_view path);

}  // namespace metrobot
