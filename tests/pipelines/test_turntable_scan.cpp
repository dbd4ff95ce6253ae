// The geometry stage of the whole-system chain (pipelines/turntable_scan.hpp):
// the shipped cabinet, the decimation to the acoustic resolution, the
// simulated turntable world, and the scan at three angles against one.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include <gtest/gtest.h>
#include <unistd.h>

#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/mesh_io.hpp"
#include "metrobot/pipelines/turntable_scan.hpp"
#include "metrobot/scan/objects.hpp"
#include "metrobot/scan/raycast.hpp"

namespace fs = std::filesystem;
using namespace metrobot;
using namespace metrobot::pipelines;

namespace {

const std::string kCabinet = std::string(METROBOT_DATA_DIR) + "/objects/cabinet.ply";

// scripts/make_cabinet.py's parameters (its PLY comment repeats them).
constexpr double kW = 0.18, kD = 0.15, kH = 0.25, kR = 0.02, kC = 0.01;
constexpr int kArc = 8;

/// Volume of the cabinet: the outline offset by t has area
/// 4 (W/2 - t)(D/2 - t) - (R - t)^2 (4 - k), k = pi for true arcs, (n/2)
/// sin(2 pi / n) for n = 4 kArc inscribed sides; sides to H - C, then the
/// 45-degree bevel integrated over t in [0, C].
double cabinet_volume(double k) {
  const double X = kW / 2, Y = kD / 2;
  const double rect = 4 * (X * Y * kC - (X + Y) * kC * kC / 2 + kC * kC * kC / 3);
  const double corner = (kR * kR * kR - std::pow(kR - kC, 3)) / 3;
  const double a0 = 4 * X * Y - kR * kR * (4 - k);
  return (kH - kC) * a0 + rect - (4 - k) * corner;
}

/// Each triangle split into four at its edge midpoints (shared midpoints: the surface stays closed).
TriMesh subdivided(const TriMesh& m) {
  TriMesh out;
  out.vertices_m = m.vertices_m;
  std::map<std::pair<int, int>, int> mid;
  auto midpoint = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    const auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    out.vertices_m.push_back(0.5 * (m.vertices_m[size_t(a)] + m.vertices_m[size_t(b)]));
    return mid[key] = int(out.vertices_m.size()) - 1;
  };
  for (const auto& t : m.triangles) {
    const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
    out.triangles.push_back({t[0], ab, ca});
    out.triangles.push_back({ab, t[1], bc});
    out.triangles.push_back({ca, bc, t[2]});
    out.triangles.push_back({ab, bc, ca});
  }
  return out;
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("metrobot_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

/// One scan of the shipped example at `angles` (the turn error 2 degrees,
/// forty times the default, so that the registration between the sets has
/// something to absorb: without it, the Chamfer distance below is 0.23 mm
/// instead of 0.09), evaluated against the truth the run is not given.
struct Scanned {
  TurntableScanConfig cfg;
  TurntableWorld world;
  TurntableScanResult result;
  TurntableEvaluation eval;
  double time_s = 0;
};

Scanned scan_at(const std::vector<double>& angles, const std::string& name) {
  Scanned s;
  const auto t0 = std::chrono::steady_clock::now();
  s.cfg = turntable_example_config(kCabinet);
  s.cfg.angles_rad = angles;
  s.cfg.angle_sigma_rad = 2 * M_PI / 180;
  s.world = make_turntable_world(s.cfg);
  const fs::path dir = fresh_dir(name);
  // The estimator's world without the truth it must not read: the true angles
  // and the object (the simulated camera renders from the per-angle configuration).
  TurntableWorld blind = s.world;
  blind.true_angles_rad.assign(angles.size(), std::nan(""));
  blind.object_base = {};
  for (ScanWorld& w : blind.at_angle) {
    w.object = w.object_base = {};
    w.scene = nullptr;
  }
  s.result = run_turntable_scan(s.cfg, blind, nullptr, dir.string());
  s.eval = evaluate_turntable_scan(s.cfg, s.world, s.result);
  s.time_s = seconds(t0);
  fs::remove_all(dir);
  const auto& r = s.result;
  std::printf(
      "turntable %zu angle(s): %zu frames, hand-eye %.3f s, campaign %.1f s, registration %.1f s, surface %.1f s, "
      "decimation %.1f s, total %.1f s\n",
      angles.size(), r.sets.size() * r.sets[0].T_base0_camera.size(),
      r.hand_eye.calibration ? r.hand_eye.calibration->time_s : 0.0, r.time_campaign_s, r.time_registration_s,
      r.time_surface_s, r.time_decimation_s, s.time_s);
  std::printf(
      "  surface %zu triangles: Chamfer %.3f mm (accuracy %.3f, completeness %.3f), volume ratio %.4f; "
      "decimated %zu triangles, mean edge %.1f mm, max %.1f mm, min quality %.2f: Chamfer %.3f mm, volume ratio %.4f; "
      "coverage %.3f\n",
      r.surface.mesh.triangles.size(), 1e3 * s.eval.chamfer_m, 1e3 * s.eval.accuracy_m, 1e3 * s.eval.completeness_m,
      s.eval.volume_ratio, r.decimated.mesh.triangles.size(), 1e3 * r.decimated.mean_edge_m,
      1e3 * r.decimated.max_edge_m, r.decimated.min_quality, 1e3 * s.eval.chamfer_decimated_m,
      s.eval.volume_ratio_decimated, s.eval.coverage);
  for (size_t k = 0; k < r.sets.size(); ++k)
    std::printf(
        "  set %zu at %.1f deg: turn error %.4f deg, left after the registration %.4f deg / %.3f mm (fitness %.3f) "
        "%s\n",
        k, r.sets[k].commanded_rad * 180 / M_PI, s.eval.angle_error_rad[k] * 180 / M_PI,
        s.eval.residual_angle_rad[k] * 180 / M_PI, 1e3 * s.eval.residual_translation_m[k], r.sets[k].fitness,
        r.sets[k].note.c_str());
  return s;
}

template <class F>
std::string input_error_field(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.field();
  }
  return "(no InputError)";
}

}  // namespace

