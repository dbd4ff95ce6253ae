#pragma once
// `metrobot acoustic mesh sphere` and `metrobot acoustic simulate`.
// main() adds: for (auto& h : add_acoustic_commands(app)) hooks.push_back(h);
#include <vector>

#include "commands.hpp"

std::vector<CommandHook> add_acoustic_commands(CLI::App& app);
