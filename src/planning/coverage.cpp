#include "metrobot/planning/coverage.hpp"

#include <cmath>
#include <cstdint>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"

namespace metrobot::plan {

Iso3 Turntable::rotation(double angle_rad) const {
  const Eigen::AngleAxisd R(angle_rad, axis.normalized());
  return Eigen::Translation3d(axis_point_m) * R * Eigen::Translation3d(-axis_point_m);
}

void Turntable::validate() const {
  if (!axis_point_m.allFinite()) throw InputError("", 0, "axis_point_m", "must be finite (m)");
  if (!axis.allFinite() || std::abs(axis.norm() - 1) > 1e-6)
    throw InputError("", 0, "axis", "must be a unit vector", fmt::format("{}", axis.norm()));
}

void CoverageOptions::validate() const {
  if (max_setups < 1) throw InputError("", 0, "max_setups", "must be at least 1", fmt::format("{}", max_setups));
  if (!(std::isfinite(min_gain_fraction) && min_gain_fraction >= 0 && min_gain_fraction < 1))
    throw InputError("", 0, "min_gain_fraction", "must be in [0, 1)", fmt::format("{}", min_gain_fraction));
}

namespace {

bool ok(const WaypointResult& w) { return w.verdict == Verdict::Reachable; }

using Bits = std::vector<std::uint64_t>;

Bits reach_bits(const std::vector<WaypointResult>& r) {
  Bits b((r.size() + 63) / 64, 0);
  for (size_t i = 0; i < r.size(); ++i)
    if (ok(r[i])) b[i / 64] |= std::uint64_t(1) << (i % 64);
  return b;
}

int count_union(const std::vector<Bits>& bits, const std::vector<int>& subset) {
  int n = 0;
  for (size_t w = 0; w < bits.front().size(); ++w) {
    std::uint64_t u = 0;
    for (int a : subset) u |= bits[size_t(a)][w];
    n += __builtin_popcountll(u);
  }
  return n;
}

/// The k-subset of angles covering the most points (ties: the first in
/// lexicographic order), by enumeration.
std::vector<int> best_subset(const std::vector<Bits>& bits, int k, int* covered) {
  const int m = int(bits.size());
  std::vector<int> idx(static_cast<size_t>(k)), best;
  for (int i = 0; i < k; ++i) idx[size_t(i)] = i;
  *covered = -1;
  while (true) {
    const int c = count_union(bits, idx);
    if (c > *covered) *covered = c, best = idx;
    int i = k - 1;
    while (i >= 0 && idx[size_t(i)] == m - k + i) --i;
    if (i < 0) break;
    ++idx[size_t(i)];
    for (int j = i + 1; j < k; ++j) idx[size_t(j)] = idx[size_t(j - 1)] + 1;
  }
  return best;
}

double binomial(int m, int k) {
  double c = 1;
  for (int i = 1; i <= k; ++i) c = c * (m - k + i) / i;
  return c;
}

/// Fewest set-ups that cover what all candidates cover (exact while the
/// subsets are few enough to enumerate, else greedy), each added set-up
/// bringing at least min_gain_fraction of the points.
std::vector<int> choose_setups(const CoveragePlan& p, int n, const CoverageOptions& o) {
  std::vector<Bits> bits;
  for (const auto& r : p.reach) bits.push_back(reach_bits(r));
  const int m = int(bits.size());
  std::vector<int> all(static_cast<size_t>(m));
  for (int a = 0; a < m; ++a) all[size_t(a)] = a;
  const int coverable = n > 0 ? count_union(bits, all) : 0;
  std::vector<int> chosen;
  int covered = 0;
  for (int k = 1; k <= std::min(o.max_setups, m) && covered < coverable; ++k) {
    std::vector<int> next;
    int c = 0;
    if (binomial(m, k) <= 2e5) {
      next = best_subset(bits, k, &c);
    } else {  // greedy: add the angle that brings the most
      next = chosen;
      int best = -1;
      for (int a = 0; a < m; ++a) {
        next.push_back(a);
        const int ca = count_union(bits, next);
        next.pop_back();
        if (ca > c) c = ca, best = a;
      }
      next.push_back(best);
    }
    if (!chosen.empty() && c - covered < o.min_gain_fraction * n) break;
    chosen = next;
    covered = c;
  }
  return chosen;
}

std::string reasons(const CoveragePlan& p, int i) {
  std::string s;
  for (size_t a = 0; a < p.reach.size(); ++a) {
    const auto& w = p.reach[a][size_t(i)];
    if (!s.empty()) s += "; ";
    s += fmt::format("angle {:g} deg: {}", p.candidate_angles_rad[a] * 180 / M_PI,
                     ok(w) ? "reachable (set-up not chosen)" : w.reason);
  }
  return s;
}

}  // namespace

CoveragePlan plan_coverage(int n_points, const std::vector<double>& angles, const ReachAtAngle& reach,
                           const CoverageOptions& o, bool use_all) {
  o.validate();
  MB_EXPECT(n_points >= 0 && !angles.empty(), "plan_coverage needs candidate angles");
  CoveragePlan p;
  p.candidate_angles_rad = angles;
  for (double a : angles) {
    p.reach.push_back(reach(a));
    MB_EXPECT(int(p.reach.back().size()) == n_points,
              fmt::format("reach returned {} results for {} points", p.reach.back().size(), n_points));
  }
  if (use_all)
    for (int a = 0; a < int(angles.size()); ++a) p.setups.push_back(a);
  else
    p.setups = choose_setups(p, n_points, o);
  p.setup_of_point.assign(size_t(n_points), -1);
  p.points_per_setup.assign(p.setups.size(), 0);
  p.reason_unreachable.assign(size_t(n_points), "");
  for (int i = 0; i < n_points; ++i) {
    double best_clearance = -1;
    for (size_t s = 0; s < p.setups.size(); ++s) {
      const auto& w = p.reach[size_t(p.setups[s])][size_t(i)];
      if (ok(w) && w.clearance_m > best_clearance) {
        best_clearance = w.clearance_m;
        p.setup_of_point[size_t(i)] = int(s);
      }
    }
    bool any = false;
    for (const auto& r : p.reach) any |= ok(r[size_t(i)]);
    p.coverable += any;
    if (p.setup_of_point[size_t(i)] >= 0) {
      ++p.points_per_setup[size_t(p.setup_of_point[size_t(i)])];
      ++p.covered;
    } else {
      p.reason_unreachable[size_t(i)] = reasons(p, i);
    }
  }
  p.coverage = n_points > 0 ? double(p.covered) / n_points : 0.0;
  return p;
}

}  // namespace metrobot::plan
