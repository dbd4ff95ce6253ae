// The command tree itself (metrobot_cli): every subcommand, found by walking
// the CLI11 app (so a new one is covered), has a handler, and its --help names
// the unit of every length, angle, frequency or time option, the frame of every
// pose or point option and the default of every option that has one (issue
// 17.17). `metrobot --help` lists the exit statuses of core/exit_codes.hpp
// exactly as README.md's "Exit statuses" table does (issue 11.8).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli_runner.hpp"
#include "commands.hpp"
#include "metrobot/core/exit_codes.hpp"

namespace {

struct Cli {
  CLI::App app;
  Commands commands;
  bool quiet = false;
  Cli() { build_cli(app, commands, quiet); }
};

/// Every command of the tree with its path ("acoustic mesh sphere").
std::vector<std::pair<std::string, CLI::App*>> all_commands(CLI::App& root) {
  std::vector<std::pair<std::string, CLI::App*>> out;
  std::vector<std::pair<std::string, CLI::App*>> todo{{"", &root}};
  while (!todo.empty()) {
    auto [path, app] = todo.back();
    todo.pop_back();
    out.emplace_back(path, app);
    for (CLI::App* sub : app->get_subcommands([](CLI::App*) { return true; }))
      todo.emplace_back(path.empty() ? sub->get_name() : path + " " + sub->get_name(), sub);
  }
  return out;
}

bool is_leaf(CLI::App* app) {
  return app->get_subcommands([](CLI::App*) { return true; }).empty();
}

/// The words of an option's long name: "--scan-radius" -> {scan, radius}.
std::set<std::string> words(const CLI::Option* o) {
  std::set<std::string> w;
  for (const auto& n : o->get_lnames()) {
    std::stringstream ss(n);
    for (std::string t; std::getline(ss, t, '-');) w.insert(t);
  }
  if (o->get_lnames().empty())
    for (const auto& n : o->get_snames()) w.insert(n);
  return w;
}

bool any_of_words(const std::set<std::string>& w, std::initializer_list<const char*> list) {
  for (const char* x : list)
    if (w.count(x)) return true;
  return false;
}

// Options whose value is a length, an angle, a frequency or a time (by the
// words of the name; other quantities named here too: speed, density, eta).
bool takes_physical_quantity(const CLI::Option* o) {
  return any_of_words(
      words(o),
      {"radius", "distance",    "diameter",    "resolution", "height",    "clearance", "safety",  "sigma",  "noise",
       "center", "centre",      "translation", "rotation",   "latitudes", "rolls",     "tilt",    "spread", "change",
       "home",   "frequencies", "pre",         "length",     "fade",      "speed",     "density", "eta",    "tolerance",
       "offset", "mm",          "rad",         "m",          "s",         "hz",        "tcp",     "pose",   "targets"});
}

// Options whose value is a pose or points (or a file of them; not a count).
bool takes_pose_or_points(const CLI::Option* o) {
  const std::string type = o->get_type_name();
  if (type == "INT" || type == "UINT" || type == "FLOAT") return false;
  return any_of_words(words(o), {"pose", "poses", "center", "centre", "tcp", "targets", "points", "views", "markers"});
}

const std::regex kUnit(
    R"((^|[^A-Za-z0-9_])(m|mm|rad|mrad|deg|s|ms|Hz|m/s|kg/m\^3|1/m|metres|fraction|relative|sigmas)([^A-Za-z0-9_]|$))");
const std::regex kFrame(R"(frame|T_[A-Za-z]+_[A-Za-z]+)");

}  // namespace

TEST(CliTree, EveryLeafCommandHasAHandlerAndTheDispatchFindsIt) {
  Cli cli;
  int leaves = 0;
  for (auto& [path, app] : all_commands(cli.app)) {
    if (app == &cli.app || !is_leaf(app)) continue;
    ++leaves;
    EXPECT_NE(cli.commands.handler(app), nullptr) << "`metrobot " << path << "` has no handler";
  }
  // run, calibrate x5, plan, tool create, campaign x3, acoustic x9, handeye x2, scan x3, characterize,
  // hardware check.
  EXPECT_EQ(leaves, 27);

  // The parsed leaf is found from the parse, not from the order verbs were added.
  CLI::App reversed;
  Commands commands;
  for (auto* add : {&add_scan_verb, &add_handeye_verb, &add_acoustic_verb, &add_campaign_verb, &add_tool_verb,
                    &add_plan_verb, &add_calibrate_verb, &add_run_verb})
    (*add)(reversed, commands);
  reversed.parse(std::vector<std::string>{"B", "--reference", "A", "--predicted", "evaluate", "acoustic"});
  const CLI::App* leaf = Commands::parsed_leaf(reversed);
  EXPECT_EQ(leaf->get_name(), "evaluate");
  EXPECT_EQ(leaf->get_parent()->get_name(), "acoustic");
  EXPECT_NE(commands.handler(leaf), nullptr);
}

