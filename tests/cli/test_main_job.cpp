// The main job (`metrobot run`) end to end, through the real binary:
//  - the default run prints what README.md says it prints (the README's
//    "main job output" block is parsed here: same lines, same numbers within
//    2 %, times excepted), and a second run into the same folder gives the
//    same summary (repeatability);
//  - its report renders in headless Chromium with no console message, every
//    picture sized, and a screenshot of each section (tests/report/check_report.py);
//  - the README's UR10e example runs to the end.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <sstream>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "metrobot/core/files.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace metrobot;

namespace {
const std::string kSrc = METROBOT_SOURCE_DIR;

/// `metrobot -q ARGS`: exit status and stdout (and stderr after it when asked).
struct CliResult {
  int status;
  std::string out;
};
CliResult run(const std::string& args, bool with_stderr = true) {
  const auto r = testutil::run_cli("-q " + args);
  return {r.status, with_stderr ? r.out + r.err : r.out};
}

fs::path scratch(const std::string& name) { return testutil::temp_dir("main-" + name); }

std::vector<std::string> non_empty_lines(const std::string& text) {
  std::vector<std::string> v;
  for (auto& l : testutil::lines_of(text))
    if (!l.empty()) v.push_back(l);
  return v;
}

/// The README's block between "<!-- main-job-output -->" and the closing fence.
std::vector<std::string> readme_block() {
  const std::string readme = read_text_file(kSrc + "/README.md");
  const std::string tag = "<!-- main-job-output -->";
  const size_t at = readme.find(tag);
  if (at == std::string::npos) return {};
  const size_t open = readme.find("```", at);
  const size_t start = readme.find('\n', open) + 1;
  const size_t close = readme.find("```", start);
  return non_empty_lines(readme.substr(start, close - start));
}

/// Compares a printed line with the README's: the same words, the same
/// integers, reals within 2 % (or 2 in the last printed digit), and times
/// (a number followed by s or ms) free.
void expect_same_line(const std::string& readme_line, const std::string& printed_line) {
  // Paths are the caller's (the README shows out/run, a test its scratch folder).
  static const std::regex path(R"(\s(/|out/)[^\s)]*)");
  const std::string readme = std::regex_replace(readme_line, path, " PATH");
  const std::string printed = std::regex_replace(printed_line, path, " PATH");
  static const std::regex num(R"([-+]?\d+(\.\d+)?(e[-+]?\d+)?)");
  auto skeleton = [&](const std::string& s) { return std::regex_replace(s, num, "#"); };
  ASSERT_EQ(skeleton(readme), skeleton(printed)) << "README: " << readme << "\nprinted: " << printed;
  std::vector<std::smatch> a, b;
  for (auto it = std::sregex_iterator(readme.begin(), readme.end(), num); it != std::sregex_iterator(); ++it)
    a.push_back(*it);
  for (auto it = std::sregex_iterator(printed.begin(), printed.end(), num); it != std::sregex_iterator(); ++it)
    b.push_back(*it);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    static const std::regex time_unit(R"(^ ?m?s\b)");  // "0.017 s", "15.2 ms": machine-dependent
    if (std::regex_search(readme.substr(size_t(a[i].position() + a[i].length()), 5), time_unit)) continue;
    const std::string x = a[i].str(), y = b[i].str();
    if (x.find('.') == std::string::npos && x.find('e') == std::string::npos) {
      // Counts: exact, except the reachable waypoints of time-limited planning (within 2 %).
      const long u = std::stol(x), v = std::stol(y);
      EXPECT_LE(std::abs(u - v), u < 100 ? 0L : std::max(1L, u / 50))
          << "integer " << i << " of: " << readme << "\nprinted: " << printed;
      continue;
    }
    const double u = std::stod(x), v = std::stod(y);
    const size_t dot = x.find('.');
    const double last_digit = (dot == std::string::npos || x.find('e') != std::string::npos)
                                  ? 0.0
                                  : std::pow(10.0, -double(x.size() - dot - 1));
    EXPECT_LE(std::abs(u - v), std::max(0.02 * std::abs(u), 2 * last_digit))
        << "number " << x << " vs printed " << y << " in: " << readme << "\nprinted: " << printed;
  }
}

