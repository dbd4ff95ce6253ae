#pragma once
// The characterisation's data as the turntable set-ups give them, simulated
// for tests and benchmarks (header-only; links metrobot::pipelines): the
// probe at the measurement points with position and pressure noise, the
// points of the two turned set-ups sharing their turn's error, a hole no
// set-up reaches. Truth plays the world here only: the estimator gets the
// readings.
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "metrobot/acoustics/pu_probe.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/pipelines/characterize_acoustics.hpp"

namespace testutil {

/// The chain's data on the box, as the turntable set-ups give them: three
/// set-ups by azimuth about the vertical axis through the centre (the one
/// facing +x at the reference angle, two turned ones whose points share
/// their turn's error, a N(0, sigma_turn) draw per seed), the lowest points
/// of one lower edge (near the table, the chain's usual hole: the points
/// within `hole_radius_m` of `hole_center`) measured by none, and the
/// options' pressure and position noise (o.sigma_*). Draws from o.seed.
inline metrobot::pipelines::AcousticMeasure turntable_like_measure(
    const std::vector<metrobot::acoustics::Source>& sources, const metrobot::pipelines::CharacterizeAcousticsOptions& o,
    const metrobot::Vec3& hole_center, double hole_radius_m, int& unmeasured) {
  using namespace metrobot;
  using namespace metrobot::acoustics;
  using namespace metrobot::pipelines;
  return [=, &unmeasured](const std::vector<MeasurementPoint>& pts, const std::vector<double>& freqs) {
    Rng rng(o.seed * 31 + 7);
    std::normal_distribution<double> N(0.0, 1.0);
    const double turn[2] = {o.sigma_turn_rad * N(rng), o.sigma_turn_rad * N(rng)};
    std::vector<ProbeData> out(freqs.size());
    std::vector<Vec3> truly;
    std::vector<int> group;
    unmeasured = 0;
    for (const auto& p : pts) {
      const Vec3 d = p.position_m - o.turn_axis_point_m;
      const double az = std::atan2(d.y(), d.x());
      const int g = std::abs(az) < M_PI / 3 ? -1 : (az > 0 ? 0 : 1);
      group.push_back(g);
      const Vec3 x = p.position_m + o.sigma_position_m * Vec3(N(rng), N(rng), N(rng));
      const double e = g < 0 ? 0.0 : turn[g];
      truly.push_back(o.turn_axis_point_m + Eigen::AngleAxisd(-e, o.turn_axis) * (x - o.turn_axis_point_m));
    }
    for (size_t k = 0; k < freqs.size(); ++k) {
      out[k].frequency_hz = freqs[k];
      out[k].turn_group = group;
      for (size_t i = 0; i < pts.size(); ++i) {
        const bool hole = (pts[i].position_m - hole_center).norm() < hole_radius_m;
        unmeasured += hole && k == 0;
        out[k].pressure_pa.push_back(hole ? cd(NAN, NAN)
                                          : pressure(sources, truly[i], freqs[k], o.medium) *
                                                (1.0 + o.sigma_measure / std::sqrt(2.0) * cd(N(rng), N(rng))));
        if (o.probe == ProbeKind::Pu)  // along the probe axis, the inward normal
          out[k].velocity_m_s.push_back(
              hole ? cd(NAN, NAN)
                   : pts[i].inward_normal.cast<cd>().dot(particle_velocity(sources, truly[i], freqs[k], o.medium)) *
                         (1.0 + o.sigma_velocity / std::sqrt(2.0) * cd(N(rng), N(rng))));
      }
    }
    return out;
  };
}

}  // namespace testutil