TEST(CliHelp, EverySubcommandNamesUnitsFramesAndDefaults) {
  Cli cli;
  std::vector<std::string> problems;
  int checked = 0;
  for (auto& [path, app] : all_commands(cli.app)) {
    for (CLI::Option* o : app->get_options()) {
      if (o->get_expected_min() == 0 || o == app->get_help_ptr()) continue;  // a switch
      const std::string name = o->get_name();
      const std::string what = "`metrobot " + path + "` " + name + ": \"" + o->get_description() + "\"";
      ++checked;
      if (takes_physical_quantity(o) && !std::regex_search(o->get_description(), kUnit))
        problems.push_back(what + " names no unit");
      if (takes_pose_or_points(o) && !std::regex_search(o->get_description(), kFrame))
        problems.push_back(what + " names no frame");
      if (!o->get_required() && o->get_default_str().empty() &&
          o->get_description().find("default") == std::string::npos) {
        o->capture_default_str();  // the value the option is bound to before the parse
        if (!o->get_default_str().empty()) problems.push_back(what + " hides its default " + o->get_default_str());
      }
    }
    // What the user reads: the help text shows every default kept.
    const std::string help = app->help();
    for (CLI::Option* o : app->get_options()) {
      if (!o->get_default_str().empty() && o->get_expected_min() > 0) {
        EXPECT_NE(help.find("=" + o->get_default_str()), std::string::npos) << path << " " << o->get_name();
      }
    }
  }
  EXPECT_GT(checked, 150);
  std::string all;
  for (const auto& p : problems) all += p + "\n";
  EXPECT_TRUE(problems.empty()) << problems.size() << " options:\n" << all;
}

TEST(CliHelp, TopLevelHelpListsTheExitStatusesOfTheEnumAsTheReadmeDoes) {
  const std::vector<int> codes = {metrobot::exit_code::kOk,       metrobot::exit_code::kInternal,
                                  metrobot::exit_code::kBadInput, metrobot::exit_code::kPaused,
                                  metrobot::exit_code::kPartial,  metrobot::exit_code::kUnreliable,
                                  metrobot::exit_code::kNotReady};
  // The table the CLI prints from is the enum, code for code.
  ASSERT_EQ(exit_status_docs().size(), codes.size());
  for (size_t i = 0; i < codes.size(); ++i) EXPECT_EQ(exit_status_docs()[i].code, codes[i]);

  // README.md: "| N | meaning |" rows under "## Exit statuses" (backticks dropped).
  std::ifstream readme(std::string(METROBOT_SOURCE_DIR) + "/README.md");
  std::vector<std::pair<int, std::string>> rows;
  bool in_section = false;
  for (std::string line; std::getline(readme, line);) {
    if (line.rfind("## ", 0) == 0) in_section = line == "## Exit statuses";
    std::smatch m;
    static const std::regex row(R"(^\| (\d+) \| (.*) \|$)");
    if (in_section && std::regex_match(line, m, row)) {
      std::string meaning = m[2];
      meaning.erase(std::remove(meaning.begin(), meaning.end(), '`'), meaning.end());
      rows.emplace_back(std::stoi(m[1]), meaning);
    }
  }
  ASSERT_EQ(rows.size(), codes.size()) << "README's Exit statuses table";

  const auto r = testsupport::run_cli(std::string("--help"));
  ASSERT_EQ(r.status, 0);
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].first, codes[i]);
    const std::string line = "\n  " + std::to_string(rows[i].first) + " " + rows[i].second + "\n";
    EXPECT_NE(r.out.find(line), std::string::npos) << "--help lacks the README row" << line << "in:\n" << r.out;
  }
}
