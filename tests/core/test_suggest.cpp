// "Did you mean ...?" suggestions: distances against hand-computed values.
#include <gtest/gtest.h>

#include "metrobot/core/suggest.hpp"

using namespace metrobot;

TEST(Suggest, EditDistanceMatchesHandCounts) {
  EXPECT_EQ(edit_distance("", ""), 0);
  EXPECT_EQ(edit_distance("abc", ""), 3);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3);  // k->s, e->i, +g
  EXPECT_EQ(edit_distance("pand", "panda"), 1);
  EXPECT_EQ(edit_distance("--robott", "--robot"), 1);
  EXPECT_EQ(edit_distance("flaw", "lawn"), 2);
  EXPECT_EQ(edit_distance("cuont", "count"), 1);  // an adjacent swap is one edit
  EXPECT_EQ(edit_distance("ca", "abc"), 3);       // optimal string alignment, not full Damerau
}

TEST(Suggest, ClosestMatchesArePrefixesOrNearAndNothingFar) {
  const std::vector<std::string> subs = {"select", "simulate", "identify", "compensate"};
  EXPECT_EQ(closest_matches("selec", subs), std::vector<std::string>{"select"});
  EXPECT_EQ(closest_matches("identfy", subs), std::vector<std::string>{"identify"});
  EXPECT_TRUE(closest_matches("scan", subs).empty());
  EXPECT_EQ(did_you_mean("pand", {"panda", "ur10e"}), " (did you mean 'panda'?)");
  EXPECT_EQ(did_you_mean("xyz", {"panda", "ur10e"}), "");
  EXPECT_EQ(did_you_mean("ur10", {"ur10e", "ur10x"}), " (did you mean 'ur10e' or 'ur10x'?)");
}
