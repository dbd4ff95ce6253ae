// metrobot command-line interface: parses flags into job structs and calls
// one library function per command (the verbs: cmd_<verb>.cpp, commands.hpp).
// Exit statuses: metrobot/core/exit_codes.hpp, listed by `metrobot --help`.
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/exit_codes.hpp"
#include "metrobot/core/mpi.hpp"
#include "metrobot/core/progress.hpp"
#include "metrobot/core/suggest.hpp"

using namespace metrobot;

namespace {

// After a parse error: "did you mean ...?" for the first word that is not a
// subcommand or flag of the command it follows.
void print_suggestion(CLI::App& app, int argc, char** argv) {
  CLI::App* cur = &app;
  for (int i = 1; i < argc; ++i) {
    std::string word = argv[i];
    if (word == "--") return;
    if (word.rfind("--", 0) == 0) {
      word = word.substr(0, word.find('='));
      std::vector<std::string> flags;
      for (CLI::App* a = cur; a != nullptr; a = a->get_parent())
        for (const CLI::Option* o : a->get_options())
          for (const auto& n : o->get_lnames()) flags.push_back("--" + n);
      if (std::find(flags.begin(), flags.end(), word) != flags.end()) continue;
      const std::string hint = did_you_mean(word, flags);
      if (!hint.empty()) std::fprintf(stderr, "metrobot: unknown flag '%s'%s\n", word.c_str(), hint.c_str());
      return;
    }
    if (word[0] == '-') continue;
    std::vector<std::string> names;
    CLI::App* next = nullptr;
    for (CLI::App* sub : cur->get_subcommands({})) {
      names.push_back(sub->get_name());
      if (sub->get_name() == word) next = sub;
    }
    if (next) {
      cur = next;
      continue;
    }
    if (names.empty()) continue;  // a positional argument or a flag's value
    // The value of the flag before it (not of a switch such as -q)?
    bool is_value = false;
    if (i > 1 && argv[i - 1][0] == '-') {
      const std::string prev = argv[i - 1];
      for (CLI::App* a = cur; a != nullptr && !is_value; a = a->get_parent())
        for (const CLI::Option* o : a->get_options())
          if (o->check_name(prev.substr(0, prev.find('='))))
            is_value = o->get_expected_min() > 0 && prev.find('=') == std::string::npos;
    }
    if (is_value) continue;
    const std::string hint = did_you_mean(word, names);
    if (!hint.empty()) std::fprintf(stderr, "metrobot: unknown command '%s'%s\n", word.c_str(), hint.c_str());
    return;
  }
}

}  // namespace

/// "acoustic radiate": the parsed command's path below the program.
static std::string leaf_path(const CLI::App& app) {
  std::string path;
  for (const CLI::App* a = &app; !a->get_subcommands().empty();) {
    a = a->get_subcommands().front();
    path += (path.empty() ? "" : " ") + a->get_name();
  }
  return path;
}

int run(int argc, char** argv) {
  auto logger = spdlog::stderr_color_mt("metrobot");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern(mpi::active() ? fmt::format("[%H:%M:%S] [rank {}] %v", mpi::rank()) : "[%H:%M:%S] %v");

  CLI::App app;
  Commands commands;
  bool quiet = false;
  build_cli(app, commands, quiet);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = mpi::is_root() ? app.exit(e) : e.get_exit_code();
    if (code != 0 && mpi::is_root()) print_suggestion(app, argc, argv);
    return code == 0 ? 0 : exit_code::kBadInput;
  }
  set_progress_enabled(!quiet && mpi::is_root());
  if (quiet) spdlog::set_level(spdlog::level::warn);
  if (!mpi::is_root()) spdlog::set_level(spdlog::level::err);  // rank 0 speaks for the sweep
  if (mpi::active()) {
    // Only the sweeps share their work; any other command would run once per rank on the same files.
    const std::string leaf = leaf_path(app);
    if (leaf != "acoustic radiate" && leaf != "acoustic predict") {
      if (mpi::is_root())
        std::fprintf(stderr,
                     "metrobot: error: `metrobot %s` does not share its work over MPI ranks; run it without "
                     "mpirun (mpirun runs `acoustic radiate` and `acoustic predict`)\n",
                     leaf.c_str());
      return exit_code::kBadInput;
    }
  }

  try {
    return commands.run_parsed(app);
  } catch (const InputError& e) {
    if (!mpi::active()) {
      std::fprintf(stderr, "metrobot: error: %s\n", e.what());
      return exit_code::kBadInput;
    }
    // Under mpirun a rank that failed alone would leave the others waiting
    // in the gather: it says why and stops them all.
    std::fprintf(stderr, "metrobot: error (rank %d): %s\n", mpi::rank(), e.what());
    mpi::abort(exit_code::kBadInput);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "metrobot: internal error%s: %s\n",
                 mpi::active() ? fmt::format(" (rank {})", mpi::rank()).c_str() : "", e.what());
    if (mpi::active()) mpi::abort(exit_code::kInternal);  // the other ranks may be waiting for this one
    return exit_code::kInternal;
  }
}

int main(int argc, char** argv) {
  mpi::init(&argc, &argv);  // only under mpirun (mpi.hpp)
  const int code = run(argc, argv);
  mpi::finalize();
  return code;
}