// The shipped object: closed, outward, standing on z = 0 about the axis,
// 25 cm tall, its volume the polygon's exactly and the smooth shape's within
// the arcs' inscribed-polygon deficit.
TEST(TurntableObject, TheCabinetIsClosedOutwardAndHasTheAnalyticVolume) {
  const TriMesh m = scan::load_mesh(kCabinet, "object.mesh");
  EXPECT_TRUE(is_closed_oriented(m));
  EXPECT_GE(m.triangles.size(), 2000u);
  EXPECT_LE(m.triangles.size(), 5000u);
  const Vec3 lo = mesh_min(m), hi = mesh_max(m);
  EXPECT_NEAR(lo.z(), 0.0, 1e-12);
  EXPECT_NEAR(hi.z(), kH, 1e-12);
  EXPECT_NEAR(lo.x(), -kW / 2, 1e-12);
  EXPECT_NEAR(hi.x(), kW / 2, 1e-12);
  EXPECT_NEAR(lo.y(), -kD / 2, 1e-12);
  EXPECT_NEAR(hi.y(), kD / 2, 1e-12);
  const int n = 4 * kArc;
  const double polygon = cabinet_volume(0.5 * n * std::sin(2 * M_PI / n)), smooth = cabinet_volume(M_PI);
  EXPECT_NEAR(enclosed_volume(m) / polygon, 1.0, 1e-9);
  EXPECT_NEAR(enclosed_volume(m) / smooth, 1.0, 1e-3);
  EXPECT_LT(enclosed_volume(m), smooth);  // inscribed arcs
  std::printf("cabinet: %zu triangles, volume %.6e m^3 (smooth %.6e)\n", m.triangles.size(), enclosed_volume(m),
              smooth);
}

