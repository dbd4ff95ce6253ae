// The acoustic stage of `characterize`: measurement surface, measurement,
// holography on the believed object, band, comparisons, PU/Kirchhoff.
#include "metrobot/pipelines/characterize_acoustics.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/acoustics/kirchhoff.hpp"
#include "metrobot/acoustics/microphone.hpp"
#include "metrobot/acoustics/pu_probe.hpp"
#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/timing.hpp"

namespace metrobot::pipelines {

using namespace metrobot::acoustics;
using ojson = nlohmann::ordered_json;

namespace {

void require(bool ok, const char* field, const std::string& what, double value) {
  if (!ok) throw InputError("", 0, field, what, fmt::format("{}", value));
}

Vec3 box_center(const TriMesh& m) { return 0.5 * (mesh_min(m) + mesh_max(m)); }

/// Outward normal velocity of the true sources at the holography's collocation points.
std::vector<cd> true_velocity(const BemProblem& P, const std::vector<Source>& src, double f, const Medium& med) {
  std::vector<cd> v;
  for (size_t i = 0; i < P.collocation_m.size(); ++i)
    v.push_back(P.collocation_normal[i].cast<cd>().dot(particle_velocity(src, P.collocation_m[i], f, med)));
  return v;
}

std::vector<cd> true_pressure(const std::vector<Vec3>& x, const std::vector<Source>& src, double f, const Medium& med) {
  std::vector<cd> p;
  for (const Vec3& y : x) p.push_back(pressure(src, y, f, med));
  return p;
}

std::vector<Vec3> positions(const std::vector<MeasurementPoint>& pts) {
  std::vector<Vec3> x;
  for (const auto& p : pts) x.push_back(p.position_m);
  return x;
}

/// Holography and its band at one frequency.
void holography_frequency(CharacterizeAcousticsResult& r, const ProbeData& d, CharacterizeAcousticsFrequency& out,
                          Rng& rng, const std::string& source) {
  const auto& o = r.options;
  auto t0 = std::chrono::steady_clock::now();
  auto model = std::make_shared<const HolographyModel>(
      holography_model(r.object, positions(r.points), d.frequency_hz, r.holography_options, source));
  out.model_s = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  out.holography =
      std::make_shared<const HolographyResult>(holography_solve(model, d.pressure_pa, r.holography_options, source));
  out.far_pa = holography_predict(*out.holography, r.far_targets, r.holography_options);
  out.near_pa = holography_predict(*out.holography, r.near_targets, r.holography_options);
  out.solve_s = seconds_since(t0);
  if (o.uncertainty_draws > 0) {
    t0 = std::chrono::steady_clock::now();
    MeasurementNoise noise{o.sigma_measure, o.sigma_position_m, {}, {}};
    for (int i : r.unmeasured) noise.unmeasured_m.push_back(r.planned_points[size_t(i)].position_m);
    if (o.sigma_turn_rad > 0 && !r.data.empty())
      for (size_t i = 0; i < r.data.front().turn_group.size(); ++i) {
        const int g = r.data.front().turn_group[i];
        if (g < 0) continue;
        while (noise.turns.size() <= size_t(g))
          noise.turns.push_back({o.turn_axis_point_m, o.turn_axis, o.sigma_turn_rad, {}});
        noise.turns[size_t(g)].points.push_back(int(i));
      }
    const auto bands = holography_uncertainty_sets(*out.holography, {r.far_targets, r.near_targets}, noise,
                                                   r.holography_options, o.uncertainty_draws, rng);
    out.far_band = bands[0];
    out.near_band = bands[1];
    out.band_s = seconds_since(t0);
  }
}

/// Equivalent sources and the expansion on the same pressures.
void compare_frequency(const CharacterizeAcousticsResult& r, const ProbeData& d, CharacterizeAcousticsFrequency& out) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Vec3> x = positions(r.points);
  for (ReconstructionMethod m : {ReconstructionMethod::EquivalentSources, ReconstructionMethod::Expansion}) {
    FieldReconstructorOptions fo;
    fo.reconstruction.method = m;
    fo.reconstruction.center_m = box_center(r.object);
    fo.reconstruction.regularisation = r.options.regularisation;
    fo.reconstruction.medium = r.options.medium;
    const auto rec = make_field_reconstructor(fo);
    const FitReport rep = rec->fit(x, d.pressure_pa, d.frequency_hz);
    if (m == ReconstructionMethod::EquivalentSources) {
      out.equivalent_sources = rep;
      out.equivalent_far_pa = rec->predict(r.far_targets);
      out.equivalent_near_pa = rec->predict(r.near_targets);
    } else {
      out.expansion = rep;
      out.expansion_far_pa = rec->predict(r.far_targets);
      out.expansion_near_pa = rec->predict(r.near_targets);
    }
  }
  out.compare_s = seconds_since(t0);
}

/// The holography's pressure and velocity along each point's probe axis
/// (the inward normal): v = i grad p / (w rho) by central differences.
void holography_probe_values(const CharacterizeAcousticsResult& r, const CharacterizeAcousticsFrequency& out,
                             const std::vector<MeasurementPoint>& pts, std::vector<cd>& p, std::vector<cd>& v) {
  const double h = 1e-4;
  std::vector<Vec3> x;
  for (const auto& q : pts) {
    x.push_back(q.position_m);
    x.push_back(q.position_m + h * q.inward_normal);
    x.push_back(q.position_m - h * q.inward_normal);
  }
  const std::vector<cd> u = holography_predict(*out.holography, x, r.holography_options);
  const cd to_v(0, 1.0 / (2 * M_PI * out.frequency_hz * r.options.medium.density_kg_m3));
  for (size_t i = 0; i < pts.size(); ++i) {
    p.push_back(u[3 * i]);
    v.push_back(to_v * (u[3 * i + 1] - u[3 * i + 2]) / (2 * h));
  }
}

/// The direct Kirchhoff-Helmholtz integral of the PU data on the
/// measurement surface. With a hole (points no set-up measured) it runs
/// twice: the hole left out (its elements carry nothing: no inverse problem
/// at all, the aperture truncated), and filled with the holography's
/// pressure and velocity there (flagged: that share is the inverse problem's).
void kirchhoff_frequency(const CharacterizeAcousticsResult& r, const ProbeData& d,
                         CharacterizeAcousticsFrequency& out) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<cd> p(r.planned_points.size(), 0.0), v(r.planned_points.size(), 0.0);
  std::vector<char> measured(r.planned_points.size(), 1);
  for (int i : r.unmeasured) measured[size_t(i)] = 0;
  for (size_t i = 0, j = 0; i < r.planned_points.size(); ++i)
    if (measured[i]) p[i] = d.pressure_pa[j], v[i] = d.velocity_m_s[j], ++j;
  auto integral = [&] {
    const SurfaceField field = pu_surface_field(r.planned_points, r.options.elements, p, v, "measure");
    return kirchhoff_helmholtz(r.surface.mesh, field, d.frequency_hz, r.options.medium, r.far_targets,
                               "measurement surface");
  };
  out.kirchhoff_far_pa = integral();
  if (!r.unmeasured.empty()) {
    out.kirchhoff_holed_far_pa = out.kirchhoff_far_pa;
    std::vector<MeasurementPoint> hole;
    for (int i : r.unmeasured) hole.push_back(r.planned_points[size_t(i)]);
    std::vector<cd> hp, hv;
    holography_probe_values(r, out, hole, hp, hv);
    for (size_t k = 0; k < hole.size(); ++k) p[size_t(r.unmeasured[k])] = hp[k], v[size_t(r.unmeasured[k])] = hv[k];
    out.kirchhoff_far_pa = integral();
  }
  out.kirchhoff_vs_holography_far = relative_l2_error(out.kirchhoff_far_pa, out.far_pa);
  out.kirchhoff_s = seconds_since(t0);
}

