#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "metrobot/core/geometry.hpp"
#include "metrobot/core/rotation.hpp"
#include "metrobot/core/strings.hpp"
#include "metrobot/core/timing.hpp"

using namespace metrobot;

TEST(Strings, TrimRemovesSpacesTabsAndCarriageReturnsAtTheEndsOnly) {
  EXPECT_EQ(trim(""), "");
  EXPECT_EQ(trim(" \t\r \r"), "");
  EXPECT_EQ(trim("x"), "x");
  EXPECT_EQ(trim("  a b\t c \r"), "a b\t c");
  EXPECT_EQ(trim("\tvalue\r"), "value");
  EXPECT_EQ(trim("\nkept\n"), "\nkept\n");                        // line breaks are the caller's
  EXPECT_EQ(trim(std::string_view("  ab  ").substr(1, 2)), "a");  // a view, not a whole string
}

TEST(Strings, LowerChangesAsciiLettersOnly) {
  EXPECT_EQ(lower(""), "");
  EXPECT_EQ(lower("MonoPole-2_X"), "monopole-2_x");
  EXPECT_EQ(lower("NaN"), "nan");
  EXPECT_EQ(lower("\xC3\x84Z"), "\xC3\x84z");  // UTF-8 'Ä' untouched
  EXPECT_EQ(lower("@[`{"), "@[`{");            // the neighbours of A-Z and a-z
}

TEST(Strings, LowerExtensionLooksAtTheLastPathComponent) {
  EXPECT_EQ(lower_extension("mesh.PLY"), ".ply");
  EXPECT_EQ(lower_extension("/a/b.c/part.Mesh"), ".mesh");
  EXPECT_EQ(lower_extension("archive.tar.GZ"), ".gz");
  EXPECT_EQ(lower_extension("dir.ply/file"), "");
  EXPECT_EQ(lower_extension("noext"), "");
  EXPECT_EQ(lower_extension("trailing."), ".");
}

TEST(Geometry, IsRotationAcceptsProperRotationsOnly) {
  Rng rng(11);
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(is_rotation(random_rotation(rng)));
  Mat3 R = random_rotation(rng);
  EXPECT_FALSE(is_rotation(-R));  // det -1: a reflection
  EXPECT_FALSE(is_rotation(1.001 * R));
  EXPECT_NEAR(orthonormality_error(1.001 * R), 0.002001 * std::sqrt(3.0), 1e-9);  // |(k^2 - 1) I|_F
  EXPECT_TRUE(is_rotation(1.0000001 * R));                                        // within the default 1e-6
  R(0, 0) = NAN;
  EXPECT_FALSE(is_rotation(R));
}

TEST(Timing, SecondsSinceMeasuresTheSteadyClock) {
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double s = seconds_since(t0);
  EXPECT_GE(s, 0.020);
  EXPECT_LT(s, 5.0);
}
