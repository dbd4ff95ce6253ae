#include "metrobot/pipelines/characterize.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/pu_probe.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/exit_codes.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/execution/campaign_store.hpp"
#include "metrobot/pipelines/campaign_data.hpp"
#include "metrobot/pipelines/characterize_model.hpp"
#include "metrobot/pipelines/characterize_report.hpp"
#include "metrobot/pipelines/plan_summary.hpp"
#include "metrobot/pipelines/run_scan_arm.hpp"
#include "metrobot/planning/environment.hpp"

namespace metrobot::pipelines {

namespace fs = std::filesystem;
using json = nlohmann::json;
using ojson = nlohmann::ordered_json;
using namespace metrobot::acoustics;

std::string cabinet_example_sources() {
  return "monopole:0.03,0.02,0.13,1+pointdipole:-0.04,-0.01,0.12,0,0.6,0.8,0.02+monopole:-0.01,-0.035,0.08,0.5";
}

namespace {

constexpr const char* kFormat = "metrobot-characterize/1";
constexpr double kDeg = M_PI / 180;

/// Runs `f`; an InputError about the configuration (no file, or the config
/// file with no line) gets the config file and the key's line.
template <class F>
auto at_config(const CharacterizeInputs& in, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    if ((!e.file().empty() && e.file() != in.config_path) || e.line() > 0) throw;
    throw InputError(in.config_path, in.config.line_of(e.field()), e.field(), e.message(), e.value());
  }
}

/// Thrown through characterize_acoustics when a set-up's campaign paused.
struct SetupPaused {
  int setup = 0;
};

Vec3 vec3(const std::vector<double>& v) { return Vec3(v[0], v[1], v[2]); }

TurntableScanConfig scan_config(const CharacterizeInputs& in) {
  const CharacterizeConfig& c = in.config;
  TurntableScanConfig t = turntable_example_config(in.object_mesh);
  t.scan.source = in.config_path;
  t.scan.seed = c.seed;
  t.scan.robot = in.robot_urdf;
  t.scan.true_robot = in.true_robot_urdf;
  t.scan.placement = ScanPlacement::Runner;
  t.scan.object_xyz = Vec3(c.object_pose[0], c.object_pose[1], c.object_pose[2]);
  t.scan.object_rpy = Vec3(c.object_pose[3], c.object_pose[4], c.object_pose[5]);
  t.turntable.axis_point_m = c.axis_point.empty() ? t.scan.object_xyz : vec3(c.axis_point);
  t.turntable.axis = vec3(c.axis).normalized();
  if (!c.angles_deg.empty()) {
    t.angles_rad.clear();
    for (double a : c.angles_deg) t.angles_rad.push_back(a * kDeg);
  }
  t.angle_sigma_rad = c.angle_sigma_deg * kDeg;
  t.decimate.target_edge_m = c.scan_resolution_m;
  return t;
}

CharacterizeAcousticsOptions acoustic_options(const CharacterizeConfig& c) {
  CharacterizeAcousticsOptions o;
  o.frequencies_hz = parse_frequency_list(c.frequencies, "acoustics.frequencies");
  o.distance_m = c.distance_m;
  o.near_distance_m = std::min(o.near_distance_m, 0.5 * c.distance_m);  // inside the measurement surface
  o.resolution_m = c.resolution_m;
  o.elements = parse_element_kind(c.elements, "acoustics.elements");
  o.regularisation = parse_regularisation(c.regularisation, "acoustics.regularisation");
  o.medium.sound_speed_m_s = c.sound_speed_m_s;
  o.medium.density_kg_m3 = c.density_kg_m3;
  o.probe = c.probe == AcousticProbe::Pu ? ProbeKind::Pu : ProbeKind::Pressure;
  o.sigma_measure = c.sigma_measure;
  o.sigma_velocity = c.sigma_measure;
  o.sigma_position_m = c.sigma_position_m;
  o.seed = c.seed;
  return o;
}

/// The sources where the object really is (base frame), from their object-frame spec.
std::vector<Source> sources_at(const std::vector<Source>& object_frame, const Iso3& T_base_object) {
  std::vector<Source> s = object_frame;
  for (Source& x : s) {
    x.position_m = T_base_object * x.position_m;
    x.axis = T_base_object.linear() * x.axis;
  }
  return s;
}

/// The cell YAML of one set-up: the user's cell (mesh paths made absolute)
/// and the grown scanned object at the set-up's angle.
std::string setup_cell_yaml(const std::string& cell_path, const std::string& grown_mesh_file) {
  YAML::Node root = YAML::LoadFile(cell_path);
  YAML::Node objects = root["objects"];
  if (!objects) objects = YAML::Node(YAML::NodeType::Sequence);
  for (YAML::Node o : objects)
    if (o["file"] && fs::path(o["file"].as<std::string>()).is_relative())
      o["file"] = (fs::path(cell_path).parent_path() / o["file"].as<std::string>()).lexically_normal().string();
  YAML::Node obj;
  obj["name"] = "scanned object (grown)";
  obj["type"] = "mesh";
  obj["file"] = grown_mesh_file;
  obj["pose"] = std::vector<double>{0, 0, 0, 0, 0, 0};
  obj["size"] = std::vector<double>{1.0};
  objects.push_back(obj);
  root["objects"] = objects;
  YAML::Emitter e;
  e << root;
  return std::string("# metrobot characterize: the cell of one turntable set-up (") + cell_path +
         " and the scanned object, grown by the safety distance, at the set-up's angle)\n" + e.c_str() + "\n";
}

std::string setup_campaign_yaml(const CharacterizeInputs& in, int k, const std::string& cell_file,
                                const std::vector<Eigen::VectorXd>& q, const Eigen::VectorXd& home,
                                const std::vector<Source>& sources_base, const CharacterizeAcousticsOptions& ao) {
  const CharacterizeConfig& c = in.config;
  json wps = json::array();
  for (const auto& x : q) wps.push_back(std::vector<double>(x.data(), x.data() + x.size()));
  json robot = {{"urdf", in.robot_urdf},
                {"tool_link", c.tool_link},
                {"home", std::vector<double>(home.data(), home.data() + home.size())}};
  if (!in.true_robot_urdf.empty()) robot["true_urdf"] = in.true_robot_urdf;
  std::string freqs;
  for (double f : ao.frequencies_hz) freqs += (freqs.empty() ? "" : ",") + fmt::format("{}", f);
  const json j = {
      {"campaign", {{"id", fmt::format("{}-setup-{}", c.id, k)}, {"seed", c.seed + 17 * k}}},
      {"robot", robot},
      {"cell", cell_file},
      {"trajectory", {{"type", "joints"}, {"waypoints", wps}}},
      {"execution",
       {{"velocity_scaling", 0.5}, {"acceleration_scaling", 0.5}, {"move_retries", 2}, {"measure_retries", 2}}},
      {"driver", {{"type", "simulated"}, {"time_scale", 0.005}, {"seed", c.seed + 17 * k}}},
      {"device",
       {{"type", "microphone"},
        {"source", format_source_spec(sources_base)},
        {"frequencies", freqs},
        {"sigma_position", ao.sigma_position_m},
        {"sigma_measure", ao.sigma_measure},
        {"sound_speed", ao.medium.sound_speed_m_s},
        {"density", ao.medium.density_kg_m3},
        {"settle_time_s", 0.3},
        {"measure_time_s", 1.0},
        {"seed", c.seed * 31 + k},
        {"probe", to_string(ao.probe)},
        {"sigma_velocity", ao.sigma_velocity}}}};
  // JSON is YAML: the campaign reader takes it as it is.
  return "# metrobot characterize: the microphone campaign of one turntable set-up (simulated)\n" + j.dump(2) + "\n";
}

/// Everything the measure callback needs, and what it leaves for the summary.
struct AcousticSession {
  const CharacterizeInputs* in = nullptr;
  const TurntableScanConfig* scan = nullptr;
  const RobotModel* robot = nullptr;
  const KinematicChain* chain = nullptr;
  plan::Environment cell;
  TriMesh object;  ///< scanned, base frame at angle 0
  std::vector<Source> sources_object;
  fs::path dir;
  const CampaignFileRunner* run = nullptr;
  CharacterizeAcousticsOptions options;
  // results
  std::optional<CoverageStage> coverage;
  std::vector<plan::MeasurementPose> poses;
  std::vector<CharacterizeSetup> setups;
  std::vector<PressureSample> merged;  ///< angle-0 frame
  std::vector<ProbeData> data;         ///< all points (NaN unmeasured)
};

double true_angle(const CharacterizeConfig& c, double angle, int k) {
  if (angle == 0.0) return 0.0;
  Rng rng(c.seed * 7 + 29 + 104729ul * size_t(k));
  std::normal_distribution<double> e(0.0, 1.0);
  return angle + c.angle_sigma_deg * kDeg * e(rng);
}

/// Reads one set-up's measured waypoints into the data (angle-0 frame).
void collect_setup(AcousticSession& s, int j, const std::string& journal) {
  const CoverageStage& cov = *s.coverage;
  exec::StoreOptions store;
  store.field = "journal";
  const CampaignData d = read_campaign_data(journal, store);
  const Iso3 back = s.scan->turntable.rotation(cov.setup_angles_rad[size_t(j)]).inverse();
  const auto& freqs = s.options.frequencies_hz;
  auto slot = [&](double f) {
    for (size_t k = 0; k < freqs.size(); ++k)
      if (std::abs(freqs[k] - f) <= 1e-9 * f) return int(k);
    return -1;
  };
  for (const auto& m : d.measured) {
    const int i = cov.setup_points[size_t(j)].at(size_t(m.waypoint));
    for (const auto& f : m.files) {
      std::vector<PuSample> rows;
      if (s.options.probe == ProbeKind::Pu)
        rows = parse_pu_csv(f.text, f.path);
      else
        for (const auto& p : parse_measurements_csv(f.text, f.path))
          rows.push_back({p.x_m, Vec3::UnitZ(), p.frequency_hz, p.pressure_pa, 0});
      for (const auto& r : rows) {
        const int k = slot(r.frequency_hz);
        if (k < 0)
          throw InputError(f.path, 0, "frequency", "not a frequency of the campaign",
                           fmt::format("{}", r.frequency_hz));
        const Vec3 x0 = back * r.x_m;
        const double off = (x0 - s.poses[size_t(i)].T_base_sensor.translation()).norm();
        if (off > 1e-3)
          spdlog::warn("characterize: point {} measured {:.2f} mm from where it was planned", i, 1e3 * off);
        s.data[size_t(k)].pressure_pa[size_t(i)] = r.pressure_pa;
        if (s.options.probe == ProbeKind::Pu) s.data[size_t(k)].velocity_m_s[size_t(i)] = r.velocity_m_s;
        s.merged.push_back({x0, r.frequency_hz, r.pressure_pa});
      }
    }
  }
  CharacterizeSetup& st = s.setups[size_t(j)];
  st.measured = int(d.measured.size());
  st.skipped = int(d.skipped.size());
  st.failed = int(d.failed.size());
}

/// The measure callback: coverage, then one campaign per set-up.
std::vector<ProbeData> measure_on_turntable(AcousticSession& s, const std::vector<MeasurementPoint>& points,
                                            const std::vector<double>& freqs) {
  const CharacterizeConfig& c = s.in->config;
  s.poses.clear();
  for (size_t i = 0; i < points.size(); ++i) s.poses.push_back({int(i), points[i].T_base_probe});
  CoverageRequest rq;
  rq.robot = s.robot;
  rq.chain = s.chain;
  rq.cell = s.cell;
  rq.object_base = s.object;
  rq.safety_distance_m = c.safety_distance_m;
  rq.poses = s.poses;
  rq.turntable = s.scan->turntable;
  rq.use_all = !c.angles_deg.empty();
  rq.candidate_angles_rad.clear();
  for (double a : rq.use_all ? c.angles_deg : c.candidates_deg) rq.candidate_angles_rad.push_back(a * kDeg);
  rq.home = default_home(*s.chain);
  rq.seed = c.seed;
  rq.threads = s.options.threads;
  s.coverage = plan_measurement_coverage(rq);
  spdlog::info("{}", s.coverage->brief_report());
  const CoverageStage& cov = *s.coverage;
  s.data.assign(freqs.size(), {});
  for (size_t k = 0; k < freqs.size(); ++k) {
    s.data[k].frequency_hz = freqs[k];
    s.data[k].pressure_pa.assign(points.size(), cd(NAN, NAN));
    if (s.options.probe == ProbeKind::Pu) s.data[k].velocity_m_s.assign(points.size(), cd(NAN, NAN));
  }
  // The band's turn errors: the points of a turned set-up share its angle's error.
  s.data.front().turn_group.assign(points.size(), -1);
  for (size_t j = 0; j < cov.setup_angles_rad.size(); ++j)
    if (cov.setup_angles_rad[j] != 0.0)
      for (int i : cov.setup_points[j]) s.data.front().turn_group[size_t(i)] = int(j);
  const TriMesh grown = grown_mesh(s.object, c.safety_distance_m);
  const Iso3 T0 = c.T_base_object();
  s.setups.assign(cov.setup_angles_rad.size(), {});
  for (size_t j = 0; j < cov.setup_angles_rad.size(); ++j) {
    const double a = cov.setup_angles_rad[j];
    CharacterizeSetup& st = s.setups[j];
    st.angle_rad = a;
    st.true_angle_rad = true_angle(c, a, int(j));
    st.points = int(cov.setup_points[j].size());
    const fs::path sd = s.dir / fmt::format("setup_{}", j);
    st.journal_dir = (sd / "journal").string();
    if (st.points == 0) continue;
    fs::create_directories(sd);
    TriMesh g = grown;
    const Iso3 R = s.scan->turntable.rotation(a);
    for (Vec3& v : g.vertices_m) v = R * v;
    const std::string mesh_file = (sd / "object_grown.ply").string(), cell_file = (sd / "cell.yaml").string(),
                      campaign_file = (sd / "campaign.yaml").string();
    write_file_atomic(mesh_file, format_ply(g));
    write_file_atomic(cell_file, setup_cell_yaml(s.in->cell, mesh_file));
    const std::vector<Source> src = sources_at(s.sources_object, s.scan->turntable.rotation(st.true_angle_rad) * T0);
    write_file_atomic(campaign_file, setup_campaign_yaml(*s.in, int(j), cell_file, cov.setup_configurations[j], rq.home,
                                                         src, s.options));
    spdlog::info("characterize: set-up {} at {:.0f} deg: microphone campaign of {} points", j, a / kDeg, st.points);
    const CampaignRunSummary run = (*s.run)(campaign_file, st.journal_dir);
    st.exit_status = run.exit_status;
    if (run.exit_status == exit_code::kPaused) throw SetupPaused{int(j)};
    collect_setup(s, int(j), st.journal_dir);
  }
  return s.data;
}

/// True when `p` lies within `tol` of a collision object of the cell (box,
/// sphere, cylinder: their shape; mesh: its bounding box).
bool near_cell_object(const plan::Environment& cell, const Vec3& p, double tol) {
  for (const auto& o : cell.objects) {
    if (!o.collision) continue;
    const Vec3 q = o.pose.inverse() * p;
    switch (o.type) {
      case plan::CellObject::Type::Box:
        if (((q.cwiseAbs() - 0.5 * o.size).cwiseMax(0.0)).norm() <= tol) return true;
        break;
      case plan::CellObject::Type::Sphere:
        if (q.norm() <= o.size.x() + tol) return true;
        break;
      case plan::CellObject::Type::Cylinder:
        if (Vec3(std::max(0.0, std::hypot(q.x(), q.y()) - o.size.x()),
                 std::max(0.0, std::abs(q.z()) - 0.5 * o.size.y()), 0)
                .norm() <= tol)
          return true;
        break;
      case plan::CellObject::Type::Mesh: {
        Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
        for (const Vec3& v : o.mesh.vertices_m) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
        if (((lo - q).cwiseMax(q - hi)).cwiseMax(0.0).norm() <= tol) return true;
        break;
      }
      case plan::CellObject::Type::Border:
        break;
    }
  }
  return false;
}

/// Refuses a DIR that holds another characterisation; writes characterize.json for a new one.
void claim_output(const fs::path& dir, const json& record) {
  const fs::path p = dir / "characterize.json";
  if (fs::exists(p)) {
    json old = json::parse(read_text_file(p.string()), nullptr, false);
    if (old.is_discarded() || !old.contains("config"))
      throw InputError(p.string(), 0, "", "is not a characterisation record (corrupt): use another output folder");
    if (old["config"] != record["config"]) {
      const auto keys = exec::changed_keys(old["config"], record["config"]);
      std::string what;
      for (const auto& k : keys) what += (what.empty() ? "" : ", ") + k;
      throw InputError(p.string(), 0, keys.empty() ? "config" : keys.front(),
                       "this folder holds a characterisation of another configuration (" + what +
                           " changed): restore it, or use another output folder");
    }
    return;
  }
  ensure_directory(dir.string(), "output");
  write_file_atomic(p.string(), record.dump(2) + "\n");
}

/// Scores of the angle-0-only reconstruction: the same data at the points the
/// angle-0 set-up reaches.
ojson angle0_only(const AcousticSession& s, const TriMesh& object, const AcousticTruth* truth) {
  const CoverageStage& cov = *s.coverage;
  const auto& cands = cov.plan.candidate_angles_rad;
  const auto it = std::find(cands.begin(), cands.end(), 0.0);
  if (it == cands.end()) return {{"note", "angle 0 is not a candidate set-up"}};
  const auto& reach = cov.plan.reach[size_t(it - cands.begin())];
  std::vector<ProbeData> d = s.data;
  int n = 0;
  for (size_t i = 0; i < reach.size(); ++i) {
    const bool ok = reach[i].verdict == plan::Verdict::Reachable;
    n += ok;
    if (ok) continue;
    for (auto& f : d) {
      f.pressure_pa[i] = cd(NAN, NAN);
      if (!f.velocity_m_s.empty()) f.velocity_m_s[i] = cd(NAN, NAN);
    }
  }
  CharacterizeAcousticsOptions o = s.options;
  o.compare = false;
  o.uncertainty_draws = 0;
  const auto r = characterize_acoustics(
      object, o, [&](const auto&, const auto&) { return d; }, truth, "scanned object");
  ojson fs = ojson::array();
  for (const auto& f : r.frequencies)
    fs.push_back({{"frequency_hz", f.frequency_hz},
                  {"far", f.holography_error.far},
                  {"near", f.holography_error.near},
                  {"velocity", f.holography_error.velocity}});
  return {{"points", reach.size()},
          {"measured", r.points.size()},
          {"coverage", reach.empty() ? 0.0 : double(n) / double(reach.size())},
          {"frequencies", fs}};
}

}  // namespace

