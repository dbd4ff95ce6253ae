// What a new user types wrong (issue 17.12): an unknown robot name, a
// mistyped subcommand or flag, -q after the subcommand; and the help that
// names units and exit statuses (17.17).
#include <gtest/gtest.h>

#include <string>

#include <unistd.h>

#include "test_util.hpp"

namespace {
const std::string kData = METROBOT_DATA_DIR;

/// Exit status and everything printed (stdout then stderr).
std::pair<int, std::string> run(const std::string& args) {
  const auto r = testutil::run_cli(args);
  return {r.status, r.out + r.err};
}
}  // namespace

TEST(CliUsability, UnknownRobotNamesTheShippedOnesAndTheClosest) {
  auto [st, out] = run("calibrate select --robot pand --tool-link panda_link8 --markers " + kData +
                       "/tools/markers7.yaml --output /tmp/never_written.csv");
  EXPECT_EQ(st, 2) << out;
  EXPECT_NE(out.find("unknown robot 'pand'"), std::string::npos) << out;
  EXPECT_NE(out.find("did you mean 'panda'"), std::string::npos) << out;
  EXPECT_NE(out.find("shipped: panda, ur10e"), std::string::npos) << out;
  EXPECT_EQ(out.find("METROBOT_DATA_DIR"), std::string::npos) << out;
}

TEST(CliUsability, MistypedSubcommandsAndFlagsGetASuggestion) {
  auto [st, out] = run("calibrate selec");
  EXPECT_EQ(st, 2);
  EXPECT_NE(out.find("did you mean 'select'"), std::string::npos) << out;
  auto [st2, out2] = run("calibrate select --robott panda");
  EXPECT_EQ(st2, 2);
  EXPECT_NE(out2.find("did you mean '--robot'"), std::string::npos) << out2;
  auto [st3, out3] = run("acoustc mesh");
  EXPECT_EQ(st3, 2);
  EXPECT_NE(out3.find("did you mean 'acoustic'"), std::string::npos) << out3;
}

TEST(CliUsability, QuietWorksAfterTheSubcommandToo) {
  // Before: "The following arguments were not expected: -q", exit 2.
  auto [st, out] = run("acoustic mesh sphere --diameter 0.5 --resolution 0.2 --elements P0 --output /tmp/mb_q_" +
                       std::to_string(::getpid()) + ".msh -q");
  EXPECT_EQ(st, 0) << out;
  EXPECT_EQ(out.find("not expected"), std::string::npos) << out;
  auto [st2, out2] = run("calibrate -q selec");
  EXPECT_EQ(out2.find("not expected: -q"), std::string::npos) << out2;
  EXPECT_NE(out2.find("did you mean 'select'"), std::string::npos) << out2;
}

TEST(CliUsability, TopLevelHelpNamesUnitsExitStatusesAndNoPlaceholder) {
  auto [st, out] = run("--help");
  EXPECT_EQ(st, 0);
  EXPECT_EQ(out.find("more capabilities to come"), std::string::npos) << out;
  for (const char* s : {"Units: m, rad", "Exit status", "3 paused", "5 written but unreliable"})
    EXPECT_NE(out.find(s), std::string::npos) << s << " missing in: " << out;
}
