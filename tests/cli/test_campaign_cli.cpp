// `metrobot campaign run|resume|status` through the real binary: the SIGKILL
// crash test, SIGINT pause + resume, refusal to resume a changed campaign,
// bad configuration input (exit 2 with file:line and key).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_util.hpp"

using nlohmann::json;
namespace fs = std::filesystem;
using testutil::run_cli;

namespace {

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

/// Independent reading of journal.jsonl: every line a JSON object with
/// consecutive seq numbers.
std::vector<json> journal_events(const std::string& dir) {
  std::vector<json> ev;
  const std::string text = testutil::slurp(dir + "/journal.jsonl");
  EXPECT_TRUE(text.empty() || text.back() == '\n');
  for (const auto& l : testutil::lines_of(text)) {
    ev.push_back(json::parse(l));
    EXPECT_EQ(ev.back()["seq"].get<long>(), long(ev.size()));
  }
  return ev;
}

/// The end-state checks of a finished campaign with `n` measurable waypoints
/// and the ids in `unreachable` skipped.
void check_finished_campaign(const std::string& dir, int total, const std::set<int>& unreachable) {
  const auto ev = journal_events(dir);
  std::map<int, int> measured, skipped;
  std::map<std::string, std::string> journal_files;  // path -> sha256
  for (const auto& e : ev) {
    const int w = e["waypoint"].get<int>();
    if (e["type"] == "measured") {
      ++measured[w];
      for (const auto& f : e["payload"]["files"]) journal_files[f["path"]] = f["sha256"];
    }
    if (e["type"] == "skipped") ++skipped[w];
  }
  for (int w = 0; w < total; ++w) {
    if (unreachable.count(w)) {
      EXPECT_EQ(skipped[w], 1) << "waypoint " << w;
      EXPECT_EQ(measured[w], 0) << "waypoint " << w;
    } else {
      EXPECT_EQ(measured[w], 1) << "waypoint " << w << " must be measured exactly once";
    }
  }
  // every data file matches the journal, nothing partial or unaccounted for
  int n_files = 0;
  for (const auto& f : fs::directory_iterator(dir + "/data")) {
    ++n_files;
    const std::string name = f.path().filename().string();
    EXPECT_EQ(name.rfind("wp_", 0), 0u) << "unexpected file in data/: " << name;
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << "temp file left: " << name;
    const std::string rel = "data/" + name;
    ASSERT_TRUE(journal_files.count(rel)) << rel << " is not in the journal";
    EXPECT_EQ(testutil::sha256sum(f.path().string()), journal_files[rel]) << rel;
    const json content = json::parse(testutil::slurp(f.path().string()));  // complete JSON
    EXPECT_EQ(rel, "data/wp_" + fmt::format("{:05d}", content["waypoint"].get<int>()) + ".json");
  }
  EXPECT_EQ(n_files, total - int(unreachable.size()));
  // status --json agrees with the journal
  const auto st = run_cli({"campaign", "status", "--journal", dir, "--json"});
  ASSERT_EQ(st.status, 0) << st.err;
  const json s = json::parse(st.out);
  EXPECT_EQ(s["total"], total);
  EXPECT_EQ(s["measured"].size(), size_t(total) - unreachable.size());
  EXPECT_EQ(s["skipped"].size(), unreachable.size());
  EXPECT_TRUE(s["failed"].empty());
  EXPECT_TRUE(s["pending"].empty());
  for (const auto& m : s["measured"])
    for (const auto& f : m["files"]) EXPECT_EQ(journal_files[f["path"]], f["sha256"]);
  std::vector<std::string> keys;
  for (auto it = s.begin(); it != s.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys.size(), 5u);
}

}  // namespace

