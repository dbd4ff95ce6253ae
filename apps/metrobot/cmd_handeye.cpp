// `metrobot handeye solve|simulate`: hand-eye calibration from pose pairs.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/jobs/handeye_jobs.hpp"

using namespace metrobot;

namespace {

void add_noise_flags(CLI::App* c, handeye::NoiseModel& n) {
  c->add_option("--sigma-camera-rotation", n.camera_rotation_rad, "camera pose rotation noise per axis, rad")
      ->capture_default_str();
  c->add_option("--sigma-camera-translation", n.camera_translation_m, "camera pose translation noise per axis, m")
      ->capture_default_str();
  c->add_option("--sigma-robot-rotation", n.robot_rotation_rad, "robot pose rotation noise per axis, rad")
      ->capture_default_str();
  c->add_option("--sigma-robot-translation", n.robot_translation_m, "robot pose translation noise per axis, m")
      ->capture_default_str();
}

}  // namespace

void add_handeye_verb(CLI::App& app, Commands& commands) {
  auto* he = app.add_subcommand("handeye", "hand-eye calibration (AX = XB / AX = ZB, eye-in-hand or eye-to-hand)");
  he->require_subcommand(1);
  {
    auto job = std::make_shared<jobs::HandeyeSolveJob>();
    auto eye_to_hand = std::make_shared<bool>(false);
    auto method = std::make_shared<std::string>(handeye::to_string(job->solve.method));
    auto loss = std::make_shared<std::string>(to_string(job->solve.loss));
    auto* s = he->add_subcommand("solve", "solve the hand-eye transform from robot and camera poses");
    s->add_option("--robot-poses", job->robot_poses,
                  "CSV x,y,z,qx,qy,qz,qw of T_base_flange (m, quaternion scalar last)")
        ->required();
    s->add_option("--camera-poses", job->camera_poses, "CSV x,y,z,qx,qy,qz,qw of T_camera_target, one per robot pose")
        ->required();
    s->add_option("--method", *method,
                  "park | daniilidis | shah (closed forms) | refined (best closed form, then ML refinement)")
        ->capture_default_str();
    s->add_flag("--eye-to-hand", *eye_to_hand, "camera fixed in the base frame, target on the flange");
    add_noise_flags(s, job->solve.noise);
    s->add_option("--loss", *loss, "robust loss of the refinement: none | huber | cauchy")->capture_default_str();
    s->add_option("--loss-scale", job->solve.loss_scale, "robust loss scale, in sigmas")->capture_default_str();
    s->add_option("--min-axis-spread", job->solve.min_axis_spread_rad,
                  "degeneracy threshold on the spread of the rotation axes, rad")
        ->capture_default_str();
    s->add_option("--max-sigma0", job->solve.max_sigma0,
                  "refuse (exit 2) when the residuals exceed this many times the noise model (0: never); the "
                  "reported stds are always scaled by the fitted noise")
        ->capture_default_str();
    s->add_option("--output", job->output, "output JSON")->required();
    commands.on(s, [job, eye_to_hand, method, loss]() {
      job->solve.mode = *eye_to_hand ? handeye::Mode::EyeToHand : handeye::Mode::EyeInHand;
      job->solve.method = handeye::method_from_string(*method, "--method");
      job->solve.loss = robust_loss_from_string(*loss, "--loss");
      std::printf("%s", jobs::run_handeye_solve(*job).brief_report().c_str());
      std::printf("wrote %s\n", job->output.c_str());
      return 0;
    });
  }
  {
    auto job = std::make_shared<jobs::HandeyeSimulateJob>();
    auto eye_to_hand = std::make_shared<bool>(false);
    auto roll_mode = std::make_shared<std::string>("cycle");
    auto* s = he->add_subcommand("simulate", "simulated poses on a half-sphere around the target (with the truth)");
    s->add_option("--latitudes", job->simulation.latitudes_rad, "latitudes of the stations, rad")
        ->delimiter(',')
        ->capture_default_str();
    s->add_option("--azimuths", job->simulation.azimuths, "stations per latitude over the full circle")
        ->capture_default_str();
    s->add_option("--azimuth-offset", job->simulation.azimuth_offset_rad, "first azimuth, rad")->capture_default_str();
    s->add_option("--radius", job->simulation.radius_m, "camera to target-centre distance, m")->capture_default_str();
    s->add_option("--rolls", job->simulation.rolls_rad, "camera rolls about the optical axis, rad")
        ->delimiter(',')
        ->capture_default_str();
    s->add_option("--roll-mode", *roll_mode,
                  "cycle: station n takes rolls[n % count]; repeat: every station at every roll")
        ->check(CLI::IsMember({"cycle", "repeat"}))
        ->capture_default_str();
    s->add_option("--tilt", job->simulation.tilt_rad, "optical axis off the target by +-tilt (alternating), rad")
        ->capture_default_str();
    s->add_flag("--eye-to-hand", *eye_to_hand, "camera fixed in the base frame, target on the flange");
    add_noise_flags(s, job->simulation.noise);
    s->add_option("--trials", job->trials, "independent trials (trial k uses seed + k, in trial_kkk/)")
        ->capture_default_str();
    s->add_flag("--evaluate", job->evaluate, "solve every trial with every method and write evaluation.json");
    s->add_option("--seed", job->seed, "random seed")->capture_default_str();
    s->add_option("--output", job->output, "output directory")->required();
    commands.on(s, [job, eye_to_hand, roll_mode]() {
      job->simulation.mode = *eye_to_hand ? handeye::Mode::EyeToHand : handeye::Mode::EyeInHand;
      job->simulation.cycle_rolls = *roll_mode == "cycle";
      std::printf("%s", jobs::run_handeye_simulate(*job).brief_report().c_str());
      return 0;
    });
  }
}
