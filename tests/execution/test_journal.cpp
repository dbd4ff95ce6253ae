// Journal: append/replay round trip, torn-last-line recovery, corruption
// before the last line, durability (event in the file when append returns).
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"
#include "metrobot/execution/journal.hpp"
#include "test_util.hpp"

using namespace metrobot;
using namespace metrobot::exec;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {
void fill(Journal& j, int n) {
  for (int i = 0; i < n; ++i)
    j.append(i % 2 ? "measured" : "reached", i,
             {{"files", json::array({{{"path", "data/wp_" + std::to_string(i)}, {"sha256", std::string(64, 'a')}}})},
              {"x", 0.1 * i}});
}
}  // namespace

TEST(Journal, AppendReplayRoundTrip) {
  const auto dir = testutil::temp_dir("journal");
  {
    Journal j(dir);
    EXPECT_TRUE(j.events().empty());
    j.append("started", -1, {{"pid", 1}});
    fill(j, 5);
  }
  Journal j(dir);
  ASSERT_EQ(j.events().size(), 6u);
  EXPECT_EQ(j.recovered_bytes(), 0);
  EXPECT_EQ(j.events()[0].type, "started");
  EXPECT_EQ(j.events()[0].payload["pid"], 1);
  for (int i = 0; i < 5; ++i) {
    const auto& e = j.events()[i + 1];
    EXPECT_EQ(e.seq, i + 2);
    EXPECT_EQ(e.waypoint, i);
    EXPECT_EQ(e.type, i % 2 ? "measured" : "reached");
    EXPECT_DOUBLE_EQ(e.payload["x"].get<double>(), 0.1 * i);
  }
  // one JSON object per line, each with a checksum field
  const auto lines = testutil::lines_of(testutil::slurp(dir + "/journal.jsonl"));
  ASSERT_EQ(lines.size(), 6u);
  for (const auto& l : lines) {
    const json e = json::parse(l);
    EXPECT_EQ(e["sum"].get<std::string>().size(), 64u);
  }
  fs::remove_all(dir);
}

TEST(Journal, TornLastLineIsTruncatedAway) {
  const auto dir = testutil::temp_dir("journal");
  std::string full;
  {
    Journal j(dir);
    fill(j, 3);
    full = testutil::slurp(j.path());
    JournalEvent e;
    e.seq = 4;
    e.type = "measured";
    e.waypoint = 3;
    e.time = "2026-01-01T00:00:00.000Z";
    const std::string line = Journal::encode(e);
    std::ofstream(j.path(), std::ios::app) << line.substr(0, line.size() / 2);  // crash mid-append
  }
  {
    Journal j(dir);
    EXPECT_EQ(j.events().size(), 3u);
    EXPECT_GT(j.recovered_bytes(), 0);
    EXPECT_EQ(testutil::slurp(j.path()), full);  // the torn bytes are gone from disk
    j.append("measured", 3);
  }
  Journal j(dir);
  ASSERT_EQ(j.events().size(), 4u);
  EXPECT_EQ(j.events()[3].seq, 4);
  EXPECT_EQ(j.recovered_bytes(), 0);
  fs::remove_all(dir);
}

TEST(Journal, BadChecksumOnLastCompleteLineIsTruncated) {
  const auto dir = testutil::temp_dir("journal");
  {
    Journal j(dir);
    fill(j, 3);
  }
  std::string text = testutil::slurp(dir + "/journal.jsonl");
  const size_t last = text.rfind('\n', text.size() - 2) + 1;
  text[last + 20] = text[last + 20] == 'x' ? 'y' : 'x';
  testutil::spit(dir + "/journal.jsonl", text);
  Journal j(dir);
  EXPECT_EQ(j.events().size(), 2u);
  EXPECT_GT(j.recovered_bytes(), 0);
  fs::remove_all(dir);
}

