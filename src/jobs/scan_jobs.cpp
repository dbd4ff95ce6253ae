#include "metrobot/jobs/scan_jobs.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/rotation.hpp"
#include "metrobot/core/timing.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/core/timing.hpp"
#include "metrobot/devices/arm_truth.hpp"
#include "metrobot/devices/registry.hpp"
#include "metrobot/execution/campaign_store.hpp"
#include "metrobot/execution/journal.hpp"
#include "metrobot/execution/runner.hpp"
#include "metrobot/handeye/handeye.hpp"
#include "metrobot/handeye/simulation.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/plan_jobs.hpp"
#include "metrobot/planning/collision_world.hpp"
#include "metrobot/planning/reachability.hpp"
#include "metrobot/planning/trajectory_plan.hpp"
#include "metrobot/report/html.hpp"
#include "metrobot/report/surface.hpp"
#include "metrobot/robot/kinematics.hpp"
#include "metrobot/scan/camera.hpp"
#include "metrobot/scan/frame_io.hpp"
#include "metrobot/scan/metrics.hpp"
#include "metrobot/scan/objects.hpp"
#include "metrobot/scan/scan_campaign.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::jobs {
namespace {


json pose_json(const Iso3& T) { return to_rows(T); }

// What a registration depends on: the frames (pixels, flange poses), the hand-eye and the options.
std::string registration_key(const std::vector<scan::DepthFrame>& frames, const Iso3& X,
                             const scan::ReconstructOptions& o) {
  std::string data = o.to_json().dump() + pose_json(X).dump();
  for (const auto& f : frames) {
    data += std::to_string(f.index) + pose_json(f.T_base_flange).dump();
    data.append(reinterpret_cast<const char*>(f.depth_m.data()), f.depth_m.size() * sizeof(float));
  }
  return sha256_hex(data);
}


json edges_json(const scan::RegistrationResult& r) {
  json a = json::array();
  for (const auto& e : r.edges)
    a.push_back({{"source", e.source}, {"target", e.target}, {"loop_closure", e.loop_closure}, {"used", e.used},
                 {"fitness", e.fitness}, {"inlier_rmse_m", e.inlier_rmse_m},
                 {"correction_translation_m", e.correction_translation_m},
                 {"correction_rotation_rad", e.correction_rotation_rad}, {"note", e.note}});
  return a;
}

json registration_json(const scan::RegistrationResult& r) {
  return {{"method", to_string(r.method)},
          {"frames", r.T_base_camera.size()},
          {"edges", edges_json(r)},
          {"correction_translation_m", r.correction_translation_m},
          {"correction_rotation_rad", r.correction_rotation_rad},
          {"time_s", r.time_s},
          {"brief_report", r.brief_report()}};
}

json reconstruction_json(const scan::Reconstruction& rec) {
  json j;
  j["registration"] = registration_json(rec.registration);
  j["fusion"] = {{"frames_integrated", rec.fusion.frames_integrated},
                 {"mesh_vertices", rec.fusion.mesh.vertices_m.size()},
                 {"mesh_triangles", rec.fusion.mesh.triangles.size()},
                 {"cloud_points", rec.fusion.cloud.points_m.size()},
                 {"pixels_integrated", rec.fusion.pixels_integrated},
                 {"pixels_dropped_at_edges", rec.fusion.pixels_dropped_at_edges},
                 {"time_s", rec.fusion.time_s}};
  j["object_pose"] = {{"method", rec.object.method},
                      {"ok", rec.object.ok},
                      {"T_base_object", rec.object.ok ? pose_json(rec.object.T_base_object) : json(nullptr)},
                      {"centroid_m", {rec.object.centroid_m.x(), rec.object.centroid_m.y(), rec.object.centroid_m.z()}},
                      {"fitness", rec.object.fitness},
                      {"inlier_rmse_m", rec.object.inlier_rmse_m}};
  if (!rec.object.ok) j["object_pose"]["failure"] = rec.object.failure;
  j["time_s"] = rec.time_s;
  return j;
}

void add_outputs(OutputSet& out, const scan::Reconstruction& rec) {
  out.add("mesh.ply", scan::mesh_to_ply(rec.fusion.mesh, rec.fusion.mesh_normals));
  out.add("cloud.ply", scan::cloud_to_ply(rec.fusion.cloud));
  out.add("poses.csv", scan::poses_to_csv(rec.registration.T_base_camera));
}

}  // namespace