TEST(CampaignCrash, SigkillAtRandomMomentsLosesAndDuplicatesNothing) {
  const double t_start = now_s();
  std::mt19937 rng(20261214);
  std::uniform_real_distribution<double> delay_s(0.0, 0.25);
  int kills = 0, campaigns = 0, processes = 0, torn = 0, temp_removed = 0, remeasured = 0;
  const int n = 14;  // + 1 unreachable inserted after waypoint n/2
  while (kills < 60) {
    ++campaigns;
    const auto base = testutil::temp_dir("crash");
    const std::string cfg = base + "/campaign.yaml", dir = base + "/journal";
    testutil::spit(
        cfg, testutil::campaign_yaml(n, 0.02, ", protective_stop_probability: 0.15", ", failure_probability: 0.15", 1));
    int kills_here = 0;
    while (true) {
      const bool started = fs::exists(dir + "/campaign.json");
      std::vector<std::string> args = started
                                          ? std::vector<std::string>{"-q", "campaign", "resume", "--journal", dir}
                                          : std::vector<std::string>{"-q", "campaign", "run", cfg, "--journal", dir};
      const pid_t pid = testutil::spawn_cli(args, base + "/out", base + "/err");
      ++processes;
      int status = -1;
      if (kills_here < 25) {
        std::this_thread::sleep_for(std::chrono::duration<double>(delay_s(rng)));
        int st = 0;
        if (::waitpid(pid, &st, WNOHANG) == pid) {
          status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        } else {
          ::kill(pid, SIGKILL);
          status = testutil::wait_status(pid);
          if (status == 128 + SIGKILL) ++kills, ++kills_here;
          // SIGKILL cannot tear a write() on Linux (the page cache keeps it
          // whole), but a power cut can: every 4th kill, also leave what one
          // would, a torn journal tail and a partial temp data file.
          if (status == 128 + SIGKILL && kills % 4 == 0 && fs::exists(dir)) {
            std::ofstream(dir + "/journal.jsonl", std::ios::app)
                << R"({"payload":{"files":[{"path":"data/wp_00003.json","sha256":"12)";
            fs::create_directories(dir + "/data");
            testutil::spit(dir + "/data/.wp_00003.json.tmp.99999", "{\"campaign_id\":");
          }
        }
      } else {
        status = testutil::wait_status(pid);
      }
      if (status == 128 + SIGKILL) continue;
      ASSERT_TRUE(status == 0 || status == 4) << "status " << status << ": " << testutil::slurp(base + "/err");
      if (status == 0) break;  // 4: a waypoint failed all its retries; resume retries it
    }
    for (const auto& e : journal_events(dir)) {
      if (e["type"] == "started" || e["type"] == "resumed") {
        torn += e["payload"]["recovered_bytes"].get<long>() > 0;
        temp_removed += e["payload"]["removed_temp_files"].get<int>();
      }
    }
    std::map<int, int> reached;
    for (const auto& e : journal_events(dir))
      if (e["type"] == "reached") ++reached[e["waypoint"].get<int>()];
    for (const auto& [w, c] : reached) remeasured += c > 1;
    check_finished_campaign(dir, n + 1, {n / 2 + 1});
    if (HasFatalFailure()) return;
    fs::remove_all(base);
  }
  const double elapsed = now_s() - t_start;
  std::printf(
      "crash test: %d SIGKILLs over %d campaigns of %d waypoints, %d processes, %d torn journal tails "
      "truncated, %d partial data files removed, %d waypoints re-measured after a kill, %.1f s\n",
      kills, campaigns, n + 1, processes, torn, temp_removed, remeasured, elapsed);
  EXPECT_GE(kills, 50);
  EXPECT_GT(torn, 0);  // the recovery paths ran in the real binary
  EXPECT_GT(temp_removed, 0);
}

