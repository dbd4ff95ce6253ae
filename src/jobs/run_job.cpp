#include "metrobot/jobs/run_job.hpp"

#include <chrono>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/jobs/run_stages.hpp"
#include "metrobot/report/html.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::jobs {

RunConfig RunConfig::from_yaml(const std::string& path) {
  RunConfig c = config::read_config<RunConfig>(load_yaml_file(path), path);
  try {
    c.validate();
  } catch (const InputError& e) {
    throw InputError(path, 0, e.field(), e.message(), e.value());
  }
  return c;
}

std::string RunConfig::to_yaml() const {
  return "# metrobot run: effective configuration (defaults live in the C++ RunConfig)\n" + config::write_config(*this);
}

json run_main(const RunConfig& config, const std::string& output) {
  config.validate();
  RunContext ctx(config, output);
  const RunConfig& cfg = ctx.cfg;
  const fs::path& out = ctx.out;
  report::HtmlReport& html = ctx.html;
  const RobotInputs& in = ctx.in;
  const std::vector<std::string>& reliability_issues = ctx.reliability_issues;

  const pipelines::RunCalibrationSummary cal = run_calibration_stage(ctx);
  report_calibration_stage(ctx, cal);
  const CellStage cell = cfg.cell_enabled ? run_cell_stage(ctx) : CellStage{};
  const json scan_summary = run_scan_stage(ctx);
  const json characterize_summary = run_characterize_stage(ctx);
  const json acoustic_summary = run_acoustics_stage(ctx);

  OutputSet rep(output);
  rep.add("report.html", pipelines::run_report_page(html.body(), reliability_issues));
  // The values used, not the empty defaults: a second run from this file is the same run.
  RunConfig effective = cfg;
  effective.tool_link = in.tool_link;
  effective.markers = ctx.markers;
  if (cfg.cell_enabled) {
    effective.cell = ctx.cell_path;
    effective.trajectory = ctx.trajectory_path;
  }
  rep.add("effective_config.yaml", effective.to_yaml());
  json summary = {{"seed", cfg.seed},
                  {"robot", in.robot.name()},
                  {"n_parameters", cal.n_parameters},
                  {"configurations", cal.calibration_rows},
                  {"validation_configurations", cal.validation_rows},
                  {"before_mean_mm", cal.before_mean_mm()},
                  {"after_mean_mm", cal.after_mean_mm()},
                  {"before_rms_mm", cal.before_rms_mm()},
                  {"after_rms_mm", cal.after_rms_mm()},
                  {"identification_time_s", cal.identification_time_s()},
                  {"curve", cal.curve.to_json()},
                  {"calibration_measure", cal.measure},
                  {"elapsed_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - ctx.t0).count()},
                  {"cell", cell.plan},
                  {"campaign", cell.campaign},
                  {"scan", scan_summary},
                  {"characterize", characterize_summary},
                  {"acoustics", acoustic_summary},
                  {"reliable", reliability_issues.empty()},
                  {"reliability_issues", reliability_issues},
                  {"report", (out / "report.html").string()}};
  rep.add("summary.json", summary.dump(2) + "\n");
  rep.commit();
  return summary;
}

}  // namespace metrobot::jobs