void score_frequency(const CharacterizeAcousticsResult& r, const AcousticTruth& t,
                     CharacterizeAcousticsFrequency& out) {
  const double f = out.frequency_hz;
  const Medium& med = r.options.medium;
  const std::vector<cd> far = true_pressure(r.far_targets, t.sources, f, med),
                        near = true_pressure(r.near_targets, t.sources, f, med);
  out.holography_error.far = relative_l2_error(out.far_pa, far);
  out.holography_error.near = relative_l2_error(out.near_pa, near);
  out.holography_error.velocity = relative_l2_error(out.holography->normal_velocity,
                                                    true_velocity(out.holography->model->problem, t.sources, f, med));
  if (!out.kirchhoff_far_pa.empty()) out.kirchhoff_error.far = relative_l2_error(out.kirchhoff_far_pa, far);
  if (!out.kirchhoff_holed_far_pa.empty())
    out.kirchhoff_holed_error_far = relative_l2_error(out.kirchhoff_holed_far_pa, far);
  if (out.equivalent_sources) {
    out.equivalent_error.far = relative_l2_error(out.equivalent_far_pa, far);
    out.equivalent_error.near = relative_l2_error(out.equivalent_near_pa, near);
    out.expansion_error.far = relative_l2_error(out.expansion_far_pa, far);
    out.expansion_error.near = relative_l2_error(out.expansion_near_pa, near);
  }
}