// Issue 10.8's acceptance test: SIGKILL at seeded random moments 0.1-2 s
// apart, at least 20 kills, and the same `campaign run CONFIG --journal DIR`
// command every time (a journal holding the same campaign resumes it from the
// stored plan): every waypoint measured exactly once, every file's checksum
// equal to the journal's.
TEST(CampaignCrash, CampaignRunKilledEvery0_1To2sCompletes) {
  std::mt19937 rng(20261217);
  std::uniform_real_distribution<double> delay_s(0.1, 2.0);
  int kills = 0, campaigns = 0, resumed_runs = 0;
  const int n = 16;  // + 1 unreachable after waypoint n/2
  while (kills < 20) {
    ++campaigns;
    const auto base = testutil::temp_dir("crash2");
    const std::string cfg = base + "/campaign.yaml", dir = base + "/journal";
    testutil::spit(
        cfg, testutil::campaign_yaml(n, 0.1, ", protective_stop_probability: 0.1", ", failure_probability: 0.1", 1));
    while (true) {
      const pid_t pid =
          testutil::spawn_cli({"-q", "campaign", "run", cfg, "--journal", dir}, base + "/out", base + "/err");
      const double deadline = now_s() + delay_s(rng);
      int status = -1, st = 0;
      while (now_s() < deadline && status < 0) {
        if (::waitpid(pid, &st, WNOHANG) == pid)
          status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        else
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      if (status < 0) {
        ::kill(pid, SIGKILL);
        status = testutil::wait_status(pid);
        if (status == 128 + SIGKILL) ++kills;
      }
      if (status == 128 + SIGKILL) continue;
      ASSERT_TRUE(status == 0 || status == 4) << "status " << status << ": " << testutil::slurp(base + "/err");
      if (status == 0) break;
    }
    for (const auto& e : journal_events(dir)) resumed_runs += e["type"] == "resumed";
    check_finished_campaign(dir, n + 1, {n / 2 + 1});
    if (HasFatalFailure()) return;
    fs::remove_all(base);
  }
  std::printf(
      "crash test (campaign run every time, kills 0.1-2 s apart): %d SIGKILLs over %d campaigns, %d resumed "
      "runs\n",
      kills, campaigns, resumed_runs);
  EXPECT_GE(kills, 20);
  EXPECT_GT(resumed_runs, 0);  // `campaign run` did resume
}

TEST(CampaignCli, SigintPausesCleanlyAndResumeCompletes) {
  const auto base = testutil::temp_dir("sigint");
  const std::string cfg = base + "/c.yaml", dir = base + "/j";
  testutil::spit(cfg, testutil::campaign_yaml(8, 0.15));
  const pid_t pid = testutil::spawn_cli({"campaign", "run", cfg, "--journal", dir}, base + "/out", base + "/err");
  std::this_thread::sleep_for(std::chrono::milliseconds(900));
  const double t0 = now_s();
  ::kill(pid, SIGINT);
  const int status = testutil::wait_status(pid);
  EXPECT_LT(now_s() - t0, 1.0);  // finishes the current step, does not run on
  EXPECT_EQ(status, 3) << testutil::slurp(base + "/err");
  EXPECT_NE(testutil::slurp(base + "/out").find("campaign resume --journal"), std::string::npos);
  auto ev = journal_events(dir);
  ASSERT_FALSE(ev.empty());
  EXPECT_EQ(ev.back()["type"], "paused");
  // no move or measurement was cut: every `reached` before the pause has its `measured`
  int reached = 0, measured = 0;
  for (const auto& e : ev) reached += e["type"] == "reached", measured += e["type"] == "measured";
  EXPECT_EQ(reached, measured);
  EXPECT_GT(measured, 0);
  EXPECT_LT(measured, 8);
  const auto st = json::parse(run_cli({"campaign", "status", "--journal", dir, "--json"}).out);
  EXPECT_EQ(st["pending"].size(), size_t(8 - measured));
  const auto human = run_cli({"campaign", "status", "--journal", dir});
  EXPECT_NE(human.out.find("paused"), std::string::npos) << human.out;
  const auto r = run_cli({"campaign", "resume", "--journal", dir});
  EXPECT_EQ(r.status, 0) << r.err;
  check_finished_campaign(dir, 8, {});
  fs::remove_all(base);
}

TEST(CampaignCli, ResumeRefusesAChangedDefinitionNamingWhatChanged) {
  const auto base = testutil::temp_dir("hash");
  const std::string cfg = base + "/c.yaml", dir = base + "/j";
  const std::string yaml = testutil::campaign_yaml(3, 0.01);
  testutil::spit(cfg, yaml);
  auto r = run_cli({"campaign", "run", cfg, "--journal", dir});
  ASSERT_EQ(r.status, 0) << r.err;
  // a second run of the same campaign into the same journal resumes it (like
  // `scan run`): nothing left to do, nothing measured twice
  r = run_cli({"campaign", "run", cfg, "--journal", dir});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("holds this campaign"), std::string::npos) << r.err;
  // comments and formatting do not change the definition
  testutil::spit(cfg, "# a comment\n" + yaml);
  r = run_cli({"campaign", "resume", "--journal", dir});
  EXPECT_EQ(r.status, 0) << r.err;
  // a changed waypoint does: refused, naming the file and the key
  std::string changed = yaml;
  changed.replace(changed.find("0.785"), 5, "0.786");
  testutil::spit(cfg, changed);
  r = run_cli({"campaign", "resume", "--journal", dir});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("definition changed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(cfg), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("trajectory.waypoints changed"), std::string::npos) << r.err;
  // `campaign run` with the changed file is refused the same way
  r = run_cli({"campaign", "run", cfg, "--journal", dir});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("trajectory.waypoints changed"), std::string::npos) << r.err;
  // so does an execution option
  std::string opt = yaml;
  opt.replace(opt.find("measure_retries: 3"), 18, "measure_retries: 1");
  testutil::spit(cfg, opt);
  r = run_cli({"campaign", "resume", "--journal", dir});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("execution.measure_retries changed"), std::string::npos) << r.err;
  // the journal is untouched by the refusals
  check_finished_campaign(dir, 3, {});
  // no campaign at all
  r = run_cli({"campaign", "status", "--journal", base + "/nothing"});
  EXPECT_EQ(r.status, 2);
  fs::remove_all(base);
}

