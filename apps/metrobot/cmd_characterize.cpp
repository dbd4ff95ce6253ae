// `metrobot characterize CONFIG --output DIR`: the whole chain on an object
// the software knows nothing about (scan on a turntable, conformal
// measurement surface around the scanned mesh, coverage by set-ups,
// microphone campaigns, holography on the scanned surface, report).
// Exit status: 0 done, 3 paused (SIGINT/SIGTERM: the same command resumes),
// 5 written but not to be trusted (the reasons are printed), 2 bad input
// (nothing written; a DIR that holds another configuration is refused).
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "metrobot/execution/runner.hpp"
#include "metrobot/jobs/characterize_job.hpp"

using namespace metrobot;

namespace {
struct CharacterizeArgs {
  std::string config, output;
};
}  // namespace

void add_characterize_verb(CLI::App& app, Commands& commands) {
  auto args = std::make_shared<CharacterizeArgs>();
  auto* cmd = app.add_subcommand(
      "characterize",
      "scan an unknown object on a turntable, measure the field on a conformal surface around the scanned mesh and "
      "reconstruct it on the scanned surface (geometry/, acoustics/, summary.json, report.html)");
  cmd->add_option("config", args->config, "characterize YAML (docs/CONFIG.md)")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", args->output,
                  "output directory (one that holds the same configuration is resumed; another is refused)")
      ->required();
  commands.on(cmd, [args] {
    const auto* stop = exec::install_stop_signal_handlers();
    const auto s = jobs::characterize(args->config, args->output, stop);
    std::fputs(s.brief_report().c_str(), stdout);
    return s.exit_status;
  });
}