HandEyeInput read_hand_eye_json(const std::string& path) {
  json j;
  try {
    j = json::parse(read_text_file(path));
  } catch (const json::exception& e) {
    throw InputError(path, 0, "", std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("T_flange_camera"))
    throw InputError(path, 0, "T_flange_camera", "missing (expected a 4x4 row-major matrix)");
  HandEyeInput h;
  try {
    const auto rows = j["T_flange_camera"].get<std::vector<std::vector<double>>>();
    if (rows.size() != 4 || rows[0].size() != 4 || rows[1].size() != 4 || rows[2].size() != 4 || rows[3].size() != 4)
      throw InputError(path, 0, "T_flange_camera", "expected a 4x4 matrix");
    h.T_flange_camera = from_rows(rows);
  } catch (const json::exception&) {
    throw InputError(path, 0, "T_flange_camera", "expected a 4x4 matrix of numbers");
  }
  const Mat3 R = h.T_flange_camera.linear();
  if (!is_rotation(R))
    throw InputError(path, 0, "T_flange_camera", "the rotation block is not a rotation");
  for (const char* key : {"T_flange_camera_std", "std_T_flange_camera", "std_X"}) {
    if (!j.contains(key) || !j[key].is_object()) continue;
    try {
      const auto r = j[key].at("rotation_rad").get<std::vector<double>>();
      const auto t = j[key].at("translation_m").get<std::vector<double>>();
      if (r.size() == 3 && t.size() == 3) {
        h.has_std = true;
        h.std_rotation_rad = std::sqrt((r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) / 3);
        h.std_translation_m = std::sqrt((t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) / 3);
      }
    } catch (const json::exception&) {
      throw InputError(path, 0, key, "expected {rotation_rad: [3], translation_m: [3]}");
    }
    break;
  }
  if (j.contains("prior_sigma_translation_m") || j.contains("prior_sigma_rotation_rad")) {
    try {
      h.prior_sigma_translation_m = j.at("prior_sigma_translation_m").get<double>();
      h.prior_sigma_rotation_rad = j.at("prior_sigma_rotation_rad").get<double>();
    } catch (const json::exception&) {
      throw InputError(path, 0, "prior_sigma_translation_m", "expected both prior_sigma_translation_m and "
                                                             "prior_sigma_rotation_rad as numbers (m, rad)");
    }
    if (!(h.prior_sigma_translation_m > 0 && h.prior_sigma_rotation_rad > 0 &&
          std::isfinite(h.prior_sigma_translation_m) && std::isfinite(h.prior_sigma_rotation_rad)))
      throw InputError(path, 0, "prior_sigma_translation_m", "prior sigmas must be finite and > 0");
    h.has_priors = true;
  }
  return h;
}

json run_scan_reconstruct(const ScanReconstructJob& job, const std::atomic<bool>* stop) {
  if (job.frames.empty()) throw InputError("", 0, "--frames", "missing");
  if (job.output.empty()) throw InputError("", 0, "--output", "missing");
  const auto frames = scan::read_frames(job.frames);
  // The hand-eye transform: --handeye FILE, --handeye identity (the camera at
  // the flange, on purpose), or the file `scan run` wrote next to these frames
  // (FRAMES = OUT/campaign/data, the file OUT/handeye.json), or FRAMES/handeye.json.
  // Never a silent identity: frames placed with the wrong transform still fuse
  // into a plausible mesh, in the wrong place.
  HandEyeInput he;
  std::string he_source = "identity (--handeye identity)";
  std::string he_path = job.handeye;
  if (he_path.empty()) {
    const fs::path frames_dir = fs::absolute(job.frames).lexically_normal();
    std::vector<fs::path> candidates = {frames_dir / "handeye.json"};
    if (frames_dir.filename() == "data" && frames_dir.parent_path().filename() == "campaign")
      candidates.push_back(frames_dir.parent_path().parent_path() / "handeye.json");
    for (const fs::path& c : candidates)
      if (fs::is_regular_file(c)) {
        he_path = c.string();
        break;
      }
    if (he_path.empty()) {
      std::string tried;
      for (const fs::path& c : candidates) tried += (tried.empty() ? "" : ", ") + c.string();
      throw InputError("", 0, "--handeye",
                       fmt::format("no hand-eye transform: none of {} exists. Give the hand-eye JSON (T_flange_camera, "
                                   "e.g. `handeye solve` output or OUT/handeye.json of `scan run`), or "
                                   "--handeye identity if the frames' poses already are camera poses",
                                   tried));
    }
  }
  if (he_path != "identity") {
    he = read_hand_eye_json(he_path);
    he_source = he_path;
  }
  scan::ReconstructOptions o;
  o.stop = stop;
  o.registration.method = scan::registration_method_from_string(job.method, "--method");
  if (he.has_priors) {
    // The priors `scan run` used (hand-eye, robot noise and model error).
    o.registration.prior_sigma_translation_m = he.prior_sigma_translation_m;
    o.registration.prior_sigma_rotation_rad = he.prior_sigma_rotation_rad;
  } else if (he.has_std) {
    // Priors: hand-eye std combined with the arm's repeatability (the model's own error is not known here).
    o.registration.prior_sigma_translation_m = std::hypot(he.std_translation_m, kRobotRepeatabilityTranslation_m);
    o.registration.prior_sigma_rotation_rad = std::hypot(he.std_rotation_rad, kRobotRepeatabilityRotation_rad);
  }
  std::unique_ptr<scan::TriMesh> ref;
  Iso3 T_init = Iso3::Identity();
  if (!job.reference.empty()) {
    ref = std::make_unique<scan::TriMesh>(
        scan::reference_object(job.reference, "--reference", find_data_file("objects/bunny.ply")));
    if (!job.reference_pose.empty()) T_init = parse_pose_arg(job.reference_pose, "--reference-pose");
  } else if (!job.reference_pose.empty()) {
    throw InputError("", 0, "--reference-pose", "needs --reference (the object whose start pose it is)");
  }
  // Without --reference-pose the object is found by global registration.
  const scan::Reconstruction rec = scan::reconstruct(frames, he.T_flange_camera, o, ref.get(),
                                                     ref && !job.reference_pose.empty() ? &T_init : nullptr);
  json j = {{"metrobot", version_string()},
            {"frames_dir", job.frames},
            {"frames", frames.size()},
            {"handeye", he_source},
            {"T_flange_camera", pose_json(he.T_flange_camera)},
            {"options", o.to_json()},
            {"seed", o.seed},
            {"frames_note", "robot base frame; T_a_b maps b to a; metres; poses.csv rows are T_base_camera per frame"}};
  j["reconstruction"] = reconstruction_json(rec);
  j["brief_report"] = rec.brief_report();
  OutputSet out(job.output);
  add_outputs(out, rec);
  out.add("reconstruction.json", j.dump(1) + "\n");
  out.commit();
  return j;
}

// ------------------------------------------------------------------ scan run

namespace {

class Reader {
 public:
  Reader(const YAML::Node& root, std::string path) : root_(root), path_(std::move(path)) {}
  YAML::Node section(const std::string& name, const std::set<std::string>& keys) {
    YAML::Node n = root_[name];
    if (!n) return n;
    if (!n.IsMap()) throw InputError(path_, n.Mark().line + 1, name, "expected a mapping");
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (!keys.count(k)) throw InputError(path_, it->first.Mark().line + 1, name + "." + k, "unknown key");
    }
    return n;
  }
  template <class T>
  void get(const YAML::Node& n, const std::string& sec, const std::string& key, T& out) {
    if (!n || !n[key]) return;
    const YAML::Node v = n[key];
    lines_[sec + "." + key] = v.Mark().line + 1;
    try {
      out = v.as<T>();
    } catch (const YAML::Exception&) {
      throw InputError(path_, v.Mark().line + 1, sec + "." + key, "wrong type", YAML::Dump(v));
    }
  }
  void get_vec(const YAML::Node& n, const std::string& sec, const std::string& key, Vec3& a, Vec3* b) {
    if (!n || !n[key]) return;
    std::vector<double> v;
    get(n, sec, key, v);
    const size_t want = b ? 6 : 3;
    if (v.size() != want)
      throw InputError(path_, n[key].Mark().line + 1, sec + "." + key, fmt::format("expected {} numbers", want));
    a = Vec3(v[0], v[1], v[2]);
    if (b) *b = Vec3(v[3], v[4], v[5]);
  }
  int line(const std::string& field) const {
    auto it = lines_.find(field);
    return it == lines_.end() ? 0 : it->second;
  }
  const std::string& path() const { return path_; }

 private:
  YAML::Node root_;
  std::string path_;
  std::map<std::string, int> lines_;
};

}  // namespace

ScanRunConfig ScanRunConfig::from_yaml(const std::string& path) {
  YAML::Node root = load_yaml_file(path);
  if (!root.IsMap()) throw InputError(path, 1, "", "expected a mapping at the top level");
  static const std::set<std::string> top = {"scan", "object", "camera", "trajectory", "handeye",
                                            "robot", "reconstruction", "evaluation"};
  for (auto it = root.begin(); it != root.end(); ++it)
    if (!top.count(it->first.as<std::string>()))
      throw InputError(path, it->first.Mark().line + 1, it->first.as<std::string>(), "unknown key");
  ScanRunConfig c;
  c.source = path;
  c.id = fs::path(path).stem().string();
  Reader r(root, path);
  auto s = r.section("scan", {"id", "seed"});
  r.get(s, "scan", "id", c.id);
  r.get(s, "scan", "seed", c.seed);
  s = r.section("object", {"mesh", "size_m", "pose"});
  r.get(s, "object", "mesh", c.object);
  r.get(s, "object", "size_m", c.object_size_m);
  r.get_vec(s, "object", "pose", c.object_xyz, &c.object_rpy);
  s = r.section("camera", {"model", "min_range_m", "max_range_m", "noise"});
  r.get(s, "camera", "model", c.camera);
  r.get(s, "camera", "min_range_m", c.min_range_m);
  r.get(s, "camera", "max_range_m", c.max_range_m);
  r.get(s, "camera", "noise", c.camera_noise);
  s = r.section("trajectory", {"type", "latitude", "latitudes", "radius", "count"});
  r.get(s, "trajectory", "type", c.trajectory);
  r.get(s, "trajectory", "latitude", c.latitude_rad);
  r.get(s, "trajectory", "latitudes", c.latitudes_rad);
  r.get(s, "trajectory", "radius", c.radius_m);
  r.get(s, "trajectory", "count", c.count);
  s = r.section("handeye", {"truth", "error_translation_m", "error_rotation_rad", "calibrate", "method",
                            "calibration_azimuths", "calibration_latitudes", "calibration_rolls", "calibration_tilt",
                            "calibration_radius_m"});
  r.get_vec(s, "handeye", "truth", c.handeye_xyz, &c.handeye_rpy);
  r.get(s, "handeye", "error_translation_m", c.handeye_error_translation_m);
  r.get(s, "handeye", "error_rotation_rad", c.handeye_error_rotation_rad);
  r.get(s, "handeye", "calibrate", c.calibrate);
  r.get(s, "handeye", "method", c.handeye_method);
  r.get(s, "handeye", "calibration_azimuths", c.calibration_azimuths);
  r.get(s, "handeye", "calibration_latitudes", c.calibration_latitudes_rad);
  r.get(s, "handeye", "calibration_rolls", c.calibration_rolls_rad);
  r.get(s, "handeye", "calibration_tilt", c.calibration_tilt_rad);
  r.get(s, "handeye", "calibration_radius_m", c.calibration_radius_m);
  s = r.section("robot", {"urdf", "true_urdf", "placement", "sigma_translation_m", "sigma_rotation_rad", "model_error_m",
                          "time_scale"});
  r.get(s, "robot", "urdf", c.robot);
  r.get(s, "robot", "true_urdf", c.true_robot);
  // Relative robot paths: relative to the configuration file first, then to
  // the working directory; kept absolute (the resume check compares them).
  for (std::string* p : {&c.robot, &c.true_robot})
    if (!p->empty() && (p->find('/') != std::string::npos || p->find('.') != std::string::npos)) {
      const fs::path by_config = fs::path(path).parent_path() / *p;
      if (fs::path(*p).is_relative() && fs::exists(by_config)) *p = fs::weakly_canonical(by_config).string();
      else if (fs::exists(*p)) *p = fs::weakly_canonical(*p).string();
    }
  r.get(s, "robot", "placement", c.placement);
  r.get(s, "robot", "sigma_translation_m", c.robot_sigma_translation_m);
  r.get(s, "robot", "sigma_rotation_rad", c.robot_sigma_rotation_rad);
  r.get(s, "robot", "model_error_m", c.model_error_m);
  r.get(s, "robot", "time_scale", c.time_scale);
  s = r.section("reconstruction", {"method", "voxel_m", "icp_max_correspondence_m", "tukey_k_m", "tsdf_voxel_m",
                                   "tsdf_truncation_m", "prior_sigma_translation_m", "prior_sigma_rotation_rad",
                                   "noise_floor"});
  {
    std::string method = to_string(c.reconstruction.registration.method);
    r.get(s, "reconstruction", "method", method);
    c.reconstruction.registration.method =
        scan::registration_method_from_string(method, "reconstruction.method");
    r.get(s, "reconstruction", "voxel_m", c.reconstruction.registration.preprocess.voxel_m);
    r.get(s, "reconstruction", "icp_max_correspondence_m", c.reconstruction.registration.icp.max_correspondence_m);
    r.get(s, "reconstruction", "tukey_k_m", c.reconstruction.registration.icp.tukey_k_m);
    r.get(s, "reconstruction", "tsdf_voxel_m", c.reconstruction.fusion.voxel_m);
    r.get(s, "reconstruction", "tsdf_truncation_m", c.reconstruction.fusion.truncation_m);
    r.get(s, "reconstruction", "prior_sigma_translation_m", c.reconstruction.registration.prior_sigma_translation_m);
    r.get(s, "reconstruction", "prior_sigma_rotation_rad", c.reconstruction.registration.prior_sigma_rotation_rad);
    c.priors_given = s && (s["prior_sigma_translation_m"] || s["prior_sigma_rotation_rad"]);
    r.get(s, "reconstruction", "noise_floor", c.noise_floor);
  }
  s = r.section("evaluation", {"samples"});
  r.get(s, "evaluation", "samples", c.evaluation_samples);
  try {
    c.validate();
  } catch (const InputError& e) {
    // The processing options name their own fields: give the YAML key the user typed.
    static const std::map<std::string, std::string> yaml_key = {
        {"registration.preprocess.voxel_m", "reconstruction.voxel_m"},
        {"registration.icp.max_correspondence_m", "reconstruction.icp_max_correspondence_m"},
        {"registration.icp.tukey_k_m", "reconstruction.tukey_k_m"},
        {"fusion.voxel_m", "reconstruction.tsdf_voxel_m"},
        {"fusion.truncation_m", "reconstruction.tsdf_truncation_m"},
        {"registration.prior_sigma_translation_m", "reconstruction.prior_sigma_translation_m"},
        {"registration.prior_sigma_rotation_rad", "reconstruction.prior_sigma_rotation_rad"}};
    const auto k = yaml_key.find(e.field());
    const std::string field = k == yaml_key.end() ? e.field() : k->second;
    throw InputError(path, r.line(field), field, e.message(), e.value());
  }
  c.reconstruction.seed = c.seed;
  return c;
}