// Issue 17.10: the journal folder is self-contained (the campaign, cell and
// URDF texts are in campaign.json): resume works with the configuration and
// the cell deleted, and an edit of the cell alone is refused naming the cell.
// Issue 10.8: resume does not plan again: it follows the stored plan (the
// paths journaled by the resumed run are the stored ones).
TEST(CampaignCli, ResumeIsSelfContainedAndNamesAChangedCell) {
  const auto base = testutil::temp_dir("selfcontained");
  const std::string cfg = base + "/c.yaml", cell = base + "/cell.yaml", dir = base + "/j";
  const std::string cell_yaml =
      "objects:\n  - {name: post, type: box, pose: [-0.8, 0.8, 0.3, 0, 0, 0], size: [0.1, 0.1, 0.6]}\n";
  testutil::spit(cell, cell_yaml);
  std::string yaml = testutil::campaign_yaml(6, 0.15);
  yaml.insert(yaml.find("trajectory:"), "cell: cell.yaml\n");
  testutil::spit(cfg, yaml);
  // start, pause with SIGINT after the first waypoints
  const pid_t pid = testutil::spawn_cli({"campaign", "run", cfg, "--journal", dir}, base + "/out", base + "/err");
  std::this_thread::sleep_for(std::chrono::milliseconds(900));
  ::kill(pid, SIGINT);
  ASSERT_EQ(testutil::wait_status(pid), 3) << testutil::slurp(base + "/err");
  const std::string paused_out = testutil::slurp(base + "/err");
  EXPECT_NE(paused_out.find("paused after"), std::string::npos) << paused_out;  // 17.11: not "done in"
  EXPECT_EQ(paused_out.find("done in"), std::string::npos) << paused_out;
  const json stored = json::parse(testutil::slurp(dir + "/campaign.json"));
  ASSERT_EQ(stored["plan"]["waypoints"].size(), 6u);
  // edit only the cell: refused, naming the cell file (not the campaign file)
  testutil::spit(cell,
                 "objects:\n  - {name: post, type: box, pose: [-0.8, 0.8, 0.3, 0, 0, 0], size: [0.1, 0.1, 0.7]}\n");
  auto r = run_cli({"campaign", "resume", "--journal", dir});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("cell file " + fs::absolute(cell).lexically_normal().string() + " changed"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("campaign file"), std::string::npos) << r.err;
  // delete the configuration and the cell: resume still runs to the end, from campaign.json
  fs::remove(cfg);
  fs::remove(cell);
  r = run_cli({"campaign", "resume", "--journal", dir});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("copy in campaign.json"), std::string::npos) << r.err;
  check_finished_campaign(dir, 6, {});
  // every `planned` event's path has the stored plan's number of points
  for (const auto& e : journal_events(dir)) {
    if (e["type"] != "planned") continue;
    const int w = e["waypoint"].get<int>();
    EXPECT_EQ(e["payload"]["path_points"].get<size_t>(), stored["plan"]["waypoints"][w]["path"].size());
  }
  fs::remove_all(base);
}

