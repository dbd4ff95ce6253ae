#include <gtest/gtest.h>

#include <cmath>

#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"

using namespace metrobot;

TEST(Csv, ParsesNumbersNanAndEmptyCells) {
  auto t = parse_csv("# comment\na,b,c\n1,2.5,-3e-2\nnan,,4\n", "mem.csv");
  ASSERT_EQ(t.header.size(), 3u);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(t.rows[0][1], 2.5);
  EXPECT_DOUBLE_EQ(t.rows[0][2], -0.03);
  EXPECT_TRUE(std::isnan(t.rows[1][0]));
  EXPECT_TRUE(std::isnan(t.rows[1][1]));
  EXPECT_EQ(t.line_of_row[1], 4);
}

TEST(Csv, TextInNumberFieldNamesLineAndColumn) {
  try {
    parse_csv("a,b\n1,2\n3,abc\n", "f.csv");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "f.csv");
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.field(), "b");
    EXPECT_EQ(e.value(), "abc");
    EXPECT_NE(std::string(e.what()).find("f.csv:3"), std::string::npos);
  }
}

TEST(Csv, RaggedRowIsAnError) {
  EXPECT_THROW(parse_csv("a,b\n1,2,3\n", "f.csv"), InputError);
  EXPECT_THROW(parse_csv("", "f.csv"), InputError);
  EXPECT_THROW(parse_csv("a,a\n1,2\n", "f.csv"), InputError);
}

TEST(Csv, FormatRoundTripsExactly) {
  std::vector<std::vector<double>> rows = {{0.1, 1.0 / 3.0, NAN}, {-1e-300, 12345.678901234567, 2}};
  auto t = parse_csv(format_csv({"x", "y", "z"}, rows), "rt");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0][1], 1.0 / 3.0);
  EXPECT_EQ(t.rows[1][1], 12345.678901234567);
  EXPECT_TRUE(std::isnan(t.rows[0][2]));
}

// Issue 17.18: written numbers carried float noise (0.14999999999999999,
// 0.00020000000000000001); now the shortest form that reads back exactly.
TEST(Csv, NumbersAreWrittenShortestAndReadBackExactly) {
  const std::string text = format_csv({"a", "b", "c"}, {{0.15, 0.0002, 1.0}, {-2.5e-7, 1.0 / 3.0, NAN}});
  EXPECT_NE(text.find("0.15,0.0002,1\n"), std::string::npos) << text;
  const CsvTable t = parse_csv(text, "mem");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0][0], 0.15);
  EXPECT_EQ(t.rows[0][1], 0.0002);
  EXPECT_EQ(t.rows[1][0], -2.5e-7);
  EXPECT_EQ(t.rows[1][1], 1.0 / 3.0);  // bit-exact round trip
  EXPECT_TRUE(std::isnan(t.rows[1][2]));
}