void ScanRunConfig::validate() const {
  auto bad = [](const std::string& f, const std::string& m, double v) {
    throw InputError("", 0, f, m, fmt::format("{}", v));
  };
  if (object_size_m < 0) bad("object.size_m", "must be >= 0", object_size_m);
  if (min_range_m <= 0) bad("camera.min_range_m", "must be > 0", min_range_m);
  if (trajectory != "ring" && trajectory != "half-sphere")
    throw InputError("", 0, "trajectory.type", "expected ring or half-sphere", trajectory);
  if (radius_m <= 0) bad("trajectory.radius", "must be > 0", radius_m);
  if (count < 2) bad("trajectory.count", "must be >= 2", count);
  if (handeye_error_translation_m < 0) bad("handeye.error_translation_m", "must be >= 0", handeye_error_translation_m);
  if (handeye_error_rotation_rad < 0) bad("handeye.error_rotation_rad", "must be >= 0", handeye_error_rotation_rad);
  if (calibration_azimuths < 3) bad("handeye.calibration_azimuths", "must be >= 3", calibration_azimuths);
  if (calibration_latitudes_rad.empty())
    throw InputError("", 0, "handeye.calibration_latitudes", "needs at least one latitude (rad)");
  for (double l : calibration_latitudes_rad)
    if (!(l > 0 && l <= M_PI / 2)) bad("handeye.calibration_latitudes", "latitudes must be in (0, pi/2] rad", l);
  if (calibration_rolls_rad.empty()) throw InputError("", 0, "handeye.calibration_rolls", "needs at least one roll (0: none)");
  for (double v : calibration_rolls_rad)
    if (!(std::abs(v) <= M_PI)) bad("handeye.calibration_rolls", "rolls must be in [-pi, pi] rad", v);
  if (!(calibration_tilt_rad >= 0 && calibration_tilt_rad < 0.7))
    bad("handeye.calibration_tilt", "must be in [0, 0.7) rad (the target must stay in view)", calibration_tilt_rad);
  if (!(calibration_radius_m > 0)) bad("handeye.calibration_radius_m", "must be > 0", calibration_radius_m);

  if (placement != "runner" && placement != "direct")
    throw InputError("", 0, "robot.placement", "expected runner or direct", placement);
  if (!true_robot.empty() && placement != "runner")
    throw InputError("", 0, "robot.true_urdf", "needs placement: runner (direct placement has no kinematics)", true_robot);
  if (time_scale <= 0) bad("robot.time_scale", "must be > 0", time_scale);
  if (!(robot_sigma_translation_m >= 0 && std::isfinite(robot_sigma_translation_m)))
    bad("robot.sigma_translation_m", "must be >= 0 m (per axis at the flange)", robot_sigma_translation_m);
  if (!(robot_sigma_rotation_rad >= 0 && std::isfinite(robot_sigma_rotation_rad)))
    bad("robot.sigma_rotation_rad", "must be >= 0 rad (per axis at the flange)", robot_sigma_rotation_rad);
  if (!(model_error_m == -1 || (model_error_m >= 0 && std::isfinite(model_error_m))))
    bad("robot.model_error_m", "must be >= 0 m (or -1: from calibration.json, else a nominal model's)", model_error_m);
  if (handeye_method != "park" && handeye_method != "daniilidis" && handeye_method != "shah" &&
      handeye_method != "refined")
    throw InputError("", 0, "handeye.method", "must be park, daniilidis, shah or refined", handeye_method);
  if (evaluation_samples < 1000) bad("evaluation.samples", "must be >= 1000", evaluation_samples);
  reconstruction.validate();
}

json ScanRunConfig::to_json() const {
  return {{"id", id},
          {"seed", seed},
          {"object", {{"mesh", object}, {"size_m", object_size_m},
                      {"pose", {object_xyz.x(), object_xyz.y(), object_xyz.z(), object_rpy.x(), object_rpy.y(),
                                object_rpy.z()}}}},
          {"camera", {{"model", camera}, {"min_range_m", min_range_m}, {"max_range_m", max_range_m},
                      {"noise", camera_noise}}},
          {"trajectory", {{"type", trajectory}, {"latitude", latitude_rad}, {"latitudes", latitudes_rad},
                          {"radius", radius_m}, {"count", count}}},
          {"handeye", {{"truth", {handeye_xyz.x(), handeye_xyz.y(), handeye_xyz.z(), handeye_rpy.x(),
                                  handeye_rpy.y(), handeye_rpy.z()}},
                       {"error_translation_m", handeye_error_translation_m},
                       {"error_rotation_rad", handeye_error_rotation_rad},
                       {"calibrate", calibrate},
                       {"method", handeye_method},
                       {"calibration_azimuths", calibration_azimuths},
                       {"calibration_latitudes", calibration_latitudes_rad},
                       {"calibration_rolls", calibration_rolls_rad},
                       {"calibration_tilt", calibration_tilt_rad},
                       {"calibration_radius_m", calibration_radius_m}}},
          {"robot", {{"urdf", robot}, {"true_urdf", true_robot}, {"placement", placement}, {"sigma_translation_m", robot_sigma_translation_m},
                     {"sigma_rotation_rad", robot_sigma_rotation_rad}, {"model_error_m", model_error_m}, {"time_scale", time_scale}}},
          {"reconstruction", reconstruction.to_json()},
          {"noise_floor", noise_floor},
          {"evaluation", {{"samples", evaluation_samples}}}};
}

