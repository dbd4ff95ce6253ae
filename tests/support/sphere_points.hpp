#pragma once
// Nearly uniform points on a sphere (Fibonacci lattice), for the tests of
// every module (header-only, Eigen only).
#include <cmath>
#include <vector>

#include "metrobot/core/geometry.hpp"

namespace testutil {

/// n points on the sphere of radius r about c: z = 1 - (2 i + 1) / n, azimuth
/// i times the golden angle.
inline std::vector<metrobot::Vec3> fibonacci_sphere(int n, double r, const metrobot::Vec3& c = metrobot::Vec3::Zero()) {
  std::vector<metrobot::Vec3> p;
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - (2 * i + 1.0) / n, rho = std::sqrt(1 - z * z);
    p.push_back(c + r * metrobot::Vec3(rho * std::cos(golden * i), rho * std::sin(golden * i), z));
  }
  return p;
}

}  // namespace testutil
