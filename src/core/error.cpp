#include "metrobot/core/error.hpp"

#include <cstdio>
#include <cstdlib>

namespace metrobot {
namespace {
std::string compose(const std::string& file, int line, const std::string& field, const std::string& message,
                    const std::string& value) {
  std::string out;
  if (!file.empty()) {
    out += file;
    if (line > 0) out += ":" + std::to_string(line);
    out += ": ";
  }
  if (!field.empty()) out += "field '" + field + "': ";
  out += message;
  if (!value.empty()) out += " (got '" + value + "')";
  return out;
}
}  // namespace

InputError::InputError(std::string file, int line, std::string field, std::string message, std::string value)
    : std::runtime_error(compose(file, line, field, message, value)),
      file_(std::move(file)),
      field_(std::move(field)),
      message_(std::move(message)),
      value_(std::move(value)),
      line_(line) {}

void expect_failed(const char* expr, const char* file, int line, const std::string& msg) {
  // The file name without its directories: the message names the function's source, not this machine.
  std::string f = file;
  if (const auto slash = f.find_last_of('/'); slash != std::string::npos) f = f.substr(slash + 1);
  throw UsageError("precondition violated at " + f + ":" + std::to_string(line) + ": " + msg + " (" + expr + ")");
}

void demand_failed(const char* expr, const char* file, int line, const std::string& msg) {
  std::fprintf(stderr, "metrobot: internal invariant violated at %s:%d: %s (%s)\n", file, line, msg.c_str(), expr);
  std::abort();
}

}  // namespace metrobot