namespace {

/// The simulated arm: the model the software believes (it plans with it and
/// reports FK(believed, q)) and the robot that really moves (FK of the true
/// chain, expressed in the believed base frame through the base registration
/// a cell survey gives; see survey_cell()). Without a true robot both are
/// the believed model.
struct SimArm {
  const KinematicChain* believed = nullptr;
  const KinematicChain* truth = nullptr;  ///< nullptr: the believed model is exact
  Iso3 T_world_truebase = Iso3::Identity();
  Iso3 T_tool = Iso3::Identity();  ///< believed flange -> true flange (constant part of the tool error)
  Iso3 true_flange(const Eigen::VectorXd& q) const {
    return truth ? Iso3(T_world_truebase * forward_kinematics(*truth, q)) : forward_kinematics(*believed, q);
  }
  Iso3 believed_flange(const Eigen::VectorXd& q) const { return forward_kinematics(*believed, q); }
};

/// The depth camera's section for the registry (devices/depth_camera_device.hpp):
/// the camera, the object in the base frame and the hand-eye truth of the
/// configuration; the frames record the flange pose with the robot's noise.
dev::DeviceConfig depth_camera_config(const ScanRunConfig& cfg) {
  dev::DeviceConfig d;
  d.section = {{"camera", cfg.camera},
               {"min_range_m", cfg.min_range_m},
               {"max_range_m", cfg.max_range_m},
               {"noise", cfg.camera_noise},
               {"object", cfg.object},
               {"object_size_m", cfg.object_size_m},
               {"object_pose", {cfg.object_xyz.x(), cfg.object_xyz.y(), cfg.object_xyz.z(), cfg.object_rpy.x(),
                                cfg.object_rpy.y(), cfg.object_rpy.z()}},
               {"T_tool_camera", {cfg.handeye_xyz.x(), cfg.handeye_xyz.y(), cfg.handeye_xyz.z(), cfg.handeye_rpy.x(),
                                  cfg.handeye_rpy.y(), cfg.handeye_rpy.z()}},
               {"sigma_translation_m", cfg.robot_sigma_translation_m},
               {"sigma_rotation_rad", cfg.robot_sigma_rotation_rad},
               {"seed", cfg.seed}};
  d.source = cfg.source;
  d.bunny_path = find_data_file("objects/bunny.ply");
  return d;
}

json metrics_json(const scan::QualityMetrics& q) {
  json f = json::array();
  for (const auto& s : q.fscores)
    f.push_back({{"threshold_m", s.threshold_m}, {"precision", s.precision}, {"recall", s.recall},
                 {"fscore", s.fscore}});
  return {{"accuracy_mean_m", q.accuracy.mean_m},   {"accuracy_p95_m", q.accuracy.p95_m},
          {"completeness_mean_m", q.completeness.mean_m}, {"completeness_p95_m", q.completeness.p95_m},
          {"chamfer_m", q.chamfer_m},               {"hausdorff95_m", q.hausdorff95_m},
          {"fscores", f}};
}

json evaluation_json(const scan::EvaluationResult& e) {
  json j = {{"absolute", metrics_json(e.absolute)},
            {"reconstruction_points", e.reconstruction_points},
            {"reference_samples", e.reference_samples},
            {"observed_samples", e.observed_samples},
            {"masked", e.masked},
            {"brief_report", e.brief_report()}};
  if (e.has_aligned) {
    j["aligned"] = metrics_json(e.aligned);
    j["T_reference_reconstruction"] = pose_json(e.T_reference_reconstruction);
  }
  return j;
}

double fscore_at(const scan::QualityMetrics& q, double tau) {
  for (const auto& s : q.fscores)
    if (std::abs(s.threshold_m - tau) < 1e-9) return s.fscore;
  return NAN;
}

}  // namespace

ModelError believed_model_error(const ScanRunConfig& cfg, const std::string& believed_urdf, double lever_m) {
  ModelError m;
  const double lever = std::max(lever_m, 0.3);
  if (cfg.model_error_m >= 0) {
    m.translation_m = cfg.model_error_m;
    m.source = "robot.model_error_m";
  } else if (cfg.placement == "direct") {
    m.source = "direct placement (no kinematic model)";
  } else {
    m = model_error_of(believed_urdf, lever_m);
  }
  m.rotation_rad = m.translation_m / lever;
  return m;
}

RegistrationPriors registration_priors(const ScanRunConfig& cfg, const ModelError& model, double he_t, double he_r) {
  RegistrationPriors p;
  if (cfg.priors_given) {
    p.translation_m = cfg.reconstruction.registration.prior_sigma_translation_m;
    p.rotation_rad = cfg.reconstruction.registration.prior_sigma_rotation_rad;
    p.source = "reconstruction.prior_sigma_translation_m / prior_sigma_rotation_rad";
    return p;
  }
  p.translation_m = std::sqrt(he_t * he_t + cfg.robot_sigma_translation_m * cfg.robot_sigma_translation_m +
                              model.translation_m * model.translation_m);
  p.rotation_rad = std::sqrt(he_r * he_r + cfg.robot_sigma_rotation_rad * cfg.robot_sigma_rotation_rad +
                             model.rotation_rad * model.rotation_rad);
  // Never exactly zero (the pose graph needs finite information).
  p.translation_m = std::max(p.translation_m, 1e-6);
  p.rotation_rad = std::max(p.rotation_rad, 1e-6);
  p.source = fmt::format("hand-eye {:.3f} mm / {:.3f} mrad, robot noise {:.3f} mm / {:.3f} mrad, model error {:.3f} mm / "
                         "{:.3f} mrad ({}), in quadrature",
                         1e3 * he_t, 1e3 * he_r, 1e3 * cfg.robot_sigma_translation_m, 1e3 * cfg.robot_sigma_rotation_rad,
                         1e3 * model.translation_m, 1e3 * model.rotation_rad, model.source);
  return p;
}

