#pragma once
// The acoustic campaign as stages (issue 11.3): each takes a struct and
// returns one, with no file, no CLI flag and no simulated truth but in the
// scorer.
//
//   acoustic_setup()             measurement mesh -> points, expansion centre, source radius, prediction circle
//   (the campaign on the runner and the collection of its journal: jobs/acoustic_*)
//   reconstruct_per_frequency()  measured pressures -> one FieldReconstructor fit per frequency, predictions at targets
//   score_against_sources()      predictions -> relative L2 error against the analytic field (the only stage given
//   truth) acoustic_campaign_section()  (acoustic_report.hpp) the report section from these results
//
// Units m, Hz, Pa; coordinates in the robot base frame; p(t) = Re{P e^{+i w t}},
// an outgoing monopole is e^{-ikr}/(4 pi r) (acoustics/sources.hpp).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "metrobot/acoustics/field_reconstructor.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/acoustics/sources.hpp"

namespace metrobot::pipelines {

using acoustics::cd;

struct AcousticSetupOptions {
  acoustics::ReconstructionMethod method = acoustics::ReconstructionMethod::Expansion;
  acoustics::Regularisation regularisation;
  /// Radius (m) about the mesh centre holding the source (expansion order
  /// ceil(k r) + 3); <= 0: half the diagonal of `studied_size_m` when given,
  /// else 0.4 x the radius of the sphere through the mesh vertices.
  double source_radius_m = -1;
  std::optional<Vec3> studied_size_m;  ///< box size of the cell's studied object (m)
  double circle_radius_m = 0.5;        ///< prediction circle about the mesh centre (horizontal plane)
  int circle_points = 100;
  /// InputError naming the field: circle_radius_m (> 0), circle_points (>= 8),
  /// method (not one that needs every point of the closed mesh).
  void validate() const;
};

struct AcousticSetup {
  std::vector<acoustics::MeasurementPoint> points;  ///< visiting order
  Vec3 center_m = Vec3::Zero();  ///< centre of the sphere through the vertices (1e-3), else their mean
  double radius_m = 0;           ///< of that sphere
  /// method, regularisation, centre and source radius; the medium is the
  /// default until the campaign's device says otherwise.
  acoustics::ReconstructionOptions reconstruction;
  std::vector<Vec3> circle_m;  ///< prediction targets: circle_points at angle 2 pi i / n
};
/// Validates the options and fixes what the mesh decides.
AcousticSetup acoustic_setup(const acoustics::TriMesh& mesh, acoustics::ElementKind elements,
                             const AcousticSetupOptions& options);

/// `n` points on the horizontal circle of radius r about c, from +x counter-clockwise.
std::vector<Vec3> circle_points(const Vec3& c, double r, int n);

/// One fit at one frequency and its prediction at the targets.
struct FrequencyFit {
  double frequency_hz = 0;
  size_t points = 0;  ///< measured points at this frequency
  acoustics::FitReport fit;
  std::vector<cd> predicted;   ///< Pa at the targets
  size_t invalid_targets = 0;  ///< targets where the method is not valid (valid_targets() = 0)
  std::shared_ptr<acoustics::FieldReconstructor> model;  ///< the fitted model (predicts elsewhere)
};
/// Groups the samples by frequency (ascending) and fits a fresh
/// make_field_reconstructor(options) at each, predicting at the targets.
std::vector<FrequencyFit> reconstruct_per_frequency(const std::vector<acoustics::PressureSample>& samples,
                                                    const acoustics::FieldReconstructorOptions& options,
                                                    const std::vector<Vec3>& targets_m);

/// The analytic field at the targets and the prediction's relative L2 error.
struct FrequencyScore {
  double frequency_hz = 0;
  std::vector<cd> reference;     ///< Pa at the targets
  double relative_l2_error = 0;  ///< sqrt(sum |p - q|^2 / sum |q|^2)
};
std::vector<FrequencyScore> score_against_sources(const std::vector<FrequencyFit>& fits,
                                                  const std::vector<acoustics::Source>& sources,
                                                  const acoustics::Medium& medium, const std::vector<Vec3>& targets_m);

}  // namespace metrobot::pipelines
