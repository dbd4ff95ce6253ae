#pragma once
// The metrobot command line. Each top-level verb lives in its own
// cmd_<verb>.cpp: its add_<verb>_verb() creates the verb's subcommand tree and
// registers the handler of every leaf command with Commands::on(). After the
// parse, Commands::run_parsed() runs the handler of the leaf that was parsed,
// looked up by the command itself, so no verb depends on another one or on the
// order the verbs are added in. A handler returns its exit status
// (metrobot/core/exit_codes.hpp); an InputError thrown from it becomes exit
// status 2 in main().
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

class Commands {
 public:
  using Handler = std::function<int()>;
  /// Registers `run` as what the leaf command `cmd` does.
  void on(CLI::App* cmd, Handler run);
  /// The handler registered for `cmd`, or nullptr.
  const Handler* handler(const CLI::App* cmd) const;
  /// The deepest subcommand the parse selected (the app itself when none).
  static const CLI::App* parsed_leaf(const CLI::App& app);
  /// Runs the handler of the parsed leaf command; throws std::logic_error
  /// when it has none (a command added without a handler).
  int run_parsed(const CLI::App& app) const;

 private:
  std::map<const CLI::App*, Handler> handlers_;
};

/// One line of the exit-status table (`metrobot --help`, README "Exit statuses").
struct ExitStatusDoc {
  int code;
  const char* meaning;
};
/// Every exit status of metrobot/core/exit_codes.hpp, in increasing order.
const std::vector<ExitStatusDoc>& exit_status_docs();

/// The whole command line: global flags, every verb and its handlers.
/// `quiet` receives -q/--quiet.
void build_cli(CLI::App& app, Commands& commands, bool& quiet);

// The verbs (one file each).
void add_run_verb(CLI::App& app, Commands& commands);           // cmd_run.cpp
void add_calibrate_verb(CLI::App& app, Commands& commands);     // cmd_calibrate.cpp
void add_plan_verb(CLI::App& app, Commands& commands);          // cmd_plan.cpp
void add_tool_verb(CLI::App& app, Commands& commands);          // cmd_tool.cpp
void add_campaign_verb(CLI::App& app, Commands& commands);      // cmd_campaign.cpp
void add_acoustic_verb(CLI::App& app, Commands& commands);      // cmd_acoustic.cpp
void add_handeye_verb(CLI::App& app, Commands& commands);       // cmd_handeye.cpp
void add_scan_verb(CLI::App& app, Commands& commands);          // cmd_scan.cpp
void add_characterize_verb(CLI::App& app, Commands& commands);  // cmd_characterize.cpp
void add_hardware_verb(CLI::App& app, Commands& commands);      // cmd_hardware.cpp