void check_data(const CharacterizeAcousticsResult& r, const std::vector<ProbeData>& data) {
  const auto& o = r.options;
  if (data.size() != o.frequencies_hz.size())
    throw InputError("", 0, "measure",
                     fmt::format("{} frequencies measured for {} asked", data.size(), o.frequencies_hz.size()));
  for (size_t i = 0; i < data.size(); ++i) {
    const ProbeData& d = data[i];
    if (d.frequency_hz != o.frequencies_hz[i])
      throw InputError("", 0, fmt::format("measure[{}].frequency_hz", i), "not the frequency asked",
                       fmt::format("{} (asked {})", d.frequency_hz, o.frequencies_hz[i]));
    if (d.pressure_pa.size() != r.points.size())
      throw InputError("", 0, fmt::format("measure[{}].pressure_pa", i),
                       fmt::format("{} pressures for {} points", d.pressure_pa.size(), r.points.size()));
    if (!d.turn_group.empty() && d.turn_group.size() != r.points.size())
      throw InputError("", 0, fmt::format("measure[{}].turn_group", i),
                       fmt::format("{} set-up groups for {} points", d.turn_group.size(), r.points.size()));
    if (o.probe == ProbeKind::Pu && d.velocity_m_s.size() != r.points.size())
      throw InputError(
          "", 0, fmt::format("measure[{}].velocity_m_s", i),
          fmt::format("a PU probe gives {} velocities for {} points", d.velocity_m_s.size(), r.points.size()));
  }
}

/// Drops the points with a NaN pressure (not measured by any set-up) from
/// the points and the data; the Kirchhoff integral needs the whole surface.
void keep_measured(CharacterizeAcousticsResult& r) {
  r.planned_points = r.points;
  std::vector<char> keep(r.points.size(), 1);
  for (const ProbeData& d : r.data)
    for (size_t i = 0; i < d.pressure_pa.size(); ++i)
      if (!std::isfinite(d.pressure_pa[i].real()) || !std::isfinite(d.pressure_pa[i].imag()) ||
          (!d.velocity_m_s.empty() && !std::isfinite(std::abs(d.velocity_m_s[i]))))
        keep[i] = 0;
  std::vector<acoustics::MeasurementPoint> pts;
  for (size_t i = 0; i < keep.size(); ++i)
    if (keep[i])
      pts.push_back(r.points[i]);
    else
      r.unmeasured.push_back(int(i));
  if (r.unmeasured.empty()) return;
  if (pts.empty()) throw InputError("", 0, "measure", "no point of the measurement surface was measured");
  for (ProbeData& d : r.data) {
    std::vector<cd> p, v;
    std::vector<int> g;
    for (size_t i = 0; i < keep.size(); ++i)
      if (keep[i]) {
        p.push_back(d.pressure_pa[i]);
        if (!d.velocity_m_s.empty()) v.push_back(d.velocity_m_s[i]);
        if (i < d.turn_group.size()) g.push_back(d.turn_group[i]);
      }
    d.pressure_pa = std::move(p);
    d.velocity_m_s = std::move(v);
    d.turn_group = std::move(g);
  }
  r.points = std::move(pts);
  if (r.options.probe == ProbeKind::Pu)
    r.kirchhoff_note = fmt::format(
        "the Kirchhoff-Helmholtz integral needs the whole closed measurement surface; {} of its {} points were not "
        "measured: their pressure and velocity are the holography's (kirchhoff), or nothing (kirchhoff_holed)",
        r.unmeasured.size(), r.planned_points.size());
}

}  // namespace

