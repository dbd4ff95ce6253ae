// The noise study: unbiased vs the seed's biased measurement noise.
#include "metrobot/pipelines/acoustic_noise_study.hpp"

#include <cmath>

#include <fmt/format.h>

#include "metrobot/acoustics/field_reconstructor.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/microphone.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/geometry.hpp"
#include "metrobot/pipelines/acoustic_campaign.hpp"
#include "metrobot/report/html.hpp"
#include "metrobot/report/svg.hpp"

namespace metrobot::pipelines {

using namespace metrobot::acoustics;

namespace {

/// A source that is not at the centre: a monopole plus a tilted point dipole.
std::vector<Source> off_centre_source() {
  std::vector<Source> src(2);
  src[0].kind = SourceKind::Monopole;
  src[0].position_m = Vec3(0.03, -0.02, 0.04);
  src[1].kind = SourceKind::PointDipole;
  src[1].position_m = Vec3(-0.02, 0.03, 0.0);
  src[1].axis = Vec3(1, 0.5, 0.3).normalized();
  src[1].amplitude = 0.05;
  return src;
}

}  // namespace

NoiseStudyResult run_noise_study(const NoiseStudyOptions& o) {
  NoiseStudyResult r;
  const Medium medium;
  const std::vector<Source> src = off_centre_source();
  const auto circle = circle_points(Vec3::Zero(), 0.5, 100);
  std::vector<cd> ref;
  for (const auto& c : circle) ref.push_back(pressure(src, c, o.frequency_hz, medium));
  ReconstructionOptions ro;
  ro.method = ReconstructionMethod::Expansion;
  ro.source_radius_m = 0.1;  // the sources lie within 0.06 m of the centre
  // Plain least squares (well posed here: tens of coefficients, >= 92
  // points), so the mean prediction shows the data's bias alone, not a
  // noise-dependent regularisation shrinkage.
  ro.regularisation.kind = RegularisationKind::None;
  FieldReconstructorOptions fro;
  fro.reconstruction = ro;
  MicrophoneOptions unb, bia;
  unb.sigma_measure = o.sigma;
  bia.sigma_measure = o.sigma;
  bia.biased = true;
  bia.biased_phase_sigma_rad = 2 * M_PI * o.sigma;  // the seed's script: phase error 2 pi sigma
  r.expected_biased_gain = bia.mean_factor();
  Rng rng(o.seed);
  for (double h : o.edges_m) {
    GeodesicSphereOptions so;
    so.diameter_m = o.diameter_m;
    so.target_edge_m = h;
    const TriMesh mesh = geodesic_sphere(so);
    const auto pts = measurement_points(mesh, ElementKind::P1);
    std::vector<Vec3> x;
    std::vector<cd> p;
    for (const auto& m : pts) {
      x.push_back(m.position_m);
      p.push_back(pressure(src, m.position_m, o.frequency_hz, medium));
    }
    double eu = 0, eb = 0, gu = 0, gb = 0;
    for (int t = 0; t < o.trials; ++t) {
      for (int which = 0; which < 2; ++which) {
        std::vector<cd> noisy;
        for (const auto& v : p) noisy.push_back(add_measurement_noise(v, which == 0 ? unb : bia, rng));
        const auto rec = make_field_reconstructor(fro);
        rec->fit(x, noisy, o.frequency_hz);
        const auto pred = rec->predict(circle);
        cd num = 0;
        double den = 0;
        for (size_t i = 0; i < pred.size(); ++i) {
          num += pred[i] * std::conj(ref[i]);
          den += std::norm(ref[i]);
        }
        const double e = relative_l2_error(pred, ref), g = num.real() / den;
        (which == 0 ? eu : eb) += e / o.trials;
        (which == 0 ? gu : gb) += g / o.trials;
      }
    }
    r.points.push_back(static_cast<int>(pts.size()));
    r.error_unbiased.push_back(eu);
    r.error_biased.push_back(eb);
    r.gain_unbiased.push_back(gu);
    r.gain_biased.push_back(gb);
  }
  r.html = noise_study_section(r, o);
  return r;
}

std::string noise_study_section(const NoiseStudyResult& r, const NoiseStudyOptions& o) {
  std::vector<double> n(r.points.begin(), r.points.end());
  report::ChartOptions c;
  c.title = fmt::format("{:g} % noise: prediction error vs number of points ({:g} Hz)", 100 * o.sigma, o.frequency_hz);
  c.x_label = "measurement points (P1 sphere, D = 0.5 m)";
  c.y_label = "relative L2 error on the circle";
  c.log_y = true;
  const std::string e_svg =
      report::line_chart({report::Series{"unbiased (complex circular) noise", n, r.error_unbiased},
                          report::Series{"the reference setup's biased model", n, r.error_biased}},
                         c);
  report::ChartOptions g;
  g.title = "Mean amplitude of the prediction relative to the truth";
  g.x_label = c.x_label;
  g.y_label = "Re <p, q> / |q|^2";
  g.y_from_zero = false;
  const std::string g_svg = report::line_chart(
      {report::Series{"unbiased noise", n, r.gain_unbiased}, report::Series{"biased model", n, r.gain_biased},
       report::Series{fmt::format("exp(-σφ²/2) = {:.4f}", r.expected_biased_gain), n,
                      std::vector<double>(n.size(), r.expected_biased_gain), "#888", false, true}},
      g);
  report::HtmlReport frag("");
  frag.paragraph(fmt::format(
      "Off-centre monopole + point dipole, spherical-wave expansion by least squares, {} noise draws per mesh. With "
      "unbiased noise "
      "the error falls from {:.3g} ({} points) to {:.3g} ({} points) and the predicted amplitude stays unbiased "
      "({:.4f}); the reference setup's model P(1+e_a)e^(i e_φ), σφ = 2π σ, shrinks every amplitude by exp(-σφ²/2) = "
      "{:.4f} on average "
      "(measured {:.4f} at {} points), a bias that no number of points removes.",
      o.trials, r.error_unbiased.front(), r.points.front(), r.error_unbiased.back(), r.points.back(),
      r.gain_unbiased.back(), r.expected_biased_gain, r.gain_biased.back(), r.points.back()));
  frag.figure(e_svg, "Error of the prediction on the r = 0.5 m circle against the number of measurement points.");
  frag.figure(g_svg,
              "Amplitude gain of the prediction: the biased model's shrinkage is independent of the number of points.");
  return frag.body();
}

}  // namespace metrobot::pipelines
