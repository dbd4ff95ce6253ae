// Point-to-plane ICP timing of metrobot::scan on two PLY clouds (for
// bench/scan_vs_open3d.py). Usage:
//   bench_scan_icp SOURCE.ply TARGET.ply MAX_CORR_M ITERATIONS REPEATS
// TARGET needs normals. Prints one JSON line per configuration:
//   plain (one stage, least squares: the same steps as Open3D's Python
//   registration_icp) and default (metrobot's coarse stage + Tukey kernel).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "metrobot/scan/objects.hpp"
#include "metrobot/scan/registration.hpp"

using namespace metrobot;
using namespace metrobot::scan;

int main(int argc, char** argv) {
  if (argc < 6) {
    std::fprintf(stderr, "usage: %s SOURCE.ply TARGET.ply MAX_CORR_M ITERATIONS REPEATS\n", argv[0]);
    return 2;
  }
  const PlyData s = read_ply(argv[1]), t = read_ply(argv[2]);
  Cloud src, tgt;
  src.points_m = s.mesh.vertices_m;
  tgt.points_m = t.mesh.vertices_m;
  tgt.normals = t.normals;
  const double d = std::atof(argv[3]);
  const int iters = std::atoi(argv[4]), reps = std::atoi(argv[5]);
  for (const char* mode : {"plain", "default"}) {
    IcpOptions o;
    o.max_correspondence_m = d;
    o.max_iterations = iters;
    o.relative_fitness = 1e-6;
    o.relative_rmse_m = 1e-6;  // Open3D Python's default criteria
    if (std::string(mode) == "plain") {
      o.coarse_factor = 1.0;
      o.tukey_k_m = 0.0;
      o.information = false;  // registration_icp does not compute it either
    }
    double best = 1e30;
    IcpResult r;
    for (int k = 0; k < reps; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      r = icp_point_to_plane(src, tgt, Iso3::Identity(), o);
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    const Eigen::Matrix4d M = r.T_target_source.matrix();
    std::printf(
        "{\"mode\":\"%s\",\"points\":%zu,\"time_s\":%.6f,\"fitness\":%.6f,\"rmse_m\":%.9f,"
        "\"t\":[%.9f,%.9f,%.9f]}\n",
        mode, src.points_m.size(), best, r.fitness, r.inlier_rmse_m, M(0, 3), M(1, 3), M(2, 3));
  }
  return 0;
}
