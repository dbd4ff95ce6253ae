#include "metrobot/jobs/characterize_job.hpp"

#include <filesystem>

#include "metrobot/jobs/campaign_jobs.hpp"
#include "metrobot/jobs/common.hpp"

namespace metrobot::jobs {

pipelines::CharacterizeSummary characterize(const std::string& config_path, const std::string& output,
                                            const std::atomic<bool>* stop) {
  if (output.empty()) throw InputError("", 0, "--output", "an output directory is required");
  pipelines::CharacterizeInputs in;
  in.config = pipelines::CharacterizeConfig::from_yaml_file(config_path);
  in.config_path = std::filesystem::absolute(config_path).string();
  const auto& c = in.config;
  const auto robot = [&](const std::string& name, const char* key) {
    try {
      return resolve_robot(name);
    } catch (const InputError& e) {
      throw InputError(config_path, c.line_of(key), key, e.message(), e.value());
    }
  };
  in.robot_urdf = c.calibration.empty() ? robot(c.robot, "robot.urdf") : c.calibration + "/calibrated.urdf";
  if (!c.calibration.empty() && !std::filesystem::exists(in.robot_urdf))
    throw InputError(config_path, c.line_of("robot.calibration"), "robot.calibration",
                     "holds no calibrated.urdf (a `calibrate identify` output folder)", c.calibration);
  if (!c.true_robot.empty()) in.true_robot_urdf = robot(c.true_robot, "robot.true_urdf");
  in.cell = c.cell.empty() ? find_data_file("cells/turntable.yaml") : c.cell;
  in.object_mesh = c.object_mesh.empty() ? find_data_file("objects/cabinet.ply") : c.object_mesh;
  in.sources = c.sources.empty() ? pipelines::cabinet_example_sources() : c.sources;
  return pipelines::run_characterize(
      in, output, [&](const std::string& f, const std::string& dir) { return campaign_run(f, dir, stop); }, stop);
}

}  // namespace metrobot::jobs