void CharacterizeAcousticsOptions::validate() const {
  if (frequencies_hz.empty()) throw InputError("", 0, "frequencies_hz", "at least one frequency (Hz)");
  for (double f : frequencies_hz) require(std::isfinite(f) && f > 0, "frequencies_hz", "must be positive (Hz)", f);
  require(std::isfinite(distance_m) && distance_m > 0, "distance_m", "must be positive (m)", distance_m);
  require(std::isfinite(resolution_m) && resolution_m > 0, "resolution_m", "must be positive (m)", resolution_m);
  require(std::isfinite(sigma_measure) && sigma_measure >= 0, "sigma_measure", "must be >= 0 (relative)",
          sigma_measure);
  require(std::isfinite(sigma_velocity) && sigma_velocity >= 0, "sigma_velocity", "must be >= 0 (relative)",
          sigma_velocity);
  require(std::isfinite(sigma_position_m) && sigma_position_m >= 0, "sigma_position_m", "must be >= 0 (m)",
          sigma_position_m);
  require(std::isfinite(sigma_turn_rad) && sigma_turn_rad >= 0, "sigma_turn_rad", "must be >= 0 (rad)", sigma_turn_rad);
  require(turn_axis.allFinite() && turn_axis.norm() > 0, "turn_axis", "must be a non-zero direction", turn_axis.norm());
  require(uncertainty_draws >= 0, "uncertainty_draws", "must be >= 0", uncertainty_draws);
  require(std::isfinite(far_radius_m) && far_radius_m > 0, "far_radius_m", "must be positive (m)", far_radius_m);
  require(std::isfinite(near_distance_m) && near_distance_m > 0 && near_distance_m < distance_m, "near_distance_m",
          "must be positive and below distance_m (inside the measurement surface)", near_distance_m);
  require(threads >= 1, "threads", "must be at least 1", threads);
  medium.validate();
}

AcousticMeasure simulated_acoustic_measure(std::vector<Source> sources, const CharacterizeAcousticsOptions& o) {
  return [sources = std::move(sources), o](const std::vector<MeasurementPoint>& pts, const std::vector<double>& freqs) {
    Rng rng(o.seed * 1000003ULL + 11ULL);
    const std::vector<Vec3> actual = perturb_positions(positions(pts), o.sigma_position_m, rng);
    PuProbeOptions probe;
    probe.microphone.sigma_measure = o.sigma_measure;
    probe.sigma_velocity = o.sigma_velocity;
    std::vector<ProbeData> out;
    for (double f : freqs) {
      ProbeData d;
      d.frequency_hz = f;
      for (size_t i = 0; i < pts.size(); ++i) {
        if (o.probe == ProbeKind::Pu) {
          const PuReading r = pu_probe_reading(sources, actual[i], pts[i].inward_normal, f, o.medium, probe, rng);
          d.pressure_pa.push_back(r.pressure_pa);
          d.velocity_m_s.push_back(r.velocity_m_s);
        } else {
          d.pressure_pa.push_back(
              add_measurement_noise(pressure(sources, actual[i], f, o.medium), probe.microphone, rng));
        }
      }
      out.push_back(std::move(d));
    }
    return out;
  };
}

std::string format_surface_velocity_csv(const std::vector<SurfaceVelocitySample>& rows) {
  std::vector<std::vector<double>> t;
  t.reserve(rows.size());
  for (const auto& s : rows)
    t.push_back({s.x_m.x(), s.x_m.y(), s.x_m.z(), s.normal.x(), s.normal.y(), s.normal.z(), s.frequency_hz,
                 s.velocity_m_s.real(), s.velocity_m_s.imag()});
  return format_csv({"x", "y", "z", "nx", "ny", "nz", "frequency", "re", "im"}, t);
}