CharacterizeSummary run_characterize(const CharacterizeInputs& in, const std::string& output,
                                     const CampaignFileRunner& run_campaign, const std::atomic<bool>* stop) {
  const CharacterizeConfig& c = in.config;
  c.validate();
  CharacterizeSummary sum;
  sum.output = output;
  sum.config_path = in.config_path;
  sum.seed = c.seed;
  sum.resume_command = fmt::format("metrobot characterize {} --output {}", in.config_path, output);
  const fs::path dir = fs::absolute(output).lexically_normal();  // the campaign files name each other absolutely
  // ---- everything checked before anything is written
  const TurntableScanConfig tc = at_config(in, [&] { return scan_config(in); });
  // The scanned surface is located to about its grid voxel, and the
  // decimation moves it by up to its max_error_m: a measurement surface
  // closer than that may cut the true object.
  const double scan_error_m = tc.surface.voxel_m + tc.decimate.max_error_m;
  if (c.distance_m <= scan_error_m)
    throw InputError(in.config_path, c.line_of("acoustics.distance_m"), "acoustics.distance_m",
                     fmt::format("the measurement surface must lie farther from the scanned object than the scan's "
                                 "error bound, {:.1f} mm (its {:.1f} mm surface grid plus {:.1f} mm decimation)",
                                 1e3 * scan_error_m, 1e3 * tc.surface.voxel_m, 1e3 * tc.decimate.max_error_m),
                     fmt::format("{}", c.distance_m));
  const CharacterizeAcousticsOptions ao = at_config(in, [&] {
    CharacterizeAcousticsOptions o = acoustic_options(c);
    o.sigma_turn_rad = tc.angle_sigma_rad;
    o.turn_axis_point_m = tc.turntable.axis_point_m;
    o.turn_axis = tc.turntable.axis;
    o.validate();
    return o;
  });
  const std::vector<Source> sources_object =
      at_config(in, [&] { return parse_source_spec(in.sources, "object.sources"); });
  const TurntableWorld world =
      at_config(in, [&] { return sum.times.time("world", [&] { return make_turntable_world(tc); }); });
  for (size_t i = 0; i < sources_object.size(); ++i)
    if (!inside_closed_mesh(world.object_base, c.T_base_object() * sources_object[i].position_m))
      throw InputError(in.config_path, c.line_of("object.sources"), "object.sources",
                       fmt::format("source {} lies outside the object mesh (sources are in the object frame)", i + 1));
  const plan::Environment cell = plan::Environment::from_yaml_file(in.cell);
  // The object stands on the turntable's top: something of the cell must be there.
  if (!near_cell_object(cell, tc.turntable.axis_point_m, 0.01)) {
    const char* key = c.axis_point.empty() ? "object.pose" : "turntable.axis_point";
    const Vec3& a = tc.turntable.axis_point_m;
    throw InputError(in.config_path, c.line_of(key), key,
                     fmt::format("the turntable's top ({:.3f}, {:.3f}, {:.3f}) m is not on any object of the cell {} "
                                 "(the turntable or stand the object stands on): the axis lies outside the cell",
                                 a.x(), a.y(), a.z(), in.cell));
  }

  RobotModel believed = RobotModel::from_urdf_file(in.robot_urdf);
  std::unique_ptr<RobotModel> truth_model;
  if (!in.true_robot_urdf.empty())
    truth_model = std::make_unique<RobotModel>(RobotModel::from_urdf_file(in.true_robot_urdf));
  const calib::ModelError model_error = believed_model_error(tc.scan, in.robot_urdf, 0.6);
  std::unique_ptr<ScanRobot> sr = make_scan_robot(tc.scan, std::move(believed), in.robot_urdf, c.tool_link,
                                                  std::move(truth_model), in.true_robot_urdf, model_error);
  sr->free_space = cell;
  sr->world = std::make_unique<plan::CollisionWorld>(*sr->model, *sr->chain, sr->free_space);
  sr->arm.world = sr->world.get();
  claim_output(dir, {{"format", kFormat}, {"config", c.to_json()}, {"seed", c.seed}});

  // ---- geometry
  spdlog::info("characterize: scanning the object at {} turntable angles", tc.angles_rad.size());
  const TurntableScanResult scan = sum.times.time("scan", [&] {
    return run_turntable_scan(tc, world, &sr->arm, (dir / "geometry" / "scan").string(), nullptr, stop);
  });
  if (scan.paused) {
    sum.exit_status = exit_code::kPaused;
    return sum;
  }
  sum.geometry = scan.to_json();
  const TurntableEvaluation ev = evaluate_turntable_scan(tc, world, scan);  // truth: scoring only
  sum.geometry_truth = ev.to_json();
  write_file_atomic((dir / "geometry" / "object.ply").string(), format_ply(scan.decimated.mesh));
  spdlog::info("characterize: scanned surface {} triangles (Chamfer {:.3f} mm against the true object)",
               scan.decimated.mesh.triangles.size(), 1e3 * ev.chamfer_decimated_m);

  // ---- acoustics on the scanned surface
  AcousticSession s;
  s.in = &in;
  s.scan = &tc;
  s.robot = sr->model.get();
  s.chain = sr->chain.get();
  s.cell = cell;
  s.object = scan.decimated.mesh;
  s.sources_object = sources_object;
  s.dir = dir / "acoustics";
  s.run = &run_campaign;
  s.options = ao;
  const AcousticTruth truth{sources_at(sources_object, c.T_base_object())};
  CharacterizeAcousticsResult ar;
  try {
    ar = sum.times.time("acoustics", [&] {
      return characterize_acoustics(
          s.object, ao, [&](const auto& p, const auto& f) { return measure_on_turntable(s, p, f); }, &truth,
          "scanned object");
    });
  } catch (const SetupPaused& p) {
    spdlog::info("characterize: paused in set-up {}", p.setup);
    sum.exit_status = exit_code::kPaused;
    return sum;
  }
  sum.coverage = s.coverage->to_json();
  sum.coverage_brief = s.coverage->brief_report();
  sum.setups = s.setups;
  sum.acoustics = characterize_acoustics_summary(ar);
  sum.coverage_measured = 1.0 - double(ar.unmeasured.size()) / double(std::max<size_t>(1, ar.planned_points.size()));
  sum.angle0_only = sum.times.time("angle0_only", [&] { return angle0_only(s, s.object, &truth); });
  if (sum.coverage_measured < 0.9)
    sum.reliability_issues.push_back(fmt::format(
        "only {:.1f} % of the measurement surface was measured: the reconstruction extrapolates over the rest",
        100 * sum.coverage_measured));

  // ---- files
  const fs::path ad = dir / "acoustics";
  write_file_atomic((ad / "measurements.csv").string(), format_measurements_csv(s.merged));
  write_file_atomic((ad / "surface_velocity.csv").string(), format_surface_velocity_csv(ar.surface_velocity));
  write_file_atomic((ad / "object.ply").string(), format_ply(ar.object));
  write_file_atomic((ad / "model.json").string(), holography_model_json(ar));
  const std::string picture = coverage_svg(*s.coverage, s.poses, s.object);
  write_file_atomic((dir / "coverage.svg").string(), picture);
  sum.figures.push_back(
      {"coverage", picture, "Measurement points by the set-up that measures them (unreachable in red), top and side."});
  for (auto& f : characterize_acoustic_figures(ar, sum)) sum.figures.push_back(std::move(f));
  const bool failed = std::any_of(sum.setups.begin(), sum.setups.end(), [](const auto& x) { return x.failed > 0; });
  if (failed) sum.exit_status = exit_code::kPartial;  // the same command retries them
  if (!sum.reliability_issues.empty()) sum.exit_status = exit_code::kUnreliable;
  write_file_atomic((dir / "summary.json").string(), sum.to_json().dump(2) + "\n");
  write_file_atomic((dir / "report.html").string(), characterize_report_html(sum));
  return sum;
}

