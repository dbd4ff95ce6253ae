// The acoustic campaign's stages: set-up, reconstruction per frequency, scoring.
#include "metrobot/pipelines/acoustic_campaign.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "metrobot/core/error.hpp"

namespace metrobot::pipelines {

using namespace metrobot::acoustics;

void AcousticSetupOptions::validate() const {
  if (!(circle_radius_m > 0)) throw InputError("", 0, "circle_radius_m", "must be positive (m)");
  if (circle_points < 8) throw InputError("", 0, "circle_points", "need at least 8 points");
  if (needs_complete_surface(method))
    throw InputError("", 0, "method",
                     "BEM needs every point of the closed mesh; a campaign measures only the reachable ones "
                     "(use expansion or equivalent-sources)",
                     to_string(method));
}

std::vector<Vec3> circle_points(const Vec3& c, double r, int n) {
  std::vector<Vec3> pts;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    pts.push_back(c + r * Vec3(std::cos(a), std::sin(a), 0));
  }
  return pts;
}

AcousticSetup acoustic_setup(const TriMesh& mesh, ElementKind elements, const AcousticSetupOptions& o) {
  o.validate();
  AcousticSetup s;
  s.points = measurement_points(mesh, elements);
  if (!fit_sphere(mesh.vertices_m, s.center_m, s.radius_m, 1e-3)) {
    s.center_m = Vec3::Zero();
    for (const auto& v : mesh.vertices_m) s.center_m += v;
    s.center_m /= static_cast<double>(mesh.vertices_m.size());
  }
  ReconstructionOptions& r = s.reconstruction;
  r.method = o.method;
  r.regularisation = o.regularisation;
  r.center_m = s.center_m;
  r.medium = Medium{};
  if (o.source_radius_m > 0)
    r.source_radius_m = o.source_radius_m;
  else if (o.studied_size_m)
    r.source_radius_m = 0.5 * o.studied_size_m->norm();
  else
    r.source_radius_m = 0.4 * s.radius_m;
  s.circle_m = circle_points(s.center_m, o.circle_radius_m, o.circle_points);
  return s;
}

std::vector<FrequencyFit> reconstruct_per_frequency(const std::vector<PressureSample>& samples,
                                                    const FieldReconstructorOptions& options,
                                                    const std::vector<Vec3>& targets) {
  std::map<double, std::vector<const PressureSample*>> by_f;
  for (const auto& s : samples) by_f[s.frequency_hz].push_back(&s);
  std::vector<FrequencyFit> out;
  for (const auto& [f, rows] : by_f) {
    std::vector<Vec3> x;
    std::vector<cd> p;
    for (const auto* r : rows) {
      x.push_back(r->x_m);
      p.push_back(r->pressure_pa);
    }
    FrequencyFit ff;
    ff.frequency_hz = f;
    ff.points = x.size();
    ff.model = make_field_reconstructor(options);
    ff.fit = ff.model->fit(x, p, f);
    const std::vector<char> valid = ff.model->valid_targets(targets);
    ff.invalid_targets = static_cast<size_t>(std::count(valid.begin(), valid.end(), 0));
    ff.predicted = ff.model->predict(targets);
    out.push_back(std::move(ff));
  }
  return out;
}

std::vector<FrequencyScore> score_against_sources(const std::vector<FrequencyFit>& fits,
                                                  const std::vector<Source>& sources, const Medium& medium,
                                                  const std::vector<Vec3>& targets) {
  std::vector<FrequencyScore> out;
  for (const auto& ff : fits) {
    FrequencyScore s;
    s.frequency_hz = ff.frequency_hz;
    for (const auto& c : targets) s.reference.push_back(pressure(sources, c, ff.frequency_hz, medium));
    s.relative_l2_error = relative_l2_error(ff.predicted, s.reference);
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace metrobot::pipelines