CharacterizeAcousticsResult characterize_acoustics(const TriMesh& object, const CharacterizeAcousticsOptions& o,
                                                   const AcousticMeasure& measure, const AcousticTruth* truth,
                                                   const std::string& source) {
  o.validate();
  CharacterizeAcousticsResult r;
  r.options = o;
  r.object = object;
  check_mesh(object, source);
  if (const auto x = find_self_intersection(object))
    throw InputError(
        source, 0, "mesh",
        fmt::format("intersects itself (triangle {} crosses triangle {} at ({:.4f}, {:.4f}, {:.4f}) m)",
                    x->edge_triangle, x->pierced_triangle, x->point_m.x(), x->point_m.y(), x->point_m.z()));
  r.holography_options.surface.elements = o.object_elements;
  r.holography_options.regularisation = o.regularisation;
  r.holography_options.medium = o.medium;
  r.holography_options.threads = o.threads;
  r.holography_options.layer = o.layer;
  r.holography_options.compress_above = o.compress_above;
  r.times.time("measurement_surface", [&] {
    OffsetMeshOptions so;
    so.distance_m = o.distance_m;
    so.target_edge_m = o.resolution_m;
    r.surface = offset_mesh(object, so, source);
    r.points = measurement_points(r.surface.mesh, o.elements);
    OffsetMeshOptions no = so;
    no.distance_m = o.near_distance_m;
    r.near_targets = offset_mesh(object, no, source).mesh.vertices_m;
    GeodesicSphereOptions far;
    far.diameter_m = 2 * o.far_radius_m;
    far.target_edge_m = o.far_radius_m / 3;
    far.center_m = r.far_center_m = box_center(object);
    r.far_targets = geodesic_sphere(far).vertices_m;
  });
  r.data = r.times.time("measure", [&] { return measure(r.points, o.frequencies_hz); });
  check_data(r, r.data);
  keep_measured(r);
  Rng rng(o.seed * 7919ULL + 3ULL);
  for (const ProbeData& d : r.data) {
    CharacterizeAcousticsFrequency fr;
    fr.frequency_hz = d.frequency_hz;
    spdlog::info("holography at {:g} Hz ({} of {}): {} measured points, the model, the solve{}", d.frequency_hz,
                 r.frequencies.size() + 1, r.data.size(), r.points.size(), o.uncertainty_draws > 0 ? ", the band" : "");
    holography_frequency(r, d, fr, rng, source);
    spdlog::info("holography at {:g} Hz: lambda {:.2e}, residual {:.2e}; model {:.0f} s, band {:.0f} s", d.frequency_hz,
                 fr.holography->fit.lambda, fr.holography->fit.residual_rel, fr.model_s, fr.band_s);
    if (o.compare) compare_frequency(r, d, fr);
    if (o.probe == ProbeKind::Pu) kirchhoff_frequency(r, d, fr);
    if (truth) score_frequency(r, *truth, fr);
    const BemProblem& P = fr.holography->model->problem;
    for (size_t i = 0; i < P.collocation_m.size(); ++i)
      r.surface_velocity.push_back(
          {P.collocation_m[i], P.collocation_normal[i], d.frequency_hz, fr.holography->normal_velocity[i]});
    r.times.add("holography", fr.model_s + fr.solve_s);
    r.times.add("uncertainty", fr.band_s);
    r.times.add("comparisons", fr.compare_s);
    r.times.add("kirchhoff", fr.kirchhoff_s);
    r.frequencies.push_back(std::move(fr));
  }
  r.scored = truth != nullptr;
  return r;
}

void require_outside_object(const acoustics::TriMesh& object, const std::vector<Vec3>& targets) {
  for (size_t i = 0; i < targets.size(); ++i)
    if (inside_closed_mesh(object, targets[i]))
      throw InputError("", 0, fmt::format("targets[{}]", i),
                       fmt::format("({:.4f}, {:.4f}, {:.4f}) m lies inside the object", targets[i].x(), targets[i].y(),
                                   targets[i].z()));
}

std::vector<PressureSample> characterize_predict(const CharacterizeAcousticsResult& r,
                                                 const std::vector<Vec3>& targets) {
  require_outside_object(r.object, targets);
  std::vector<PressureSample> out;
  for (const auto& fr : r.frequencies) {
    const std::vector<cd> p = holography_predict(*fr.holography, targets, r.holography_options);
    for (size_t i = 0; i < targets.size(); ++i) out.push_back({targets[i], fr.frequency_hz, p[i]});
  }
  return out;
}