json run_scan_campaign(const ScanRunConfig& cfg, const std::string& output, const std::atomic<bool>* stop) {
  cfg.validate();
  const auto t0 = std::chrono::steady_clock::now();
  json timing = json::object();
  // --- world: object, camera, hand-eye truth and initial error
  scan::TriMesh object = scan::reference_object(cfg.object, "object.mesh", find_data_file("objects/bunny.ply"));
  if (cfg.object_size_m > 0) object = scan::scaled_to_size(object, cfg.object_size_m);
  const Iso3 T_base_object = make_transform(cfg.object_xyz, cfg.object_rpy);
  const scan::TriMesh object_base = scan::transformed(object, T_base_object);
  const scan::MeshBvh scene(object_base);
  scan::DepthCameraModel cam = scan::DepthCameraModel::preset(cfg.camera, "camera.model");
  cam.intrinsics.min_range_m = cfg.min_range_m;
  if (cfg.max_range_m > 0) cam.intrinsics.max_range_m = cfg.max_range_m;
  cam.noise = cfg.camera_noise;
  cam.validate();
  const Iso3 X_true = make_transform(cfg.handeye_xyz, cfg.handeye_rpy);
  Rng rng_error(cfg.seed * 7 + 1);
  const Iso3 X_initial =
      scan::hand_eye_with_error(X_true, cfg.handeye_error_translation_m, cfg.handeye_error_rotation_rad, rng_error);
  json report = {{"metrobot", version_string()}, {"config", cfg.to_json()}, {"seed", cfg.seed}};
  const auto he_err = [&](const Iso3& X, const Iso3& reference) {
    const auto e = handeye::pose_error(X, reference);
    return json{{"translation_m", e.translation_m}, {"rotation_rad", e.rotation_rad}};
  };
  report["handeye"] = {{"T_flange_camera_truth", pose_json(X_true)},
                       {"T_flange_camera_initial", pose_json(X_initial)},
                       {"initial_error", he_err(X_initial, X_true)}};

  // --- the arm: the believed model and, if given, the true robot under it
  std::unique_ptr<RobotModel> model, true_model;
  std::unique_ptr<KinematicChain> chain, true_chain;
  const plan::Environment free_space;  // the scan has no cell: free space around the object
  std::unique_ptr<plan::CollisionWorld> world;
  SimArm arm;
  const bool runner = cfg.placement == "runner";
  const std::string believed_path = runner ? resolve_robot(cfg.robot) : "";
  const std::string true_path = cfg.true_robot.empty() ? "" : resolve_robot(cfg.true_robot);
  // The object's centre in the base frame (the trajectory and the calibration target aim at it).
  const Vec3 centre = T_base_object * (0.5 * (scan::mesh_stats(object).lo + scan::mesh_stats(object).hi));
  const ModelError model_error = believed_model_error(cfg, believed_path, centre.norm());
  if (runner) {
    model = std::make_unique<RobotModel>(RobotModel::from_urdf_file(believed_path));
    const std::string tip = default_tool_link(*model);
    chain = std::make_unique<KinematicChain>(model->chain(tip, "", "robot.urdf"));
    world = std::make_unique<plan::CollisionWorld>(*model, *chain, free_space);
    arm.believed = chain.get();
    json kin = {{"believed_urdf", believed_path}, {"tool_link", tip}};
    if (!cfg.true_robot.empty()) {
      const std::string& tp = true_path;
      true_model = std::make_unique<RobotModel>(RobotModel::from_urdf_file(tp));
      true_chain = std::make_unique<KinematicChain>(true_model->chain(tip, "", "robot.true_urdf"));
      if (true_chain->active_joint_names() != chain->active_joint_names())
        throw InputError(tp, 0, "robot.true_urdf", "its joints differ from robot.urdf's (not the same arm)");
      Rng rng_base(cfg.seed * 7 + 3);
      arm.truth = true_chain.get();
      const CellSurvey reg = survey_cell(*chain, *true_chain, model_error, cfg.robot_sigma_translation_m,
                                         cfg.robot_sigma_rotation_rad, cfg.source, rng_base);
      arm.T_world_truebase = reg.T_believed_truebase;
      arm.T_tool = reg.T_believedflange_trueflange;
      kin["true_urdf"] = tp;
      kin["base_registration"] = {
          {"method", "cell survey: tracker poses of a flange marker body at random configurations, AX = ZB closed "
                     "form then ML refinement (handeye module, eye-to-hand form)"},
          {"configurations", reg.configurations},
          {"tracker_noise_m", kTrackerNoise_m},
          {"T_believed_truebase", pose_json(reg.T_believed_truebase)},
          {"T_believedflange_trueflange", pose_json(reg.T_believedflange_trueflange)},
          {"rms_residual_m", reg.residual_translation_rms_m},
          {"rms_residual_rad", reg.residual_rotation_rms_rad},
          {"sigma0", reg.sigma0},
          {"brief_report", reg.brief},
          {"note", "the believed base frame in the cell, from a simulated tracker survey with its noise (B: how the "
                   "true robot sits in the frame the user works in; E: the constant tool part the hand-eye "
                   "transform absorbs, used for scoring only)"}};
    }
    kin["model_error"] = {{"translation_m", model_error.translation_m},
                          {"rotation_rad", model_error.rotation_rad},
                          {"source", model_error.source}};
    report["kinematics"] = kin;
  }

  // --- hand-eye calibration (the handeye module's solver)
  Iso3 X_used = X_initial;
  // Hand-eye uncertainty: the configured error until a calibration gives its std.
  double he_std_t = cfg.handeye_error_translation_m, he_std_r = cfg.handeye_error_rotation_rad;
  if (cfg.calibrate) {
    auto tc = std::chrono::steady_clock::now();
    handeye::SimulationOptions so;
    so.X = X_true;
    // One robot noise model for the whole scan: the calibration poses get the
    // same repeatability as the scan frames (camera noise: the module's model).
    so.noise.robot_translation_m = cfg.robot_sigma_translation_m;
    so.noise.robot_rotation_rad = cfg.robot_sigma_rotation_rad;
    so.azimuths = cfg.calibration_azimuths;
    so.latitudes_rad = cfg.calibration_latitudes_rad;
    so.rolls_rad = cfg.calibration_rolls_rad;
    so.cycle_rolls = false;  // every station at every roll
    so.tilt_rad = cfg.calibration_tilt_rad;
    so.radius_m = cfg.calibration_radius_m;
    Rng rng_cal(cfg.seed * 7 + 2);
    handeye::PoseData measured;
    json cal_info = json::object();
    Iso3 target_believed = Iso3::Identity(), target_true = Iso3::Identity();  // runner: the calibration target
    if (runner) {
      // The robot carries the camera to the stations around a target placed
      // where the object will be (before the object is): IK on the believed
      // model aiming the camera it believes it has; the camera sees the
      // target from where the true robot really is; the robot reports its
      // believed FK. Both with the noise model's noise.
      // The target stands where the user believes it is (Z: at the object's
      // place, the stations aim at it); where it really is differs by a
      // placement error (3 mm / 10 mrad per axis, seeded) that only the
      // camera sees. The solver estimates T_base_target with X.
      const Iso3 Z = make_transform(centre, Vec3(0, 0, 0.3));  // T_base_target as placed (believed)
      Rng rng_target(cfg.seed * 7 + 5);
      const Iso3 Z_true = handeye::perturb_pose(Z, 0.01, 0.003, rng_target);
      target_believed = Z;
      target_true = Z_true;
      plan::ReachabilityOptions ro;
      ro.T_tip_sensor = X_initial;
      ro.free_rotation = false;  // the station's roll is part of the design
      plan::ReachabilityChecker checker(*chain, *world, ro);
      Eigen::VectorXd q_prev = default_home(*chain);
      json unreachable = json::array();
      const std::vector<Iso3> st = handeye::half_sphere_stations(so);
      int rerolled = 0;
      for (size_t k = 0; k < st.size(); ++k) {
        // The design's roll first; if the arm cannot take it, the nearest roll
        // about the optical axis it can (the station's view is unchanged).
        // One stream per station for IK and for noise: station k's draws do
        // not depend on which earlier stations were reachable (so runs
        // believing different models see the same noise where they can).
        Rng rng_ik(cfg.seed * 7 + 4 + 1000003ul * (k + 1));
        Rng rng_noise(cfg.seed * 7 + 2 + 1000003ul * (k + 1));
        plan::WaypointResult w;
        for (double d : {0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 2.0, -2.0, 2.5, -2.5, M_PI}) {
          const Iso3 T = Z * st[k] * Iso3(Eigen::AngleAxisd(d, Vec3::UnitZ()));
          w = checker.check({int(k), T}, q_prev, rng_ik);
          if (w.verdict == plan::Verdict::Reachable) {
            rerolled += d != 0.0;
            break;
          }
        }
        if (w.verdict != plan::Verdict::Reachable) {
          unreachable.push_back({{"station", k}, {"reason", w.reason}});
          continue;
        }
        q_prev = w.q;
        const Iso3 C_true = (arm.true_flange(w.q) * X_true).inverse() * Z_true;
        measured.T_camera_target.push_back(
            handeye::perturb_pose(C_true, so.noise.camera_rotation_rad, so.noise.camera_translation_m, rng_noise));
        measured.T_base_flange.push_back(handeye::perturb_pose(arm.believed_flange(w.q), so.noise.robot_rotation_rad,
                                                               so.noise.robot_translation_m, rng_noise));
      }
      measured.robot_source = "simulated robot (believed FK at the reached joints)";
      measured.camera_source = "simulated camera (true robot pose, target at the object's place)";
      cal_info = {{"stations", st.size()}, {"reached", measured.T_base_flange.size()}, {"rerolled", rerolled},
                  {"unreachable", unreachable},
                  {"T_base_target_believed", pose_json(Z)}};
      if (measured.T_base_flange.size() < 6)
        throw InputError(cfg.source, 0, "handeye.calibration_radius_m",
                         fmt::format("only {} of {} calibration stations are reachable (need >= 6)",
                                     measured.T_base_flange.size(), st.size()));
    } else {
      measured = handeye::simulate_half_sphere(so, rng_cal).measured;
    }
    handeye::SolveOptions sol;
    sol.method = handeye::method_from_string(cfg.handeye_method, "handeye.method");
    sol.noise = so.noise;  // the same model the poses were drawn with (robot noise: robot.sigma_*)
    const handeye::HandEyeResult he = handeye::solve_hand_eye(measured, sol);
    X_used = he.X;
    if (he.has_covariance) {
      const auto& sd = he.std_X;
      const double sr = std::sqrt((sd[0] * sd[0] + sd[1] * sd[1] + sd[2] * sd[2]) / 3);
      const double stt = std::sqrt((sd[3] * sd[3] + sd[4] * sd[4] + sd[5] * sd[5]) / 3);
      he_std_t = stt;
      he_std_r = sr;
    }
    cal_info["poses"] = measured.T_base_flange.size();
    cal_info["method"] = he.method;
    cal_info["T_flange_camera"] = pose_json(he.X);
    if (runner) {
      // Where the calibration found the target, against where the user
      // placed it (they differ by the simulated placement error) and, for
      // scoring only, where it really stood.
      cal_info["T_base_target_estimated"] = pose_json(he.Z);
      cal_info["target_offset_from_believed_m"] = (he.Z.translation() - target_believed.translation()).norm();
      cal_info["target_error_vs_truth_m"] = (he.Z.translation() - target_true.translation()).norm();
    }
    cal_info["error"] = he_err(he.X, X_true);
    cal_info["brief_report"] = he.brief_report();
    report["handeye"]["calibration"] = cal_info;
    timing["handeye_s"] = seconds_since(tc);
  }
  report["handeye"]["used_error"] = he_err(X_used, X_true);
  if (arm.truth) {
    // With a kinematic error the hand-eye estimate also absorbs the constant
    // tool error E: its error against E X_true is the hand-eye's own.
    report["handeye"]["used_error_vs_model_equivalent"] = he_err(X_used, arm.T_tool * X_true);
    report["handeye"]["initial_error_vs_model_equivalent"] = he_err(X_initial, arm.T_tool * X_true);
  }
  // Camera-pose priors of the pose graph: hand-eye + robot noise + the believed model's own error.
  const RegistrationPriors priors = registration_priors(cfg, model_error, he_std_t, he_std_r);
  const double prior_t = priors.translation_m, prior_r = priors.rotation_rad;
  scan::ReconstructOptions ropt = cfg.reconstruction;
  ropt.registration.prior_sigma_translation_m = prior_t;
  ropt.registration.prior_sigma_rotation_rad = prior_r;
  report["registration_priors"] = {{"translation_m", prior_t}, {"rotation_rad", prior_r}, {"source", priors.source}};

  // --- trajectory: camera stations around the object centre
  const std::vector<Iso3> stations =
      cfg.trajectory == "ring" ? scan::ring_camera_poses(centre, cfg.latitude_rad, cfg.radius_m, cfg.count)
                               : scan::half_sphere_camera_poses(centre, cfg.latitudes_rad, cfg.radius_m, cfg.count);

  // --- campaign on the runner
  auto tr = std::chrono::steady_clock::now();
  const std::string campaign_dir = (fs::path(output) / "campaign").string();
  // A journal already there: the same configuration resumes (measured frames
  // are kept, the rest is measured; every draw depends on the seed and the
  // waypoint only, so the result is the one an uninterrupted run gives);
  // another configuration is refused.
  // The hash covers what the frames depend on: the configuration without the
  // processing sections (a resume may reconstruct differently) and the
  // contents of the robot files (a regenerated URDF at the same path is another robot).
  json frames_definition = cfg.to_json();
  for (const char* k : {"reconstruction", "evaluation", "noise_floor"}) frames_definition.erase(k);
  if (runner) {
    frames_definition["believed_urdf_sha256"] = sha256_file(believed_path);
    if (!true_path.empty()) frames_definition["true_urdf_sha256"] = sha256_file(true_path);
  }
  if (fs::exists(cfg.object)) frames_definition["object_sha256"] = sha256_file(cfg.object);
  // The campaign store (execution/campaign_store.hpp) decides: the same
  // definition resumes, another is refused naming what changed.
  exec::StoreOptions store;
  store.flag = "--output";
  store.refusal_field = "config_hash";
  store.record = {{"kind", "scan"}};
  const std::string config_hash = exec::definition_hash(frames_definition);
  bool resuming = false;
  if (!runner && fs::exists(fs::path(campaign_dir) / "data") && !fs::is_empty(fs::path(campaign_dir) / "data"))
    throw InputError(output, 0, "--output", "already holds scan frames (direct placement cannot resume); use a new directory");
  const bool output_existed = fs::exists(output);
  ensure_directory(output);
  // What an interrupted run returns (nothing else is written; the same call resumes).
  const auto paused_report = [&](int measured, int remaining) {
    return json{{"paused", true},
                {"seed", cfg.seed},
                {"campaign", {{"dir", campaign_dir}, {"measured", measured}, {"remaining", remaining}}}};
  };
  std::vector<exec::CampaignWaypoint> waypoints;
  json campaign = {{"placement", cfg.placement}, {"dir", campaign_dir}};
  if (runner) {
    std::vector<plan::MeasurementPose> poses;
    for (size_t k = 0; k < stations.size(); ++k) poses.push_back({int(k), stations[k]});
    plan::TrajectoryPlanOptions po;
    po.seed = cfg.seed;
    po.planner.seed = cfg.seed;
    po.reachability.T_tip_sensor = X_used;  // the robot aims the camera it believes it carries
    po.reachability.free_rotation = true;   // roll about the optical axis is free
    const Eigen::VectorXd home = default_home(*chain);
    const plan::TrajectoryPlan tp = plan::plan_trajectory(*chain, *world, poses, home, po);
    for (size_t k = 0; k < poses.size(); ++k) {
      exec::CampaignWaypoint w;
      w.id = int(k);
      w.reachable = tp.waypoints[k].verdict == plan::Verdict::Reachable;
      w.reason = tp.waypoints[k].reason;
      w.T_base_tool = stations[k];
      if (w.reachable) {
        w.q = tp.waypoints[k].q;
        w.path = tp.paths[k].points;
      }
      waypoints.push_back(std::move(w));
    }
    if (tp.reachable == 0) {
      // Nothing to measure: say which views and why, before a journal or a frame exists.
      std::error_code ec;
      if (!output_existed && fs::is_empty(output, ec)) fs::remove(output, ec);  // nothing half-written
      std::string why;
      for (const auto& w : waypoints)
        why += fmt::format("\n  view {} (camera at [{:.3f}, {:.3f}, {:.3f}] m): {}", w.id, w.T_base_tool.translation().x(),
                           w.T_base_tool.translation().y(), w.T_base_tool.translation().z(), w.reason);
      throw InputError(cfg.source, 0, "trajectory",
                       fmt::format("none of the {} views of the {} trajectory is reachable by {} (radius {} m around "
                                   "the object at [{:.3f}, {:.3f}, {:.3f}] m); move the object (object.pose) or change "
                                   "trajectory.radius / latitude:{}",
                                   waypoints.size(), cfg.trajectory, believed_path, cfg.radius_m, centre.x(), centre.y(),
                                   centre.z(), why));
    }
    dev::DriverConfig dopt;
    dopt.section = {{"time_scale", cfg.time_scale}, {"seed", cfg.seed}};
    dopt.source = cfg.source;
    dopt.q_start = home;
    const auto driver = dev::make_driver(dev::DriverType::Simulated, dopt, *chain);
    const auto device = dev::make_device(dev::DeviceType::DepthCamera, depth_camera_config(cfg));
    dev::ArmTruth truth;  // the camera sees from the true flange; the frames record the believed FK
    truth.true_mount = [&arm](const Eigen::VectorXd& q) { return Eigen::Isometry3d(arm.true_flange(q)); };
    truth.reported_mount = [&arm](const Eigen::VectorXd& q) { return Eigen::Isometry3d(arm.believed_flange(q)); };
    dev::attach_arm_truth(*device, std::move(truth));
    exec::OpenedCampaign opened = exec::open_campaign(campaign_dir, frames_definition, store);
    exec::Journal& journal = *opened.journal;
    // No event at all (a kill during the very first append): a fresh start.
    resuming = opened.resuming && !journal.events().empty();
    int stale = 0;
    if (resuming) {
      stale = exec::remove_stale_temp_files((fs::path(campaign_dir) / "data").string());
      spdlog::info("scan {}: resuming the campaign in {} ({} partial file(s) removed)", cfg.id, campaign_dir, stale);
    }
    journal.append(resuming ? "resumed" : "started", -1,
                   {{"kind", "scan"}, {"driver", driver->name()}, {"device", device->name()}, {"seed", cfg.seed},
                    {"config_hash", config_hash}, {"recovered_bytes", journal.recovered_bytes()},
                    {"removed_temp_files", stale}});
    std::vector<int> ids;
    for (const auto& w : waypoints) ids.push_back(w.id);
    const auto before = exec::replay(journal.events(), ids);
    exec::RunnerContext ctx;
    ctx.campaign_id = cfg.id;
    ctx.journal_dir = campaign_dir;
    ctx.stop_flag = stop;
    const exec::RunSummary sum = exec::run_waypoints(waypoints, *driver, *device, journal, exec::ExecutionOptions{}, ctx);
    const auto after = exec::replay(journal.events(), ids);
    if (sum.paused) {
      // Interrupted: the frames measured so far are in the journal; the same command resumes.
      return paused_report(int(after.measured.size()), sum.remaining);
    }
    campaign["reachable"] = tp.reachable;
    campaign["measured"] = after.measured.size();
    campaign["skipped"] = after.skipped.size();
    campaign["failed"] = after.failed.size();
    campaign["measured_this_run"] = sum.measured;
    if (resuming) campaign["resumed_with_measured"] = before.measured.size();
    json reasons = json::array();
    for (const auto& w : waypoints)
      if (!w.reachable) reasons.push_back({{"waypoint", w.id}, {"reason", w.reason}});
    campaign["unreachable"] = reasons;
  } else {
    // Direct placement: the flange is put where the camera station needs it
    // (T_base_flange = T_base_camera * X_used^-1), no robot, no planning.
    const auto device = dev::make_device(dev::DeviceType::DepthCamera, depth_camera_config(cfg));
    const std::string data = (fs::path(campaign_dir) / "data").string();
    fs::create_directories(data);
    int measured = 0;
    for (size_t k = 0; k < stations.size(); ++k) {
      exec::MeasurementRequest req;
      req.waypoint_id = int(k);
      req.T_base_tool = stations[k] * X_used.inverse();
      req.q = Eigen::VectorXd::Zero(0);
      req.data_dir = data;
      measured += device->measure(req).status == exec::MeasureStatus::Ok;
    }
    campaign["measured"] = measured;
    campaign["note"] = "direct placement: flange poses set from the stations, no robot kinematics or planning";
  }
  timing["campaign_s"] = seconds_since(tr);
  report["campaign"] = campaign;

  // --- reconstruction with the hand-eye the robot believes in
  auto tp0 = std::chrono::steady_clock::now();
  if (stop && stop->load())  // Ctrl-C after the last frame: the campaign is complete, a rerun reconstructs
    return paused_report(campaign["measured"].get<int>(), 0);
  const auto frames = scan::read_frames((fs::path(campaign_dir) / "data").string());
  for (const auto& f : frames)
    if (f.index < 0 || size_t(f.index) >= stations.size())
      throw InputError((fs::path(campaign_dir) / "data").string(), 0, "index",
                       fmt::format("frame {} is not a station of this configuration ({} stations)", f.index,
                                   stations.size()));
  // Where each frame's flange really was (the truth every check below compares with).
  std::vector<Iso3> true_flange;
  for (const auto& f : frames)
    true_flange.push_back(runner ? arm.true_flange(Eigen::Map<const Eigen::VectorXd>(f.q_rad.data(),
                                                                                      Eigen::Index(f.q_rad.size())))
                                 : Iso3(stations[size_t(f.index)] * X_used.inverse()));
  // The object's pose is estimated as a user would (global registration of
  // the reference, then ICP, no start); the truth only scores it.
  ropt.stop = stop;  // Ctrl-C during the reconstruction acts within a unit of work (a frame, an ICP edge)
  // A registration finished before a pause is kept (campaign/registration.json,
  // keyed by the frames, the hand-eye and the options) and not redone on resume.
  const fs::path reg_file = fs::path(campaign_dir) / "registration.json";
  const std::string reg_key = registration_key(frames, X_used, ropt);
  std::vector<Iso3> kept_poses;
  json kept_report;
  if (fs::exists(reg_file)) {
    const json k = json::parse(read_text_file(reg_file.string()), nullptr, false);
    if (k.is_object() && k.value("key", std::string()) == reg_key && k.contains("T_base_camera")) {
      for (const auto& t : k["T_base_camera"]) kept_poses.push_back(from_rows(t.get<std::vector<std::vector<double>>>()));
      kept_report = k["report"];
      ropt.registered_T_base_camera = &kept_poses;
      spdlog::info("scan: registration of these {} frames kept from before the pause", kept_poses.size());
    }
  }
  ropt.on_registered = [&](const scan::RegistrationResult& r) {
    json rows = json::array();
    for (const Iso3& T : r.T_base_camera) rows.push_back(pose_json(T));
    write_file_atomic(reg_file.string(),
                      json{{"key", reg_key}, {"T_base_camera", rows}, {"report", registration_json(r)}}.dump() + "\n");
  };
  scan::Reconstruction rec;
  try {
    rec = scan::reconstruct(frames, X_used, ropt, &object, nullptr);
  } catch (const scan::StopRequested&) {
    return paused_report(campaign["measured"].get<int>(), 0);  // nothing written; a rerun reconstructs
  }
  timing["reconstruction_s"] = seconds_since(tp0);
  report["reconstruction"] = reconstruction_json(rec);
  if (rec.registration.reused) {  // what the registration found, as it was reported before the pause
    report["reconstruction"]["registration"] = kept_report;
    report["reconstruction"]["registration"]["kept_from_before_the_pause"] = true;
  }
  json reliability_issues = json::array();
  {
    const auto e = handeye::pose_error(rec.object.T_base_object, T_base_object);
    report["object_pose"] = {{"method", rec.object.method},
                             {"ok", rec.object.ok},
                             {"T_base_object", rec.object.ok ? pose_json(rec.object.T_base_object) : json(nullptr)},
                             {"T_base_object_truth", pose_json(T_base_object)},
                             {"error_translation_m", rec.object.ok ? json(e.translation_m) : json(nullptr)},
                             {"error_rotation_rad", rec.object.ok ? json(e.rotation_rad) : json(nullptr)}};
    if (!rec.object.ok) {
      report["object_pose"]["failure"] = rec.object.failure;
      reliability_issues.push_back("object pose: " + rec.object.failure);
    }
  }
  // Camera pose errors against the truth (FK(q) * X_true at each frame).
  {
    json errs = json::array();
    double s_prior = 0, s_reg = 0;
    for (size_t k = 0; k < frames.size(); ++k) {
      const Iso3 T_true = true_flange[k] * X_true;
      const double ep = (rec.registration.T_base_camera_prior[k].translation() - T_true.translation()).norm();
      const double er = (rec.registration.T_base_camera[k].translation() - T_true.translation()).norm();
      s_prior += ep * ep;
      s_reg += er * er;
    }
    const double n = double(std::max<size_t>(1, frames.size()));
    report["camera_position_rms_error_m"] = {{"kinematic", std::sqrt(s_prior / n)}, {"registered", std::sqrt(s_reg / n)}};
    if (runner) {
      // The believed model's own error at the scan's joint states (camera
      // origin, true hand-eye): what the kinematics alone get wrong.
      double s_kin = 0, m_kin = 0;
      for (size_t k = 0; k < frames.size(); ++k) {
        const Eigen::Map<const Eigen::VectorXd> q(frames[k].q_rad.data(), Eigen::Index(frames[k].q_rad.size()));
        const double e =
            ((arm.believed_flange(q) * arm.T_tool * X_true).translation() - (true_flange[k] * X_true).translation())
                .norm();
        s_kin += e * e;
        m_kin = std::max(m_kin, e);
      }
      report["kinematics"]["model_error_at_views_m"] = {{"rms", std::sqrt(s_kin / n)}, {"max", m_kin}};
    }
  }

  if (stop && stop->load())  // Ctrl-C during the reconstruction: nothing written, a rerun redoes it
    return paused_report(campaign["measured"].get<int>(), 0);
  // --- evaluation against the reference, in the robot frame (observability from the true views)
  auto te = std::chrono::steady_clock::now();
  scan::MetricsOptions mo;
  mo.reference_samples = cfg.evaluation_samples;
  mo.seed = cfg.seed;
  scan::ViewSet views;
  views.intrinsics = cam.intrinsics;
  for (const Iso3& T_flange : true_flange) views.T_base_camera.push_back(T_flange * X_true);
  const scan::EvaluationResult ev_mesh =
      scan::evaluate_reconstruction(rec.fusion.mesh.vertices_m, object_base, mo, &views);
  report["evaluation"] = {{"mesh", evaluation_json(ev_mesh)}};
  timing["evaluation_s"] = seconds_since(te);
  if (cfg.noise_floor) {
    // The same frames with perfect camera poses, no registration: the noise floor.
    std::vector<scan::DepthFrame> perfect = frames;
    for (size_t k = 0; k < perfect.size(); ++k) perfect[k].T_base_flange = views.T_base_camera[k] * X_true.inverse();
    scan::ReconstructOptions po = ropt;
    po.registration.method = scan::RegistrationMethod::None;
    scan::Reconstruction rp;
    try {
      rp = scan::reconstruct(perfect, X_true, po);
    } catch (const scan::StopRequested&) {
      return paused_report(campaign["measured"].get<int>(), 0);
    }
    const scan::EvaluationResult ep = scan::evaluate_reconstruction(rp.fusion.mesh.vertices_m, object_base, mo, &views);
    report["evaluation"]["noise_floor_mesh"] = evaluation_json(ep);
  }
  report["timing"] = timing;
  report["time_s"] = seconds_since(t0);
  report["reliable"] = reliability_issues.empty();
  report["reliability_issues"] = reliability_issues;
  const auto& abs = ev_mesh.absolute;
  report["summary"] = {{"chamfer_m", abs.chamfer_m},
                       {"fscore_0_5mm", fscore_at(abs, 0.5e-3)},
                       {"fscore_1mm", fscore_at(abs, 1e-3)},
                       {"hausdorff95_m", abs.hausdorff95_m},
                       {"handeye_error_used_translation_m", report["handeye"]["used_error"]["translation_m"]},
                       {"handeye_error_used_rotation_rad", report["handeye"]["used_error"]["rotation_rad"]},
                       {"camera_position_rms_error_kinematic_m", report["camera_position_rms_error_m"]["kinematic"]},
                       {"object_pose_error_m", report["object_pose"]["error_translation_m"]}};
  if (report.contains("kinematics") && report["kinematics"].contains("model_error_at_views_m"))
    report["summary"]["kinematic_model_error_rms_m"] = report["kinematics"]["model_error_at_views_m"]["rms"];
  if (report["handeye"].contains("used_error_vs_model_equivalent")) {
    report["summary"]["handeye_error_model_equivalent_translation_m"] =
        report["handeye"]["used_error_vs_model_equivalent"]["translation_m"];
    report["summary"]["handeye_error_model_equivalent_rotation_rad"] =
        report["handeye"]["used_error_vs_model_equivalent"]["rotation_rad"];
  }

  // --- report
  report::HtmlReport html("metrobot scan: " + cfg.id);
  // Picture: the reconstructed mesh coloured by its distance to the reference (robot frame).
  std::string error_svg;
  if (!rec.fusion.mesh.triangles.empty()) {
    // Vertex clustering on a 2.5 mm grid keeps the picture light (~10k
    // facets for the bunny) without holes; the error is the mean over the
    // cluster's vertices of the exact distance to the reference.
    const auto& M = rec.fusion.mesh;
    const double cell = 2.5e-3;
    std::map<std::array<long, 3>, int> cluster_of;
    std::vector<Vec3> csum;
    std::vector<double> cerr;
    std::vector<int> ccount, vcluster(M.vertices_m.size());
    for (size_t i = 0; i < M.vertices_m.size(); ++i) {
      const Vec3& p = M.vertices_m[i];
      const std::array<long, 3> key{std::lround(p.x() / cell), std::lround(p.y() / cell), std::lround(p.z() / cell)};
      auto [it, fresh] = cluster_of.try_emplace(key, static_cast<int>(csum.size()));
      if (fresh) {
        csum.push_back(Vec3::Zero());
        cerr.push_back(0);
        ccount.push_back(0);
      }
      const int c = it->second;
      vcluster[i] = c;
      csum[c] += p;
      cerr[c] += scene.closest_point(p).distance_m * 1e3;
      ++ccount[c];
    }
    Vec3 mesh_center = Vec3::Zero();
    for (size_t c = 0; c < csum.size(); ++c) {
      csum[c] /= ccount[c];
      cerr[c] /= ccount[c];
      mesh_center += csum[c];
    }
    mesh_center /= std::max<size_t>(1, csum.size());
    std::vector<report::Facet> facets;
    double outward = 0;
    for (const auto& t : M.triangles) {
      const int a = vcluster[t[0]], b = vcluster[t[1]], c = vcluster[t[2]];
      if (a == b || b == c || a == c) continue;
      report::Facet f;
      f.corners = {report::P3{csum[a].x(), csum[a].y(), csum[a].z()}, report::P3{csum[b].x(), csum[b].y(), csum[b].z()},
                   report::P3{csum[c].x(), csum[c].y(), csum[c].z()}};
      f.value = (cerr[a] + cerr[b] + cerr[c]) / 3;
      outward += (csum[b] - csum[a]).cross(csum[c] - csum[a]).dot((csum[a] + csum[b] + csum[c]) / 3 - mesh_center);
      facets.push_back(f);
    }
    if (outward < 0)  // the mesh is wound inwards: flip so that back faces are culled
      for (auto& f : facets) std::swap(f.corners[1], f.corners[2]);
    report::MeshViewOptions mv;
    mv.title = "Distance to the reference (robot frame)";
    mv.value_label = "distance (mm)";
    mv.vmin = 0;
    mv.vmax = 1.0;
    const Vec3 c = T_base_object.translation();
    const Vec3 robot_dir = (Vec3::Zero() - c).normalized();  // seen from the robot's side
    mv.view_azimuth_rad = std::atan2(robot_dir.y(), robot_dir.x()) + 0.5;
    mv.view_elevation_rad = 0.5;
    error_svg = report::mesh_view(facets, mv);
  }
  html.paragraph(fmt::format("Simulated {} scan of {} ({:.0f} mm) with a {} camera, {} views ({}), seed {}.",
                             cfg.trajectory, cfg.object, cfg.object_size_m * 1e3, cam.name, frames.size(),
                             cfg.placement == "runner" ? "Panda on the campaign runner" : "direct flange placement",
                             cfg.seed));
  html.heading("Hand-eye");
  {
    const auto& he = report["handeye"];
    auto he_row = [](const std::string& name, const json& e) {
      return std::vector<std::string>{name, fmt::format("{:.3f}", e["translation_m"].get<double>() * 1e3),
                                      fmt::format("{:.3f}", e["rotation_rad"].get<double>() * 1e3)};
    };
    std::vector<std::vector<std::string>> he_rows = {he_row("initial (vs truth)", he["initial_error"]),
                                                     he_row("used (vs truth)", he["used_error"])};
    if (he.contains("used_error_vs_model_equivalent"))
      he_rows.push_back(he_row("used (vs E X, the truth the believed model can hold)", he["used_error_vs_model_equivalent"]));
    html.table({"hand-eye transform", "translation error (mm)", "rotation error (mrad)"}, he_rows);
  }
  if (!error_svg.empty())
    html.figure(error_svg, "Each facet of the fused mesh coloured by its distance to the reference surface in the "
                           "robot base frame (absolute accuracy: hand-eye and kinematic errors show as a colour "
                           "shift, noise as speckle); scale 0-1 mm.");
  if (report.contains("kinematics") && report["kinematics"].contains("true_urdf")) {
    const auto& k = report["kinematics"];
    html.paragraph(fmt::format(
        "Kinematics: the software believes {}; the simulated arm that moves is {} (its base located in the cell by a "
        "simulated tracker survey of a flange marker body at 16 configurations, fit residual {:.3f} mm RMS). The "
        "believed model puts the camera {:.3f} mm RMS (max {:.3f} mm) away from where it really is at the {} views; "
        "the hand-eye calibration absorbs part of that locally.",
        k["believed_urdf"].get<std::string>(), k["true_urdf"].get<std::string>(),
        1e3 * k["base_registration"]["rms_residual_m"].get<double>(),
        1e3 * k["model_error_at_views_m"]["rms"].get<double>(), 1e3 * k["model_error_at_views_m"]["max"].get<double>(),
        frames.size()));
  }
  html.heading("Reconstruction");
  html.paragraph(rec.brief_report());
  html.heading("Quality in the robot frame (observed part)");
  std::vector<std::vector<std::string>> rows;
  auto row = [&](const std::string& name, const scan::QualityMetrics& q) {
    rows.push_back({name, fmt::format("{:.3f}", q.accuracy.mean_m * 1e3), fmt::format("{:.3f}", q.completeness.mean_m * 1e3),
                    fmt::format("{:.3f}", q.chamfer_m * 1e3), fmt::format("{:.3f}", fscore_at(q, 0.5e-3)),
                    fmt::format("{:.3f}", fscore_at(q, 1e-3)), fmt::format("{:.3f}", q.hausdorff95_m * 1e3)});
  };
  row("absolute", ev_mesh.absolute);
  if (ev_mesh.has_aligned) row("aligned (shape only)", ev_mesh.aligned);
  html.table({"", "accuracy (mm)", "completeness (mm)", "Chamfer (mm)", "F@0.5mm", "F@1mm", "Hausdorff95 (mm)"}, rows);
  html.note(ev_mesh.brief_report());

  OutputSet out(output);
  add_outputs(out, rec);
  out.add("report.json", report.dump(1) + "\n");
  out.add("report.html", html.str());
  out.add("config.json", cfg.to_json().dump(1) + "\n");
  // The hand-eye the reconstruction used, for `scan reconstruct --frames DIR/campaign/data --handeye DIR/handeye.json`.
  out.add("handeye.json", json{{"T_flange_camera", pose_json(X_used)},
                               {"T_flange_camera_std", {{"rotation_rad", {he_std_r, he_std_r, he_std_r}},
                                                        {"translation_m", {he_std_t, he_std_t, he_std_t}}}},
                               {"prior_sigma_translation_m", prior_t},
                               {"prior_sigma_rotation_rad", prior_r},
                               {"prior_source", priors.source},
                               {"note", "estimate used by scan run; std: its uncertainty (RMS per axis); "
                                        "prior_sigma_*: the camera-pose priors of its pose graph (hand-eye, robot "
                                        "noise and model error), used by `scan reconstruct`"}}
                              .dump(1) + "\n");
  out.commit();
  return report;
}

}  // namespace metrobot::jobs
