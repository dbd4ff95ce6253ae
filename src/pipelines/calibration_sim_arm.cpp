#include "metrobot/pipelines/calibration_sim_arm.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::pipelines {

calib::ModelError model_error_of(const std::string& believed_urdf, double lever_m) {
  calib::ModelError m;
  const fs::path cal = believed_urdf.empty() ? fs::path() : fs::path(believed_urdf).parent_path() / "calibration.json";
  json j;
  bool found = false;
  if (!cal.empty() && fs::is_regular_file(cal)) {
    try {
      j = json::parse(read_text_file(cal.string()));
      found = j.is_object();
    } catch (const json::exception&) {
      throw InputError(cal.string(), 0, "", "not valid JSON (read for the believed model's validation error)");
    }
  }
  const auto number = [&](std::initializer_list<const char*> path) -> double {
    const json* n = &j;
    for (const char* k : path) {
      if (!n->is_object() || !n->contains(k)) return NAN;
      n = &(*n)[k];
    }
    return n->is_number() ? n->get<double>() : NAN;
  };
  double mm = found ? number({"validation", "after", "rms_mm"}) : NAN;
  std::string what = "validation RMS";
  if (found && !std::isfinite(mm)) {
    mm = number({"identification", "calibration_rms_after_mm"});
    what = "calibration RMS";
  }
  if (found && std::isfinite(mm) && mm >= 0) {
    m.translation_m = 1e-3 * mm;
    m.source = fmt::format("{} of {} (tracker noise included)", what, cal.string());
  } else {
    m.translation_m = calib::kUncalibratedModelError_m;
    m.source =
        fmt::format("no calibration.json next to {}: a nominal model, {:g} mm assumed (robot.model_error_m sets it)",
                    believed_urdf, 1e3 * calib::kUncalibratedModelError_m);
  }
  m.rotation_rad = m.translation_m / std::max(lever_m, 0.3);
  return m;
}

std::shared_ptr<const calib::TrueArm> load_true_arm(const KinematicChain& believed, const std::string& true_urdf,
                                                    const std::string& tool_link, const calib::ModelError& model_error,
                                                    double robot_sigma_t, double robot_sigma_r, unsigned long seed,
                                                    const std::string& source, const std::string& field,
                                                    const std::string& urdf_text) {
  auto arm = std::make_shared<calib::TrueArm>();
  arm->urdf = true_urdf;
  auto model = std::make_shared<RobotModel>(urdf_text.empty() ? RobotModel::from_urdf_file(arm->urdf)
                                                              : RobotModel::from_urdf_string(urdf_text, arm->urdf));
  auto chain = std::make_shared<KinematicChain>(model->chain(tool_link, "", field));
  if (chain->active_joint_names() != believed.active_joint_names())
    throw InputError(arm->urdf, 0, field, "its joints differ from the believed robot's (not the same arm)");
  arm->model = model;
  arm->chain = chain;
  Rng rng(seed * 7 + 3);
  arm->survey = calib::survey_cell(believed, *chain, model_error, robot_sigma_t, robot_sigma_r, source, rng);
  return arm;
}

}  // namespace metrobot::pipelines