// A fine closed surface with flat faces, rounded edges and a bevel (the
// cabinet subdivided twice, 71 k triangles of 3 mm) brought to 1 cm: still
// closed and outward, the edges about the target, no vertex off the input
// surface, the volume kept; Open3D's quadric decimation breaks such a mesh.
TEST(TurntableDecimate, AFineCabinetComesToTheTargetEdgeAndStaysClosed) {
  const TriMesh fine = subdivided(subdivided(scan::load_mesh(kCabinet, "object.mesh")));
  ASSERT_TRUE(is_closed_oriented(fine));
  DecimateOptions o;
  o.target_edge_m = 0.01;
  const DecimationResult d = decimate_closed_surface(fine, o);
  std::printf(
      "decimation: %zu -> %zu triangles, %d collapses, %d flips, mean edge %.2f mm, max %.2f mm, min quality %.2f, "
      "%.2f s\n",
      fine.triangles.size(), d.mesh.triangles.size(), d.collapses, d.flips, 1e3 * d.mean_edge_m, 1e3 * d.max_edge_m,
      d.min_quality, d.time_s);
  EXPECT_TRUE(is_closed_oriented(d.mesh));
  EXPECT_NO_THROW(acoustics::check_mesh(d.mesh, "decimated"));  // what the BEM reads: no duplicate node either
  EXPECT_GT(d.mean_edge_m, 0.7 * o.target_edge_m);
  EXPECT_LT(d.mean_edge_m, 1.2 * o.target_edge_m);
  EXPECT_LE(d.max_edge_m, o.max_edge_factor * o.target_edge_m + 1e-12);
  double worst_input = 1;
  for (const auto& t : fine.triangles) {
    const Vec3 &a = fine.vertices_m[size_t(t[0])], &b = fine.vertices_m[size_t(t[1])],
               &c = fine.vertices_m[size_t(t[2])];
    worst_input = std::min(worst_input, 2 * std::sqrt(3.0) * (b - a).cross(c - a).norm() /
                                            ((b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm()));
  }
  EXPECT_GE(d.min_quality, std::min(o.min_quality, worst_input));  // no triangle worse than the floor or the input
  EXPECT_NEAR(enclosed_volume(d.mesh) / enclosed_volume(fine), 1.0, 2e-3);
  const scan::MeshBvh input(fine);
  double worst = 0;
  for (const Vec3& v : d.mesh.vertices_m) worst = std::max(worst, input.closest_point(v).distance_m);
  EXPECT_LT(worst, 1e-3);
  TriMesh open = fine;
  open.triangles.pop_back();
  EXPECT_EQ(input_error_field([&] { decimate_closed_surface(open, o, "scan"); }), "mesh");
  o.target_edge_m = 0;
  EXPECT_EQ(input_error_field([&] { decimate_closed_surface(fine, o); }), "target_edge_m");
}

// The world turns the object about the known axis by the commanded angle and
// a seeded error (none at angle 0), and aims the same views, all on the
// robot's side, at the axis.
TEST(TurntableWorld, TheObjectTurnsAboutTheAxisAndTheViewsFaceTheRobot) {
  TurntableScanConfig cfg = turntable_example_config(kCabinet);
  cfg.angle_sigma_rad = 0.01;
  const TurntableWorld w = make_turntable_world(cfg);
  ASSERT_EQ(w.at_angle.size(), 3u);
  const Iso3 T0 = make_transform(cfg.scan.object_xyz, cfg.scan.object_rpy);
  EXPECT_EQ(w.true_angles_rad[0], 0.0);
  for (size_t k = 0; k < 3; ++k) {
    const double e = w.true_angles_rad[k] - cfg.angles_rad[k];
    if (k > 0) {
      EXPECT_NE(e, 0.0);
    }
    EXPECT_LT(std::abs(e), 4 * cfg.angle_sigma_rad);
    const Iso3 expected = cfg.turntable.rotation(w.true_angles_rad[k]) * T0;
    EXPECT_TRUE(w.at_angle[k].T_base_object.isApprox(expected, 1e-12)) << k;
    // The object frame's origin stays on the axis, at the table's top.
    EXPECT_LT((w.at_angle[k].T_base_object.translation() - cfg.turntable.axis_point_m).norm(), 1e-12);
    ASSERT_EQ(w.at_angle[k].stations.size(), 8u);
    for (size_t v = 0; v < 8; ++v) {
      EXPECT_TRUE(w.at_angle[k].stations[v].isApprox(w.at_angle[0].stations[v], 1e-15));
      const Vec3 d = w.at_angle[k].stations[v].translation() - w.aim_m;
      EXPECT_NEAR(d.norm(), cfg.scan.radius_m, 1e-9);
      // Within the 120-degree sector centred on the direction to the base.
      const double off = std::remainder(std::atan2(d.y(), d.x()) - std::atan2(-w.aim_m.y(), -w.aim_m.x()), 2 * M_PI);
      EXPECT_LT(std::abs(off), cfg.view_sector_rad / 2) << v;
    }
  }
  EXPECT_LT((w.aim_m - Vec3(0.55, 0, 0.225)).norm(), 1e-12);
  EXPECT_NEAR(enclosed_volume(w.object_base), enclosed_volume(scan::load_mesh(kCabinet)), 1e-12);
}

TEST(TurntableWorld, AnOpenObjectOrABadAxisIsRefusedNamingTheField) {
  const fs::path dir = fresh_dir("turntable_bad");
  fs::create_directories(dir);
  TriMesh open = scan::load_mesh(kCabinet);
  open.triangles.erase(open.triangles.begin() + 10);
  const std::string open_path = (dir / "open.ply").string();
  write_file_atomic(open_path, format_mesh(open, MeshFormat::Ply));
  TurntableScanConfig cfg = turntable_example_config(open_path);
  EXPECT_EQ(input_error_field([&] { make_turntable_world(cfg); }), "object.mesh");
  cfg = turntable_example_config(kCabinet);
  cfg.turntable.axis = Vec3(0, 0, 2);
  EXPECT_EQ(input_error_field([&] { make_turntable_world(cfg); }), "turntable.axis");
  cfg.turntable.axis = Vec3(0, std::nan(""), 1);
  EXPECT_EQ(input_error_field([&] { make_turntable_world(cfg); }), "turntable.axis");
  cfg = turntable_example_config(kCabinet);
  cfg.turntable.axis_point_m.x() = INFINITY;
  EXPECT_EQ(input_error_field([&] { make_turntable_world(cfg); }), "turntable.axis_point_m");
  cfg = turntable_example_config(kCabinet);
  cfg.angles_rad = {0.0, 1.0, 1.0};
  EXPECT_EQ(input_error_field([&] { make_turntable_world(cfg); }), "angles_rad");
  cfg = turntable_example_config(kCabinet);
  cfg.scan.count = 0;
  EXPECT_EQ(input_error_field([&] { make_turntable_world(cfg); }), "trajectory.count");
  cfg = turntable_example_config(kCabinet);
  cfg.surface.voxel_m = -1;
  EXPECT_EQ(input_error_field([&] { make_turntable_world(cfg); }), "surface.voxel_m");
  fs::remove_all(dir);
}

// The done-when for the geometry: three angles give a closed,
// outward surface within 1 mm (Chamfer) of the true object at angle 0 and
// its volume within 2 %, at full resolution and at the acoustic one; the
// turn errors (0.5 and 1.2 degrees) are absorbed by the registration between the sets.
// And the turntable's value, measured: the same views at angle 0 only see
// less of the object, and the surface they close is farther from it. (One
// test: CTest runs each test in its own process.)
TEST(TurntableScan, ThreeAnglesGiveAClosedSurfaceWithinAMillimetreAndOneAngleSeesLess) {
  const Scanned s = scan_at({0.0, 2 * M_PI / 3, 4 * M_PI / 3}, "turntable3");
  const auto& r = s.result;
  ASSERT_FALSE(r.paused);
  ASSERT_EQ(r.sets.size(), 3u);
  EXPECT_EQ(r.surface.frames_integrated, 24);
  EXPECT_TRUE(is_closed_oriented(r.surface.mesh));
  EXPECT_TRUE(is_closed_oriented(r.decimated.mesh));
  EXPECT_NO_THROW(acoustics::check_mesh(r.decimated.mesh, "decimated"));
  EXPECT_LE(s.eval.chamfer_m, 1e-3);
  EXPECT_LE(s.eval.chamfer_decimated_m, 1e-3);
  EXPECT_NEAR(s.eval.volume_ratio, 1.0, 0.02);
  EXPECT_NEAR(s.eval.volume_ratio_decimated, 1.0, 0.02);
  EXPECT_NEAR(r.decimated.mean_edge_m, s.cfg.decimate.target_edge_m, 0.3 * s.cfg.decimate.target_edge_m);
  // The bottom is the table's top.
  EXPECT_NEAR(mesh_min(r.decimated.mesh).z(), s.cfg.turntable.axis_point_m.z(), 1.5e-3);
  for (size_t k = 1; k < 3; ++k) {
    EXPECT_TRUE(r.sets[k].registered) << k << ": " << r.sets[k].note;
    EXPECT_GT(std::abs(s.eval.angle_error_rad[k]), 0.0);
    // What the ICP between the sets leaves of the turn error (0.52 and -1.21 degrees here: 0.04 and 0.02).
    EXPECT_LT(s.eval.residual_angle_rad[k], 0.35 * std::abs(s.eval.angle_error_rad[k]) + 1e-4) << k;
    EXPECT_LT(s.eval.residual_translation_m[k], 0.5e-3) << k;
  }
  const nlohmann::json j = r.to_json(), je = s.eval.to_json();
  ASSERT_EQ(j["sets"].size(), 3u);
  EXPECT_EQ(j["sets"][1]["registered"], true);
  EXPECT_EQ(j["decimated"]["triangles"], r.decimated.mesh.triangles.size());
  EXPECT_DOUBLE_EQ(je["chamfer_m"].get<double>(), s.eval.chamfer_m);
  EXPECT_FALSE(r.sets[0].registered);  // the reference
  EXPECT_TRUE(r.sets[0].correction.isApprox(Iso3::Identity()));

  const Scanned one = scan_at({0.0}, "turntable1");
  std::printf("coverage within %.0f mm: one angle %.3f, three angles %.3f\n", 1e3 * s.eval.coverage_tolerance_m,
              one.eval.coverage, s.eval.coverage);
  EXPECT_GT(s.eval.coverage, 0.95);
  EXPECT_GT(s.eval.coverage - one.eval.coverage, 0.15);
  EXPECT_GT(one.eval.chamfer_m, 2 * s.eval.chamfer_m);
}
