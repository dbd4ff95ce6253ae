#include "metrobot/jobs/handeye_jobs.hpp"

#include <filesystem>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/handeye/pose_io.hpp"
#include "metrobot/jobs/common.hpp"

namespace fs = std::filesystem;

namespace metrobot::jobs {
namespace {

// Errors name what the user typed, not our members.
const FlagNames kFlags = {{"latitudes_rad", "--latitudes"},
                          {"azimuths", "--azimuths"},
                          {"azimuth_offset_rad", "--azimuth-offset"},
                          {"radius_m", "--radius"},
                          {"rolls_rad", "--rolls"},
                          {"tilt_rad", "--tilt"},
                          {"camera_rotation_rad", "--sigma-camera-rotation"},
                          {"camera_translation_m", "--sigma-camera-translation"},
                          {"robot_rotation_rad", "--sigma-robot-rotation"},
                          {"robot_translation_m", "--sigma-robot-translation"},
                          {"loss_scale", "--loss-scale"},
                          {"min_axis_spread_rad", "--min-axis-spread"},
                          {"max_sigma0", "--max-sigma0"},
                          {"robot_csv", "--robot-poses"},
                          {"camera_csv", "--camera-poses"}};

}  // namespace

pipelines::HandeyeSolveSummary run_handeye_solve(const HandeyeSolveJob& job) {
  if (job.output.empty()) throw InputError("", 0, "--output", "an output JSON path is required");
  std::error_code ec;
  if (fs::is_directory(job.output, ec))
    throw InputError("", 0, "--output", "is a directory; give a JSON file", job.output);
  with_flag_names([&] { job.solve.validate(); }, kFlags);
  handeye::PoseData data =
      with_flag_names([&] { return handeye::read_pose_data(job.robot_poses, job.camera_poses); }, kFlags);
  pipelines::HandeyeSolveSummary s;
  s.result = handeye::solve_hand_eye(data, job.solve);
  s.options = job.solve;
  s.metrobot = version_string();
  s.robot_poses = fs::absolute(job.robot_poses).string();
  s.camera_poses = fs::absolute(job.camera_poses).string();
  write_file_atomic(job.output, s.to_json().dump(2) + "\n");
  return s;
}

pipelines::HandeyeSimulateSummary run_handeye_simulate(const HandeyeSimulateJob& job) {
  OutputSet out(job.output);
  with_flag_names([&] { job.simulation.validate(); }, kFlags);
  if (job.trials < 1 || job.trials > 100000)
    throw InputError("", 0, "--trials", "must be in [1, 100000]", std::to_string(job.trials));
  if (job.evaluate) {
    // The evaluation weighs with the simulated noise (camera sigmas must be > 0).
    handeye::SolveOptions so = job.solve;
    so.mode = job.simulation.mode;
    so.noise = job.simulation.noise;
    with_flag_names([&] { so.validate(); }, kFlags);
  }
  pipelines::HandeyeSimulateSummary s =
      pipelines::simulate_handeye_trials(job.simulation, job.trials, job.seed, job.evaluate, job.solve);
  s.metrobot = version_string();
  s.output = job.output;
  for (int k = 0; k < job.trials; ++k) {
    const std::string dir = job.trials == 1 ? "" : fmt::format("trial_{:03d}/", k);
    const handeye::PoseData& m = s.results[k].data.measured;
    out.add(dir + "robot_poses.csv", handeye::format_pose_csv(m.T_base_flange));
    out.add(dir + "camera_poses.csv", handeye::format_pose_csv(m.T_camera_target));
    out.add(dir + "truth.json", s.truth_json(k).dump(2) + "\n");
  }
  if (job.evaluate) {
    out.add("evaluation.json", s.evaluation_json().dump(1) + "\n");
    s.evaluation_path = out.path("evaluation.json");
  }
  out.commit();
  return s;
}

}  // namespace metrobot::jobs