nlohmann::ordered_json CharacterizeSummary::to_json() const {
  ojson j;
  j["format"] = "metrobot-characterize-summary/1";
  j["config"] = config_path;
  j["seed"] = seed;
  j["exit_status"] = exit_status;
  j["reliable"] = reliability_issues.empty();
  j["reliability_issues"] = reliability_issues;
  j["frame"] = "robot base, turntable at angle 0; m, rad, Hz, Pa";
  j["geometry"] = geometry;
  j["geometry_truth"] = geometry_truth;
  j["coverage"] = coverage_measured;
  j["coverage_detail"] = coverage;
  ojson st = ojson::array();
  for (const auto& x : setups)
    st.push_back({{"angle_deg", x.angle_rad / kDeg},
                  {"true_angle_deg", x.true_angle_rad / kDeg},
                  {"points", x.points},
                  {"measured", x.measured},
                  {"skipped", x.skipped},
                  {"failed", x.failed},
                  {"journal", x.journal_dir}});
  j["setups"] = st;
  j["acoustics"] = acoustics;
  j["angle0_only"] = angle0_only;
  j["timing"] = times.to_json();
  return j;
}

std::string CharacterizeSummary::brief_report() const {
  std::string s = fmt::format("metrobot characterize (seed {}): {}\n", seed, output);
  if (exit_status == exit_code::kPaused) return s + "paused: resume with `" + resume_command + "`\n";
  if (geometry_truth.is_object())
    s += fmt::format(
        "  geometry: scanned closed surface, Chamfer {:.3f} mm against the true object (decimated {:.3f} mm)\n",
        1e3 * geometry_truth.value("chamfer_m", NAN), 1e3 * geometry_truth.value("chamfer_decimated_m", NAN));
  s += "  " + coverage_brief;
  s += fmt::format("  measured: {:.1f} % of the measurement surface's points\n", 100 * coverage_measured);
  for (const auto& f : acoustics.value("frequencies", ojson::array())) {
    const auto e = f.value("errors", ojson::object()).value("holography", ojson::object());
    s += fmt::format("  {:g} Hz: far {:.2e}, near {:.2e}, velocity {:.3f} (relative L2 against the simulated truth)\n",
                     f.value("frequency_hz", 0.0), e.value("far", NAN), e.value("near", NAN), e.value("velocity", NAN));
  }
  for (const auto& why : reliability_issues) s += "NOT RELIABLE: " + why + "\n";
  s += "report: " + (fs::path(output) / "report.html").string() + "\n";
  return s;
}

}  // namespace metrobot::pipelines
