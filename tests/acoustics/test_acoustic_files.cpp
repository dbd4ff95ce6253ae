// Measurement / target CSV files and frequency lists.
#include <gtest/gtest.h>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/core/error.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;

namespace {
void expect_error(const std::string& text, int line, const std::string& field) {
  try {
    parse_measurements_csv(text, "m.csv");
    FAIL() << text;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "m.csv") << e.what();
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
  }
}
}  // namespace

TEST(AcousticCsv, RoundTripWithExactHeader) {
  std::vector<PressureSample> s = {{Vec3(0.1, -0.2, 0.3), 500, cd(1e-3, -2.5e-4)},
                                   {Vec3(1.0 / 3, 0, 0), 1000, cd(-0.1, 0.7)}};
  const std::string text = format_measurements_csv(s);
  EXPECT_EQ(text.substr(0, text.find('\n')), "x,y,z,frequency,re,im");
  EXPECT_EQ(text.find('#'), std::string::npos);
  const auto r = parse_measurements_csv(text, "m.csv");
  ASSERT_EQ(r.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(r[i].x_m, s[i].x_m);
    EXPECT_EQ(r[i].frequency_hz, s[i].frequency_hz);
    EXPECT_EQ(r[i].pressure_pa, s[i].pressure_pa);
  }
  const auto t = parse_targets_csv(format_targets_csv({Vec3(1, 2, 3)}), "t.csv");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0], Vec3(1, 2, 3));
  EXPECT_EQ(sidecar_path("out/m.csv"), "out/m.json");
  EXPECT_EQ(sidecar_path("m.dat"), "m.dat.json");
}

TEST(AcousticCsv, BadRowsNameFileLineAndField) {
  const std::string h = "x,y,z,frequency,re,im\n";
  expect_error(h + "0,0,0,100,1,0\n0,0,0,100,nan,0\n", 3, "re");
  expect_error(h + "0,0,0,100,1,\n", 2, "im");
  expect_error(h + "0,0,0,0,1,0\n", 2, "frequency");
  expect_error(h + "0,0,0,100,1,0\n0,0,0,-5,1,0\n", 3, "frequency");
  expect_error(h + "0,,0,100,1,0\n", 2, "y");
  expect_error("x,y,z,frequency,re\n0,0,0,100,1\n", 1, "im");  // missing column (header line)
  EXPECT_THROW(parse_targets_csv("x,y\n1,2\n", "t.csv"), InputError);
  EXPECT_THROW(parse_targets_csv("x,y,z\n1,nan,2\n", "t.csv"), InputError);
}

TEST(AcousticCsv, FrequencyLists) {
  EXPECT_EQ(parse_frequency_list("500,1000"), (std::vector<double>{500, 1000}));
  EXPECT_EQ(parse_frequency_list("100:100:1000").size(), 10u);
  EXPECT_DOUBLE_EQ(parse_frequency_list("100:100:1000").back(), 1000);
  EXPECT_EQ(parse_frequency_list("0.1:0.1:0.3").size(), 3u);
  EXPECT_EQ(parse_frequency_list("50,100:50:200"), (std::vector<double>{50, 100, 150, 200}));
  for (const std::string bad : {"", "0", "-5", "abc", "100:0:200", "200:10:100", "1:2", "100,", "nan"})
    EXPECT_THROW(parse_frequency_list(bad), InputError) << bad;
  EXPECT_EQ(parse_point("1,2,3", "--center"), Vec3(1, 2, 3));
  EXPECT_THROW(parse_point("1,2", "--center"), InputError);
}
