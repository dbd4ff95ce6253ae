#pragma once
// The configuration of `metrobot characterize CONFIG --output DIR` (issue
// 12): the whole chain on an object the software knows nothing about. The
// keys are the issue's, exactly (other tools write these files):
//
//   characterize: {id: demo, seed: 5}
//   robot: {urdf: panda, tool_link: panda_link8}   # calibration: DIR, true_urdf: ...
//   cell: cell.yaml                                 # the cell without the object
//   object:                                         # simulation only
//     mesh: cabinet.ply
//     pose: [0.5, 0.0, 0.35, 0, 0, 0]               # T_base_object at turntable angle 0
//     sources: "monopole:0.0,0.02,0.12,1+..."       # object frame
//   turntable: {angles_deg: [0, 120, 240]}          # omitted: chosen by the software
//   acoustics: {frequencies: "500,1000,2000", distance_m: 0.05, resolution_m: 0.03,
//               sigma_position_m: 0.0002, sigma_measure: 0.01}   # probe: pressure | pu
//
// Paths are relative to the file; units m, rad (poses), deg (turntable
// angles, as the issue writes them), Hz. Every key not given has the
// documented default below (docs/CONFIG.md, `characterize` section).
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/geometry.hpp"

namespace metrobot::pipelines {

/// What the acoustic probe measures at each point: the pressure, or the
/// pressure and the normal particle velocity (a PU probe, e.g. Microflown).
enum class AcousticProbe { Pressure, Pu };

}  // namespace metrobot::pipelines

template <>
struct metrobot::config::EnumNames<metrobot::pipelines::AcousticProbe> {
  static constexpr std::pair<metrobot::pipelines::AcousticProbe, const char*> names[] = {
      {metrobot::pipelines::AcousticProbe::Pressure, "pressure"}, {metrobot::pipelines::AcousticProbe::Pu, "pu"}};
};

namespace metrobot::pipelines {

std::string to_string(AcousticProbe p);
AcousticProbe acoustic_probe_from_string(const std::string& name, const std::string& field = "acoustics.probe");

struct CharacterizeConfig {
  std::string id = "characterize";
  unsigned long seed = 1;
  // robot
  std::string robot = "panda";  ///< the believed model (shipped name or URDF path)
  std::string tool_link = "panda_link8";
  std::string calibration;  ///< a calibration folder (calibrated.urdf, calibration.json) instead of `urdf`
  std::string true_robot;   ///< simulation: the arm that really moves ("" = the believed model)
  std::string cell;         ///< the cell without the object ("" = the shipped turntable cell)
  // object (simulation only: what the camera and the acoustic field see)
  std::string object_mesh;  ///< closed triangle mesh, object frame ("" = the shipped cabinet)
  std::vector<double> object_pose = {0.55, 0.0, 0.30, 0.0, 0.0, 0.3};  ///< T_base_object at angle 0
  std::string sources;  ///< object frame, `acoustic simulate`'s grammar ("" = the cabinet's drivers)
  // turntable
  std::vector<double> angles_deg;  ///< set-ups; empty: chosen among candidates_deg
  std::vector<double> candidates_deg = {0, 60, 120, 180, 240, 300};
  std::vector<double> axis_point;  ///< [x, y, z] of the table's top centre; empty: object.pose's origin
  std::vector<double> axis = {0, 0, 1};
  double angle_sigma_deg = 0.05;  ///< stated accuracy of each turn (the band; the simulation draws from it)
  // acoustics
  std::string frequencies = "500,1000,2000";
  double distance_m = 0.05;    ///< measurement surface offset from the scanned mesh
  double resolution_m = 0.03;  ///< mean edge of the measurement surface
  std::string elements = "P0";
  double sigma_position_m = 0.0002;
  double sigma_measure = 0.01;  ///< relative, unbiased complex noise
  AcousticProbe probe = AcousticProbe::Pressure;
  double sound_speed_m_s = 343.0, density_kg_m3 = 1.2;
  std::string regularisation = "gcv";
  double safety_distance_m = 0.01;  ///< the scanned object grows by this in the cell's collision world
  // scan
  double scan_resolution_m =
      0.025;           ///< target edge of the decimated object mesh (the BEM unknowns: ~7 per wavelength at 2 kHz)
  std::string source;  ///< the config file
  std::map<std::string, int> lines;  ///< the line of each key read (`section.key`), for messages
  /// The line of `field` (or of its section), 0 when it was not in the file.
  int line_of(const std::string& field) const;

  template <class A>
  void serialize(A& a) {
    a.section("characterize", [&] {
      a("id", id, "campaign name; default: the file's stem");
      a("seed", seed, "seed of every random draw");
    });
    a.section("robot", [&] {
      a("urdf", robot, "the believed model: shipped name or URDF path");
      a("tool_link", tool_link, "the link the sensors are mounted on");
      a("calibration", calibration, "a calibration folder (calibrated.urdf) instead of urdf");
      a("true_urdf", true_robot, "simulation: the arm that really moves (default: urdf)");
    });
    a("cell", cell, "the cell YAML without the object (default: the shipped turntable cell)");
    a.section("object", [&] {
      a("mesh", object_mesh, "simulation: closed object mesh, object frame (default: the shipped cabinet)");
      a("pose", object_pose, "T_base_object at turntable angle 0 [x, y, z, roll, pitch, yaw]");
      a("sources", sources, "simulation: sources in the object frame (acoustic simulate's grammar)");
    });
    a.section("turntable", [&] {
      a("angles_deg", angles_deg, "set-ups (deg); omitted: chosen among candidates_deg");
      a("candidates_deg", candidates_deg, "angles the software may choose from (deg)");
      a("axis_point", axis_point, "[x, y, z] of the table's top centre (default: object.pose's origin)");
      a("axis", axis, "unit axis, base frame");
      a("angle_sigma_deg", angle_sigma_deg,
        "the turntable's stated angle accuracy, 1 sigma (deg): the band includes it, the simulation draws each turn's "
        "error from it");
    });
    a.section("acoustics", [&] {
      a("frequencies", frequencies, "Hz, comma-separated");
      a("distance_m", distance_m, "measurement surface offset from the scanned mesh (m)");
      a("resolution_m", resolution_m, "mean edge of the measurement surface (m)");
      a("elements", elements, "P0 (one point per triangle) or P1 (per vertex)");
      a("sigma_position_m", sigma_position_m, "probe position noise per axis (m)");
      a("sigma_measure", sigma_measure, "relative complex measurement noise");
      a("probe", probe, "pressure or pu (pressure and normal particle velocity)");
      a("sound_speed_m_s", sound_speed_m_s, "m/s");
      a("density_kg_m3", density_kg_m3, "kg/m^3");
      a("regularisation", regularisation, "gcv, lcurve, none or fixed:LAMBDA");
      a("safety_distance_m", safety_distance_m, "the scanned object grows by this for collisions (m)");
    });
    a.section("scan", [&] { a("resolution_m", scan_resolution_m, "target edge of the decimated object mesh (m)"); });
  }

  /// Reads and validates `path`: InputError naming file, line and
  /// `section.key`; relative paths resolve against the file's folder.
  static CharacterizeConfig from_yaml_file(const std::string& path);
  static CharacterizeConfig from_yaml_string(const std::string& text, const std::string& path);
  /// The effective configuration (every key), as YAML.
  std::string to_yaml() const;
  nlohmann::json to_json() const;
  /// InputError naming `section.key` (line 0: the caller adds it).
  void validate() const;
  Iso3 T_base_object() const;
};

}  // namespace metrobot::pipelines
