#pragma once
// `metrobot acoustic mesh sphere | offset`, `simulate`, `predict`, `evaluate`.
// Units m, Hz, Pa; coordinates in the robot base frame; convention
// p(t) = Re{P e^{+i w t}} (see metrobot/acoustics/sources.hpp).
#include <string>

#include "metrobot/pipelines/acoustic_summaries.hpp"

namespace metrobot::jobs {

struct AcousticMeshSphereJob {
  double diameter_m = 0.5;
  double resolution_m = 0.05;    ///< target mean edge length
  std::string elements = "P0";   ///< P0 | P1
  std::string center = "0,0,0";  ///< x,y,z (m)
  std::string output;            ///< MESH (.msh, .ply or .mesh); MESH.points.csv is written beside it
};
/// Writes MESH and MESH.points.csv (x,y,z of the measurement points in
/// visiting order); returns counts, frequency and edge statistics.
pipelines::SphereMeshSummary run_acoustic_mesh_sphere(const AcousticMeshSphereJob& job);

/// `acoustic mesh offset`: a conformal measurement mesh at a distance from an
/// object's surface (acoustics/offset_mesh.hpp).
struct AcousticMeshOffsetJob {
  std::string object;  ///< .ply/.msh/.mesh/.stl/.obj (core/mesh_io.hpp); need not be watertight
  double distance_m = 0.05;
  double resolution_m = 0.02;  ///< target mean edge length
  std::string elements = "P0";
  int smoothing_iterations = 10;
  std::string output;  ///< MESH (.msh, .ply, .mesh); MESH.points.csv beside it
};
/// Writes the offset mesh and its measurement points (visiting order);
/// returns counts, edge statistics, smallest angle and level-set error.
pipelines::OffsetMeshSummary run_acoustic_mesh_offset(const AcousticMeshOffsetJob& job);

struct AcousticSimulateJob {
  std::string mesh;         ///< .msh, .ply or .mesh (checked: watertight, no duplicate nodes)
  std::string points;       ///< instead of a mesh: CSV x,y,z (m), e.g. the targets of a prediction
  std::string elements;     ///< P0 | P1; empty: what the mesh file records, else P0
  std::string source;       ///< spec, see acoustics::parse_source_spec
  std::string frequencies;  ///< "500,1000" or "100:100:1000" (Hz)
  double sigma_position_m = 0.0;
  double sigma_measure = 0.0;  ///< relative
  bool biased_noise = false;
  double biased_phase_sigma_rad = -1.0;  ///< < 0: sigma_measure
  double sound_speed_m_s = 343.0, density_kg_m3 = 1.2;
  unsigned long seed = 1;
  std::string output;  ///< CSV x,y,z,frequency,re,im; provenance in the JSON sidecar
};
/// Simulates the microphone at every measurement point (visiting order) and
/// frequency: rows point-major (all frequencies of a point, then the next
/// point), positions as commanded (noise-free), pressure at the perturbed
/// position with measurement noise. Writes CSV and sidecar JSON; returns the
/// sidecar content.
pipelines::AcousticSimulateSummary run_acoustic_simulate(const AcousticSimulateJob& job);

struct AcousticPredictJob {
  std::string measurements;          ///< CSV x,y,z,frequency,re,im (all frequencies are reconstructed)
  std::string model;                 ///< instead: a characterize model folder (DIR/acoustics: model.json, object.ply)
  std::string targets;               ///< CSV x,y,z (m)
  std::string method = "expansion";  ///< expansion | equivalent-sources | bem-cl | bem-sl
  std::string center;                ///< x,y,z (m); empty: centre of the sphere through the points, else their mean
  int order = -1;                    ///< expansion order; < 0: ceil(k r_src) + 3
  double source_radius_m =
      -1;                  ///< source region radius r_src (m); < 0: estimated per frequency (select_expansion_order)
  double retraction = -1;  ///< equivalent sources on c + retraction (x - c); < 0: two shells at N/k, 0.8 N/k
  std::string regularisation = "gcv";  ///< gcv | lcurve | none | fixed:LAMBDA (relative to s_1)
  double sound_speed_m_s = 343.0, density_kg_m3 = 1.2;
  // ---- BEM (bem-cl, bem-sl); see metrobot/acoustics/bem.hpp ----
  std::string mesh;               ///< measurement mesh = BEM surface (.msh or .ply); required for bem-*
  std::string elements;           ///< P0 (collocation at centroids) | P1 (at vertices); empty: the mesh file's, else P0
  std::string geometry = "auto";  ///< auto | sphere | curved | flat
  double match_tolerance_m = 1e-4;  ///< measurement position to collocation point
  double eta = -1;                  ///< combined-layer coupling (1/m); < 0: eta = k
  double tikhonov = 0;              ///< > 0: Tikhonov lambda (relative to s_1) instead of a plain solve (small n)
  double quadrature_tolerance = 1e-3;
  double gmres_tolerance = 1e-8;
  int lu_max_unknowns = -1;  ///< dense LU up to here, GMRES above; < 0: 300 (bem-cl), 1500 (bem-sl)
  int threads = 2;
  std::string output;  ///< CSV x,y,z,frequency,re,im at the targets (target-major); JSON sidecar beside it
};
/// Groups measurement rows by frequency, fits the chosen model at each
/// frequency, predicts at the targets and writes the CSV and its sidecar.
/// expansion / equivalent-sources (acoustics::reconstruct): per-frequency
/// order, lambda, GCV, dof, residual, condition number. bem-cl / bem-sl
/// (acoustics::bem_solve): the mesh is read once; every measurement row must
/// lie within match_tolerance_m of a collocation point (P0: curved element
/// centroids, P1: vertices) and every collocation point needs exactly one row
/// per frequency, else InputError naming the measurements file, line and
/// field; targets must lie outside a spherical surface. Per frequency:
/// unknowns, solver, iterations, residual, condition estimate, timings.
/// Targets where the method is not valid (inside the source sphere, the
/// equivalent-source surface or the BEM surface) are warned about and listed
/// (`targets_valid`, `invalid_targets`); they and any unreliable fit make
/// `reliable` false with `reliability_issues` (the CLI exits 5).
/// Returns the sidecar content.
pipelines::PredictSummary run_acoustic_predict(const AcousticPredictJob& job);

struct AcousticEvaluateJob {
  std::string predicted;      ///< CSV x,y,z,frequency,re,im
  std::string reference;      ///< CSV x,y,z,frequency,re,im
  double tolerance_m = 1e-6;  ///< position match tolerance
  std::string output;         ///< optional JSON report
};
/// Matches every reference row to a predicted row at the same frequency
/// (relative 1e-9) and position (within tolerance_m); a reference row without
/// a match is an InputError naming the reference file and line. Per
/// frequency: relative L2 error sqrt(sum |p - q|^2 / sum |q|^2), max |p - q|
/// (Pa) and max |p - q| / max |q|.
pipelines::EvaluateSummary run_acoustic_evaluate(const AcousticEvaluateJob& job);

}  // namespace metrobot::jobs