// Issue 10.9: a campaign.json missing a key is bad input (exit 2 naming the
// file and the key), not an internal error.
TEST(CampaignCli, CampaignJsonMissingKeysIsExit2) {
  const auto base = testutil::temp_dir("cjson");
  const std::string cfg = base + "/c.yaml", dir = base + "/j";
  testutil::spit(cfg, testutil::campaign_yaml(2, 0.01));
  ASSERT_EQ(run_cli({"campaign", "run", cfg, "--journal", dir}).status, 0);
  const json good = json::parse(testutil::slurp(dir + "/campaign.json"));
  for (const std::string key : {"definition", "plan", "inputs", "format", "definition_hash", "config_text"}) {
    json c = good;
    c.erase(key);
    testutil::spit(dir + "/campaign.json", c.dump());
    for (const std::string cmd : {"resume", "status"}) {
      const auto r = run_cli({"campaign", cmd, "--journal", dir});
      EXPECT_EQ(r.status, 2) << key << " " << cmd << ": " << r.err;
      EXPECT_NE(r.err.find("campaign.json"), std::string::npos) << r.err;
    }
  }
  json c = good;
  c["definition"]["waypoints"][0].erase("id");
  c["definition_hash"] = "x";
  testutil::spit(dir + "/campaign.json", c.dump());
  EXPECT_EQ(run_cli({"campaign", "status", "--journal", dir}).status, 2);
  testutil::spit(dir + "/campaign.json", "[1, 2]");
  EXPECT_EQ(run_cli({"campaign", "status", "--journal", dir}).status, 2);
  fs::remove_all(base);
}

TEST(CampaignCli, BadConfigurationIsExit2WithFileLineAndKey) {
  const auto base = testutil::temp_dir("badcfg");
  const std::string good = testutil::campaign_yaml(3, 0.01);
  struct Case {
    std::string from, to, key;
  };
  const std::vector<Case> cases = {
      {"move_retries: 3", "move_retrys: 3", "execution.move_retrys"},                  // unknown key
      {"move_retries: 3", "move_retries: three", "execution.move_retries"},            // wrong type
      {"settle_time_s: 0.2", "settle_time_s: -0.2", "device.settle_time_s"},           // negative time
      {"seed: 4", "seed: 4, failure_probability: 1.0", "device.failure_probability"},  // probability
      {"time_scale: 0.01", "time_scale: 0", "driver.time_scale"},                      // not positive
      {"seed: 3", "seed: 3, protective_stop_probability: -0.1", "driver.protective_stop_probability"},
      {"type: simulated, time", "type: robotiq, time", "driver.type"},
      {"campaign: {id: test-campaign}", "campaign: {id: test-campaign}\nexecutoin: {}", "executoin"},
      {"velocity_scaling: 0.5", "velocity_scaling: 1.5", "execution.velocity_scaling"},
      {"type: simulated, settle", "type: service, colour: red, settle", "device.colour"},  // service device keys
      {"type: simulated, settle", "type: sonar, settle", "device.type"},
  };
  for (const auto& c : cases) {
    std::string y = good;
    const size_t pos = y.find(c.from);
    ASSERT_NE(pos, std::string::npos) << c.from;
    y.replace(pos, c.from.size(), c.to);
    // the line of the offending key
    const size_t key_pos = y.find(c.key.substr(c.key.rfind('.') + 1), pos > 0 ? y.rfind('\n', pos) : 0);
    const int line = int(std::count(y.begin(), y.begin() + key_pos, '\n')) + 1;
    const std::string cfg = base + "/cfg.yaml", dir = base + "/j";
    testutil::spit(cfg, y);
    const auto r = run_cli({"campaign", "run", cfg, "--journal", dir});
    EXPECT_EQ(r.status, 2) << c.key << ": " << r.err;
    EXPECT_NE(r.err.find(cfg + ":" + std::to_string(line) + ":"), std::string::npos) << c.key << ": " << r.err;
    EXPECT_NE(r.err.find("'" + c.key + "'"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir + "/campaign.json")) << "nothing is written on bad input";
  }
  fs::remove_all(base);
}