namespace {

ojson figures_json(const FieldFigures& f) {
  ojson j = ojson::object();
  if (std::isfinite(f.far)) j["far"] = f.far;
  if (std::isfinite(f.near)) j["near"] = f.near;
  if (std::isfinite(f.velocity)) j["velocity"] = f.velocity;
  return j;
}

ojson fit_json(const FitReport& f) {
  return {{"unknowns", f.unknowns},
          {"order", f.order},
          {"criterion", f.regularisation.criterion},
          {"lambda", f.regularisation.lambda},
          {"residual_rel", f.regularisation.residual_rel},
          {"reliable", f.reliable}};
}

ojson frequency_json(const CharacterizeAcousticsResult& r, const CharacterizeAcousticsFrequency& f) {
  const TikhonovResult& t = f.holography->fit;
  ojson j = {{"frequency_hz", f.frequency_hz}};
  const auto& model = *f.holography->model;
  j["holography"] = {
      {"unknowns", model.problem.unknowns()},
      {"velocity_operator", {{"compressed", bool(model.velocity_compressed)}, {"mb", model.velocity_bytes / 1e6}}},
      {"regularisation", to_string(r.options.regularisation)},
      {"lambda", t.lambda},
      {"gcv", t.gcv},
      {"effective_dof", t.dof},
      {"residual_rel", t.residual_rel},
      {"condition", t.condition},
      {"at_upper_border", t.at_upper_border}};
  if (r.options.uncertainty_draws > 0)
    j["band"] = {{"far_median", f.far_band.pressure_rel_median},
                 {"far_p90", f.far_band.pressure_rel_p90},
                 {"near_median", f.near_band.pressure_rel_median},
                 {"near_p90", f.near_band.pressure_rel_p90},
                 {"velocity_median", f.far_band.velocity_rel_median},
                 {"velocity_p90", f.far_band.velocity_rel_p90},
                 {"velocity_stencil", f.far_band.velocity_stencil_rel},
                 {"noise_scale", f.far_band.noise_scale},
                 {"prior_alpha", f.far_band.prior_alpha},
                 {"prior_calibration", f.far_band.prior_calibration}};
  if (f.equivalent_sources) j["equivalent_sources"] = fit_json(*f.equivalent_sources);
  if (f.expansion) j["expansion"] = fit_json(*f.expansion);
  if (!f.kirchhoff_far_pa.empty()) j["kirchhoff_vs_holography_far"] = f.kirchhoff_vs_holography_far;
  if (!f.kirchhoff_holed_far_pa.empty())
    j["kirchhoff_holed_vs_holography_far"] = relative_l2_error(f.kirchhoff_holed_far_pa, f.far_pa);
  if (r.scored) {
    ojson e = {{"holography", figures_json(f.holography_error)}};
    if (!f.kirchhoff_far_pa.empty()) e["kirchhoff"] = figures_json(f.kirchhoff_error);
    if (std::isfinite(f.kirchhoff_holed_error_far)) e["kirchhoff_holed"] = {{"far", f.kirchhoff_holed_error_far}};
    if (f.equivalent_sources) e["equivalent_sources"] = figures_json(f.equivalent_error);
    if (f.expansion) e["expansion"] = figures_json(f.expansion_error);
    j["errors"] = e;
  }
  j["timing"] = {{"model_s", f.model_s},
                 {"solve_s", f.solve_s},
                 {"band_s", f.band_s},
                 {"comparisons_s", f.compare_s},
                 {"kirchhoff_s", f.kirchhoff_s}};
  return j;
}

}  // namespace

nlohmann::ordered_json characterize_acoustics_summary(const CharacterizeAcousticsResult& r) {
  const auto& o = r.options;
  ojson j;
  j["convention"] = kConvention;
  j["probe"] = to_string(o.probe);
  j["layer"] = to_string(o.layer);
  j["measurement_surface"] = {{"distance_m", o.distance_m},
                              {"resolution_m", o.resolution_m},
                              {"elements", to_string(o.elements)},
                              {"points", r.planned_points.size()},
                              {"measured", r.points.size()},
                              {"mean_edge_m", r.surface.edges.mean_m},
                              {"max_level_error_m", r.surface.max_level_error_m}};
  if (o.uncertainty_draws > 0)
    j["band_note"] =
        "far and near: the posterior band (stated noise, turntable angles, the hole); velocity: the same with the "
        "velocity stencil's own error (velocity_stencil) in quadrature. Measured over 20 seeds at 2 kHz "
        "(tests, bench/characterize_band): on the 25 cm box every band covers the errors; on the shipped cabinet "
        "the far and velocity bands hold but the near band is short (10 of 20 errors below its p90, their median "
        "1.07 times the band's); the scan's geometric error is not in the band";
  j["stated_noise"] = {{"sigma_measure", o.sigma_measure},
                       {"sigma_velocity", o.sigma_velocity},
                       {"sigma_position_m", o.sigma_position_m},
                       {"sigma_turn_deg", o.sigma_turn_rad * 180 / M_PI},
                       {"draws", o.uncertainty_draws}};
  j["targets"] = {{"far_radius_m", o.far_radius_m},
                  {"far", r.far_targets.size()},
                  {"near_distance_m", o.near_distance_m},
                  {"near", r.near_targets.size()}};
  if (!r.kirchhoff_note.empty()) j["kirchhoff_note"] = r.kirchhoff_note;
  ojson fs = ojson::array();
  for (const auto& f : r.frequencies) fs.push_back(frequency_json(r, f));
  j["frequencies"] = fs;
  j["timing"] = r.times.to_json();
  return j;
}

}  // namespace metrobot::pipelines