nlohmann::json without_times(nlohmann::json j) {
  if (j.is_object()) {
    nlohmann::json o = nlohmann::json::object();
    for (auto& [k, v] : j.items()) {
      if (k.find("time") != std::string::npos || k == "elapsed_s" || k == "report" || k == "journal") continue;
      o[k] = without_times(v);
    }
    return o;
  }
  if (j.is_array()) {
    for (auto& v : j) v = without_times(v);
  }
  return j;
}
/// The same JSON, numbers within 1e-9 relative (Open3D's threaded FPFH
/// reorders sums: the last digits of a few figures move between runs).
void expect_json_near(const nlohmann::json& a, const nlohmann::json& b, const std::string& at = "") {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    EXPECT_LE(std::abs(x - y), 1e-9 * std::max({1e-300, std::abs(x), std::abs(y)})) << at << ": " << x << " vs " << y;
    return;
  }
  ASSERT_EQ(a.type(), b.type()) << at;
  if (a.is_object()) {
    ASSERT_EQ(a.size(), b.size()) << at;
    for (auto& [k, v] : a.items()) {
      ASSERT_TRUE(b.contains(k)) << at << "." << k;
      expect_json_near(v, b[k], at + "." + k);
    }
  } else if (a.is_array()) {
    ASSERT_EQ(a.size(), b.size()) << at;
    for (size_t i = 0; i < a.size(); ++i) expect_json_near(a[i], b[i], at + "[" + std::to_string(i) + "]");
  } else {
    EXPECT_EQ(a, b) << at;
  }
}
}  // namespace

TEST(MainJob, DefaultRunPrintsTheReadmeFiguresRendersAndRepeats) {
  const fs::path out = scratch("default") / "run";
  const CliResult r = run("run --output " + out.string(), false);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto want = readme_block();
  ASSERT_FALSE(want.empty()) << "README.md has no <!-- main-job-output --> block";
  const auto got = non_empty_lines(r.out);
  ASSERT_EQ(want.size(), got.size()) << r.out;
  for (size_t i = 0; i < want.size(); ++i) {
    if (want[i].rfind("report:", 0) == 0) continue;  // the report's path is the caller's
    expect_same_line(want[i], got[i]);
  }
  const auto first = nlohmann::json::parse(read_text_file((out / "summary.json").string()));
  EXPECT_TRUE(first["reliable"].get<bool>()) << first["reliability_issues"].dump();
  // The report is read on other machines: none of this one's paths (issue 10.10).
  const std::string html = read_text_file((out / "report.html").string());
  EXPECT_EQ(html.find(out.string()), std::string::npos);
  EXPECT_EQ(html.find(kSrc + "/"), std::string::npos);
  // The nominal-vs-calibrated comparisons are there and go the right way.
  EXPECT_LT(first["scan"]["calibrated"]["chamfer_m"].get<double>(),
            first["scan"]["nominal"]["chamfer_m"].get<double>() / 3);
  // The whole system on the cabinet with the calibrated arm (issue 12's bounds).
  const auto& ch = first["characterize"];
  ASSERT_TRUE(ch.is_object());
  EXPECT_EQ(ch["exit_status"], 0);
  EXPECT_LT(ch["geometry_truth"]["chamfer_m"].get<double>(), 1e-3);
  EXPECT_GE(ch["coverage"].get<double>(), 0.95);
  for (const auto& f : ch["acoustics"]["frequencies"]) {
    EXPECT_LE(f["errors"]["holography"]["far"].get<double>(), 1e-2) << f["frequency_hz"];
    EXPECT_LE(f["errors"]["holography"]["near"].get<double>(), 6e-2) << f["frequency_hz"];
  }
  EXPECT_TRUE(first["acoustics"].is_null());  // the stand campaign is off by default
  EXPECT_NE(html.find("characterize/report.html"), std::string::npos);
  // The effective configuration says what was used, in plain numbers.
  const std::string eff = read_text_file((out / "effective_config.yaml").string());
  EXPECT_EQ(eff.find("tool_link: \"\""), std::string::npos) << eff;
  EXPECT_NE(eff.find("tool_link: panda_link8"), std::string::npos) << eff;
  EXPECT_EQ(eff.find("0000000000"), std::string::npos) << eff;
  EXPECT_EQ(eff.find("9999999999"), std::string::npos) << eff;

  // The report as a person sees it.
  const fs::path shots = out.parent_path() / "render";
  const int rc =
      std::system(("/usr/bin/python3 " + kSrc + "/tests/report/check_report.py " + (out / "report.html").string() +
                   " " + shots.string() + " > " + (out.parent_path() / "render.log").string() + " 2>&1")
                      .c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 0) << read_text_file((out.parent_path() / "render.log").string());
  const auto render = nlohmann::json::parse(read_text_file((shots / "render.json").string()));
  EXPECT_GE(render["pictures"].get<int>(), 10);
  EXPECT_GE(render["screenshots"].get<int>(), 4);
  EXPECT_EQ(render["console_messages"], 0);

  // A second run into the same folder: the same figures (the characterisation,
  // five minutes, left out of the repeat: the rest of the chain is compared).
  write_file_atomic((out.parent_path() / "again.yaml").string(), "characterize: {enabled: false}\n");
  const CliResult r2 = run("run " + (out.parent_path() / "again.yaml").string() + " --output " + out.string(), false);
  ASSERT_EQ(r2.status, 0) << r2.out;
  auto second = nlohmann::json::parse(read_text_file((out / "summary.json").string()));
  EXPECT_TRUE(second["characterize"].is_null());
  auto a = without_times(first);
  a.erase("characterize");
  second.erase("characterize");
  expect_json_near(a, without_times(second));
}