// Issue 17.6: joint targets in degrees used to be skipped one by one as
// "outside the joint limits" (exit 0, nothing measured). They are refused like
// the CSV readers refuse them (exit 2, file:line:key, "degrees given?"),
// while a target slightly outside the limits in rad stays a skipped waypoint.
TEST(CampaignCli, JointTargetsInDegreesAreRefusedWithTheDegreesHint) {
  const auto base = testutil::temp_dir("degrees");
  const std::string cfg = base + "/c.yaml", dir = base + "/j";
  std::string y = testutil::campaign_yaml(3, 0.01);
  // the second waypoint (line 7) in degrees: [-80, -17, 0, -131, 0, 100, 45]
  auto lines = testutil::lines_of(y);
  ASSERT_EQ(lines[6].rfind("    - [", 0), 0u) << lines[6];
  lines[6] = "    - [-80, -17, 0, -131, 0, 100, 45]";
  y.clear();
  for (const auto& l : lines) y += l + "\n";
  testutil::spit(cfg, y);
  auto r = run_cli({"campaign", "run", cfg, "--journal", dir});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find(cfg + ":7:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'trajectory.waypoints[1]'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("degrees given?"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/campaign.json"));
  // robot.home in degrees too
  std::string h = testutil::campaign_yaml(3, 0.01);
  h.replace(h.find("tool_link: panda_link8}"), 23, "tool_link: panda_link8, home: [0, -45, 0, -135, 0, 90, 45]}");
  testutil::spit(cfg, h);
  r = run_cli({"campaign", "run", cfg, "--journal", dir});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("'robot.home'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("degrees given?"), std::string::npos) << r.err;
  // a rad target just beyond a limit (q4 = 0.5 > -0.07) is still a skipped waypoint, exit 0
  testutil::spit(cfg, testutil::campaign_yaml(3, 0.01, "", "", 1));
  r = run_cli({"campaign", "run", cfg, "--journal", dir});
  EXPECT_EQ(r.status, 0) << r.err;
  const auto st = json::parse(run_cli({"campaign", "status", "--journal", dir, "--json"}).out);
  EXPECT_EQ(st["skipped"].size(), 1u);
  EXPECT_EQ(st["measured"].size(), 3u);
  fs::remove_all(base);
}

// Issue 17.11: a paused run said "done in 4.7 s", and a resumed run's ETA
// counted only its own share (`~7.6 s left` with 277 waypoints pending). The
// pause line now gives the pending count and the resume command; the ETA is
// the waypoints left to do times this run's time per waypoint, so the count it
// is built on is the campaign's (checked against the status, not a clock).
TEST(CampaignCli, PausedRunSaysPausedAndResumeEtaCountsEveryPendingWaypoint) {
  const auto base = testutil::temp_dir("eta");
  const std::string cfg = base + "/c.yaml", dir = base + "/j";
  const int n = 16;
  testutil::spit(cfg, testutil::campaign_yaml(n, 0.15));
  const pid_t pid = testutil::spawn_cli({"campaign", "run", cfg, "--journal", dir}, base + "/out", base + "/err");
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  ::kill(pid, SIGINT);
  ASSERT_EQ(testutil::wait_status(pid), 3);
  const std::string err = testutil::slurp(base + "/err");
  const auto st = json::parse(run_cli({"campaign", "status", "--journal", dir, "--json"}).out);
  const size_t pending = st["pending"].size();
  ASSERT_GT(pending, 4u);
  EXPECT_EQ(err.find("done in"), std::string::npos) << err;
  EXPECT_NE(err.find(fmt::format("{} pending; resume with: metrobot campaign resume --journal {}", pending, dir)),
            std::string::npos)
      << err;
  const int measured_before = int(st["measured"].size());
  // resume: every progress line's "K to do" is the campaign's pending count minus this run's progress
  const pid_t p2 = testutil::spawn_cli({"campaign", "resume", "--journal", dir}, base + "/out2", base + "/err2");
  ASSERT_EQ(testutil::wait_status(p2), 0) << testutil::slurp(base + "/err2");
  int lines = 0;
  for (const auto& l : testutil::lines_of(testutil::slurp(base + "/err2"))) {
    int done = 0, total = 0, to_do = 0;
    double left = 0, per = 0;
    const size_t at = l.find(": ", l.find("campaign test-campaign"));
    if (at == std::string::npos || l.find("to do at") == std::string::npos) continue;
    ASSERT_EQ(std::sscanf(l.c_str() + at + 2, "%d/%d done", &done, &total), 2) << l;
    ASSERT_EQ(std::sscanf(l.c_str() + l.find("~") + 1, "%lf s left (%d to do at %lf", &left, &to_do, &per), 3) << l;
    ++lines;
    EXPECT_EQ(total, n);
    EXPECT_EQ(to_do, n - done) << l;  // no failures or skips in this campaign
    EXPECT_GT(done, measured_before) << l;
    EXPECT_NEAR(left, to_do * per, 0.06 + 0.01 * to_do) << l;  // the ETA is built on that count (print rounding)
  }
  EXPECT_GT(lines, 0) << testutil::slurp(base + "/err2");
  check_finished_campaign(dir, n, {});
  fs::remove_all(base);
}
