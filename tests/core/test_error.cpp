// Error tiers (core/error.hpp): the caller-misuse tier and the debug-only assert.
#include <cmath>

#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"

namespace metrobot {
namespace {
int checked_sqrt_calls = 0;
double checked_sqrt(double x) {
  MB_EXPECT(x >= 0, "negative argument");
  return std::sqrt(x);
}
}  // namespace

TEST(ErrorTiers, ExpectThrowsAUsageErrorNamingTheSourceNotAnInputError) {
  EXPECT_DOUBLE_EQ(checked_sqrt(4), 2);
  try {
    (void)checked_sqrt(-1);
    FAIL();
  } catch (const InputError&) {
    FAIL() << "a caller's mistake is not the user's input";
  } catch (const std::logic_error& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("test_error.cpp:"), std::string::npos) << w;
    EXPECT_NE(w.find("negative argument"), std::string::npos) << w;
    EXPECT_EQ(w.find("/tests/"), std::string::npos) << "no directories of this machine: " << w;
  }
}

TEST(ErrorTiers, AssertIsCompiledOutOfReleaseBuilds) {
  MB_ASSERT(++checked_sqrt_calls > 0);
#ifdef NDEBUG
  EXPECT_EQ(checked_sqrt_calls, 0);
#else
  EXPECT_EQ(checked_sqrt_calls, 1);
#endif
}
}  // namespace metrobot