TEST(MainJob, Ur10eExampleOfTheReadmeRunsToTheEnd) {
  const fs::path out = scratch("ur10e") / "run";
  const CliResult r = run("run " + kSrc + "/examples/run-ur10e.yaml --output " + out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto s = nlohmann::json::parse(read_text_file((out / "summary.json").string()));
  EXPECT_EQ(s["seed"], 7);
  EXPECT_EQ(s["n_parameters"], 45);
  EXPECT_GT(s["before_mean_mm"].get<double>(), 1.0);
  EXPECT_LT(s["after_mean_mm"].get<double>(), 0.1);
  ASSERT_FALSE(s["scan"].is_null());
  EXPECT_LT(s["scan"]["chamfer_m"].get<double>(), 1e-3);
  ASSERT_FALSE(s["acoustics"].is_null());
  EXPECT_GT(s["acoustics"]["measured"].get<int>(), 50);
}

// Issue 10.10: the report's scan section said D435 / Park-Martin / pose graph
// whatever was configured. With a D405, Park's closed form and sequential ICP
// it says so (a small calibration, no cell and no acoustics to stay quick).
TEST(MainJob, ReportSaysWhatTheScanWasConfiguredWith) {
  const fs::path d = scratch("configured");
  std::string scan = read_text_file(kSrc + "/examples/scan-bunny.yaml");
  for (auto [from, to] : {std::pair<std::string, std::string>{"model: d435", "model: d405"},
                          {"method: refined", "method: park"},
                          {"method: pose-graph", "method: sequential"}}) {
    const size_t at = scan.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    scan.replace(at, from.size(), to);
  }
  write_file_atomic((d / "scan.yaml").string(), scan);
  write_file_atomic((d / "run.yaml").string(),
                    "seed: 3\ncalibration: {candidates: 80, select: 30, validation: 20, budgets: [15, 30], "
                    "random_draws: 2}\ncell: {enabled: false}\ncharacterize: {enabled: false}\nscan: {config: \"" +
                        (d / "scan.yaml").string() + "\"}\n");
  const CliResult r = run("run " + (d / "run.yaml").string() + " --output " + (d / "out").string());
  ASSERT_TRUE(r.status == 0 || r.status == 5) << r.out;
  const std::string html = read_text_file((d / "out" / "report.html").string());
  EXPECT_NE(html.find("simulated d405 depth camera"), std::string::npos);
  EXPECT_EQ(html.find("D435"), std::string::npos);
  EXPECT_NE(html.find("(park)"), std::string::npos);
  EXPECT_EQ(html.find("Ceres refinement"), std::string::npos);
  EXPECT_NE(html.find("sequential point-to-plane ICP"), std::string::npos);
  EXPECT_EQ(html.find("pose graph"), std::string::npos);
}

// Issue 13.2: the main job measures its calibration as a lab does, through
// `calibrate measure` (the simulated driver moves the arm through the
// selected and validation configurations on the durable runner; the
// simulated tracker sees the true arm). The tracker's readings are the true
// robot's markers within the stated noise (0.2 mm per axis) and the
// occlusion rate, at the joint states the campaign reached (the selected
// ones), and the identification from them reaches the noise floor.
TEST(MainJob, CalibrationIsMeasuredThroughTheTrackerCampaign) {
  const fs::path d = scratch("measured");
  write_file_atomic((d / "run.yaml").string(),
                    "seed: 5\ncalibration: {candidates: 120, select: 40, validation: 25, budgets: [15, 40], "
                    "random_draws: 2, occlusion_probability: 0.05}\ncell: {enabled: false}\nscan: {enabled: false}\n"
                    "characterize: {enabled: false}\n");
  const fs::path out = d / "out";
  const CliResult r = run("run " + (d / "run.yaml").string() + " --output " + out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto s = nlohmann::json::parse(read_text_file((out / "summary.json").string()));
  const auto& m = s["calibration_measure"];
  ASSERT_TRUE(m.is_object()) << s.dump(2);
  EXPECT_EQ(m["configurations"], 65);
  EXPECT_EQ(m["rows"], 65);  // none skipped: the planner goes around singularities
  EXPECT_EQ(m["campaign"]["measured"].size(), 65u);
  const double missing = m["missing"].get<double>() / (m["missing"].get<double>() + m["observations"].get<double>());
  EXPECT_NEAR(missing, 0.05, 0.02);  // 65 x 7 observations
  const fs::path cal = out / "calibration";
  EXPECT_TRUE(fs::exists(cal / "measure" / "journal" / "journal.jsonl"));
  // The rows are the selected configurations, reached as commanded.
  const auto selected = testutil::lines_of(read_text_file((cal / "selected.csv").string()));
  const auto measured = testutil::lines_of(read_text_file((cal / "calibration.csv").string()));
  ASSERT_EQ(measured.size(), selected.size());
  const auto cells = [](const std::string& line) {
    std::vector<double> v;
    std::istringstream in(line);
    for (std::string c; std::getline(in, c, ',');) v.push_back(std::strtod(c.c_str(), nullptr));
    return v;
  };
  for (size_t i = 1; i < selected.size(); ++i) {
    if (selected[i].empty()) continue;
    const auto a = cells(selected[i]), b = cells(measured[i]);
    for (size_t k = 0; k < a.size(); ++k) EXPECT_NEAR(a[k], b[k], 1e-9) << "row " << i;
  }
  // The validation readings against the simulated truth (scoring only): the stated noise, no bias.
  const auto val = testutil::lines_of(read_text_file((cal / "validation.csv").string()));
  const auto truth = testutil::lines_of(read_text_file((cal / "validation_truth.csv").string()));
  ASSERT_EQ(val.size(), truth.size());
  double sq = 0, sum = 0;
  int count = 0;
  for (size_t i = 1; i < val.size(); ++i) {
    if (val[i].empty()) continue;
    const auto a = cells(val[i]), b = cells(truth[i]);
    for (size_t k = 7; k < a.size(); ++k) {
      if (!std::isfinite(a[k])) continue;
      sq += (a[k] - b[k]) * (a[k] - b[k]);
      sum += a[k] - b[k];
      ++count;
    }
  }
  ASSERT_GT(count, 400);
  EXPECT_NEAR(std::sqrt(sq / count), 2e-4, 2e-5);
  EXPECT_LT(std::abs(sum / count), 4e-5);  // 4 standard errors of the mean
  EXPECT_LT(s["after_mean_mm"].get<double>(), 0.15);
  EXPECT_GT(s["before_mean_mm"].get<double>(), 1.0);
  // The report says how it was measured.
  const std::string html = read_text_file((out / "report.html").string());
  EXPECT_NE(html.find("calibrate measure"), std::string::npos);
  EXPECT_NE(html.find("calibration/measure/"), std::string::npos);
}
