#pragma once
// Error tiers (see docs/ARCHITECTURE.md):
//  - InputError: bad user input (file, line, field, offending value). The CLI
//    turns it into a one-line message and exit status 2. Libraries name the
//    struct field; only jobs translate it into a flag or a YAML key:line.
//  - MB_EXPECT: a caller broke a function's precondition ("3 clouds but 2
//    poses": the calling code is wrong, not the user's file). Throws
//    UsageError (a std::logic_error); the CLI reports an internal error, exit 1.
//  - MB_DEMAND: a broken internal invariant; aborts with file:line.
//  - MB_ASSERT: MB_DEMAND in debug builds only, for hot loops; nothing in release.
//  - numeric kernels return status values and never throw.
#include <stdexcept>
#include <string>

namespace metrobot {

/// Bad user input. `file` may be empty (e.g. a command-line flag), `line` is
/// 1-based or 0 when not applicable, `field` names the offending column, key
/// or flag, `value` is the offending text.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, int line, std::string field, std::string message, std::string value = {});
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& field() const { return field_; }
  const std::string& value() const { return value_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_, field_, message_, value_;
  int line_;
};

/// A caller broke a precondition of a library function (thrown by MB_EXPECT).
class UsageError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] void expect_failed(const char* expr, const char* file, int line, const std::string& msg);
[[noreturn]] void demand_failed(const char* expr, const char* file, int line, const std::string& msg);

}  // namespace metrobot

#define MB_DEMAND(cond, msg)                                                  \
  do {                                                                        \
    if (!(cond)) ::metrobot::demand_failed(#cond, __FILE__, __LINE__, (msg)); \
  } while (0)

#define MB_EXPECT(cond, msg)                                                  \
  do {                                                                        \
    if (!(cond)) ::metrobot::expect_failed(#cond, __FILE__, __LINE__, (msg)); \
  } while (0)

#ifdef NDEBUG
#define MB_ASSERT(cond) \
  do {                  \
  } while (0)
#else
#define MB_ASSERT(cond) MB_DEMAND(cond, "debug assertion")
#endif
