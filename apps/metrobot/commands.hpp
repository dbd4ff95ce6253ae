#pragma once
// Command groups register their subcommands here; main() runs the one parsed.
// Each group lives in its own cmd_<group>.cpp. A command returns its exit
// status; InputError thrown from it becomes exit status 2 in main().
#include <functional>
#include <vector>

#include <CLI/CLI.hpp>

struct CommandHook {
  CLI::App* command = nullptr;
  std::function<int()> run;
};

std::vector<CommandHook> add_campaign_commands(CLI::App& app);
std::vector<CommandHook> add_plan_commands(CLI::App& app);
std::vector<CommandHook> add_tool_commands(CLI::App& app);
// Filled in by their groups (cmd_handeye.cpp, cmd_scan.cpp, cmd_transfer.cpp).
std::vector<CommandHook> add_handeye_commands(CLI::App& app);
std::vector<CommandHook> add_scan_commands(CLI::App& app);
/// Adds `transfer` under the existing `acoustic` subcommand (registered first).
std::vector<CommandHook> add_transfer_commands(CLI::App& app);
/// Adds `collect` and `mesh offset` under the existing `acoustic` subcommand.
std::vector<CommandHook> add_acoustic_campaign_commands(CLI::App& app);
/// Adds `reconstruct` and `run` under the `scan` subcommand.
std::vector<CommandHook> add_scan_run_commands(CLI::App& app);