TEST(Journal, CorruptMiddleLineIsAnErrorNamingTheLine) {
  const auto dir = testutil::temp_dir("journal");
  {
    Journal j(dir);
    fill(j, 4);
  }
  auto lines = testutil::lines_of(testutil::slurp(dir + "/journal.jsonl"));
  const size_t pos = lines[1].find("\"type\":\"measured\"");
  ASSERT_NE(pos, std::string::npos);
  lines[1].replace(pos, 17, "\"type\":\"skipped\" ");  // same length, checksum no longer matches
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  testutil::spit(dir + "/journal.jsonl", text);
  try {
    Journal j(dir);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_NE(std::string(e.what()).find("journal.jsonl:2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
  }
  // the file is left untouched for inspection
  EXPECT_EQ(testutil::slurp(dir + "/journal.jsonl"), text);
  fs::remove_all(dir);
}

TEST(Journal, EventIsInTheFileWhenAppendReturns) {
  const auto dir = testutil::temp_dir("journal");
  {
    Journal j(dir);
    for (int i = 0; i < 20; ++i) {
      j.append("reached", i);
      // an independent reader sees it at once: nothing is buffered in user space
      const auto lines = testutil::lines_of(testutil::slurp(j.path()));
      ASSERT_EQ(lines.size(), size_t(i + 1));
      EXPECT_EQ(json::parse(lines.back())["waypoint"], i);
    }
  }
  // a process that dies (no destructors, no flush) right after append returns
  // leaves the event complete in the journal
  pid_t pid = ::fork();
  if (pid == 0) {
    Journal j(dir);
    j.append("measured", 99, {{"files", json::array()}});
    ::_exit(0);
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  const auto events = Journal::read(dir);
  ASSERT_EQ(events.size(), 21u);
  EXPECT_EQ(events.back().type, "measured");
  EXPECT_EQ(events.back().waypoint, 99);
  fs::remove_all(dir);
}

TEST(Journal, ReplayRebuildsTheCampaignState) {
  std::vector<JournalEvent> ev;
  auto add = [&](std::string type, int w, json p = json::object()) {
    JournalEvent e;
    e.seq = long(ev.size()) + 1;
    e.type = std::move(type);
    e.waypoint = w;
    e.payload = std::move(p);
    ev.push_back(e);
  };
  add("started", -1);
  add("reached", 0);
  add("measured", 0, {{"files", json::array({{{"path", "data/wp_00000.json"}, {"sha256", "ab"}}})}});
  add("skipped", 1, {{"reason", "limits"}});
  add("failed", 2, {{"reason", "measure: timeout"}});
  add("reached", 3);  // crash before measured: still pending
  add("failed", 4, {{"reason", "move: protective stop"}});
  add("measured", 4, {{"files", json::array()}});  // a later retry succeeded
  const auto s = replay(ev, {0, 1, 2, 3, 4, 5});
  EXPECT_EQ(s.total, 6);
  ASSERT_EQ(s.measured.size(), 2u);
  EXPECT_EQ(s.measured[0].waypoint, 0);
  EXPECT_EQ(s.measured[0].files[0].first, "data/wp_00000.json");
  EXPECT_EQ(s.measured[1].waypoint, 4);
  ASSERT_EQ(s.skipped.size(), 1u);
  EXPECT_EQ(s.skipped[0].second, "limits");
  ASSERT_EQ(s.failed.size(), 1u);
  EXPECT_EQ(s.failed[0].first, 2);
  EXPECT_EQ(s.pending, (std::vector<int>{3, 5}));
  const auto j = s.to_json();
  EXPECT_EQ(j.dump().substr(0, 10), "{\"total\":6");
  EXPECT_EQ(j["failed"][0]["reason"], "measure: timeout");
}

TEST(Journal, OneProcessPerCampaign) {
  const auto dir = testutil::temp_dir("journal");
  {
    Journal a(dir);
    EXPECT_THROW(Journal b(dir), InputError);
    a.append("started", -1);  // the holder is unaffected
  }
  Journal c(dir);  // released on close
  EXPECT_EQ(c.events().size(), 1u);
  fs::remove_all(dir);
}
