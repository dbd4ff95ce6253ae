#include <gtest/gtest.h>

#include <filesystem>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"

using namespace metrobot;
namespace fs = std::filesystem;

TEST(Files, AtomicWriteReplacesAndLeavesNoTemp) {
  fs::path d = fs::temp_directory_path() / "metrobot_files_test";
  fs::remove_all(d);
  const std::string p = (d / "sub" / "a.txt").string();
  write_file_atomic(p, "one");
  write_file_atomic(p, "two");
  EXPECT_EQ(read_text_file(p), "two");
  int n = 0;
  for (auto& e : fs::directory_iterator(d / "sub")) (void)e, ++n;
  EXPECT_EQ(n, 1);
  fs::remove_all(d);
}

TEST(Files, MissingFileIsInputErrorNamingIt) {
  try {
    read_text_file("/nonexistent/x.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/x.csv");
  }
}
