// Hand-eye pose designs side by side: for each design (stations on a
// half-sphere around the target, optionally repeated with rolls about the
// optical axis and tilted off the target), T seeded trials with the reference
// noise (camera 2 mrad / 1 mm, robot 0.5 mrad / 0.1 mm per axis), solved by
// the refined solver; prints the median, 99th percentile and maximum of the
// true translation and rotation errors. This is what chose the scan's
// calibration design (docs/ARCHITECTURE.md, hand-eye).
//
//   build/bench/handeye_design [trials=200]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "metrobot/handeye/handeye.hpp"
#include "metrobot/handeye/simulation.hpp"

using namespace metrobot;
using namespace metrobot::handeye;

namespace {
double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * double(v.size())))];
}
}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::printf(
        "usage: handeye_design [TRIALS]   (default 200)\n"
        "Compares hand-eye pose designs over TRIALS seeded trials (camera 2 mrad / 1 mm, robot 0.5 mrad /\n"
        "0.1 mm per axis): median, 99th percentile and maximum of the true errors per design.\n");
    return 0;
  }
  const int trials = argc > 1 ? std::atoi(argv[1]) : 200;
  if (trials < 1) {
    std::fprintf(stderr, "handeye_design: TRIALS must be a positive integer (got '%s'); see --help\n", argv[1]);
    return 2;
  }
  struct Design {
    std::string name;
    std::vector<double> lat;
    int az;
    std::vector<double> rolls;
    double tilt;
    bool cycle = false;
  };
  const double p3 = M_PI / 3, p4 = M_PI / 4, p6 = M_PI / 6;
  const std::vector<Design> designs = {
      {"issue: 3 lat x 8 az, look-at (24)", {p3, p4, p6}, 8, {0}, 0},
      {"3 lat x 16 az, look-at (48)", {p3, p4, p6}, 16, {0}, 0},
      {"3 lat x 8 az x rolls +-0.5 (48)", {p3, p4, p6}, 8, {-0.5, 0.5}, 0},
      {"3 lat x 8 az, tilt 0.25 (24)", {p3, p4, p6}, 8, {0}, 0.25},
      {"3 lat x 8 az x rolls +-0.5, tilt 0.25 (48)", {p3, p4, p6}, 8, {-0.5, 0.5}, 0.25},
      {"24 stations, rolls cycling -0.5,+0.5", {p3, p4, p6}, 8, {-0.5, 0.5}, 0, true},
      {"24 stations, rolls cycling -1,0,+1", {p3, p4, p6}, 8, {-1.0, 0.0, 1.0}, 0, true},
      {"24 stations, rolls cycling -1,0,+1, tilt 0.15", {p3, p4, p6}, 8, {-1.0, 0.0, 1.0}, 0.15, true},
      {"24 stations, rolls cycling -1.5,-0.5,0.5,1.5", {p3, p4, p6}, 8, {-1.5, -0.5, 0.5, 1.5}, 0, true},
      {"24 stations, rolls cycling +-1.5..., tilt 0.15", {p3, p4, p6}, 8, {-1.5, -0.5, 0.5, 1.5}, 0.15, true},
      {"24 stations, rolls cycling 0,2.1,-2.1", {p3, p4, p6}, 8, {0.0, 2.1, -2.1}, 0, true},
      {"5 lat 15-75 deg x 8 az, look-at (40)", {M_PI / 12, p6, p4, p3, 5 * M_PI / 12}, 8, {0}, 0},
      {"5 lat x 8 az, rolls cycling 0,2.1,-2.1 (40)",
       {M_PI / 12, p6, p4, p3, 5 * M_PI / 12},
       8,
       {0.0, 2.1, -2.1},
       0,
       true},
      {"5 lat x 8 az, rolls cycling 0,+-2.1, tilt 0.25 (40)",
       {M_PI / 12, p6, p4, p3, 5 * M_PI / 12},
       8,
       {0.0, 2.1, -2.1},
       0.25,
       true},
      {"3 lat x 8 az x rolls 0,+-2.1 (72)", {p3, p4, p6}, 8, {0.0, 2.1, -2.1}, 0},
      {"5 lat x 8 az x rolls +-0.5, tilt 0.25 (80)", {M_PI / 12, p6, p4, p3, 5 * M_PI / 12}, 8, {-0.5, 0.5}, 0.25},
  };
  std::printf("%d trials per design, refined solver; errors of T_flange_camera vs truth\n", trials);
  std::printf("%-46s %6s | %8s %8s %8s | %8s %8s %8s\n", "design", "poses", "t med", "t p99", "t max", "r med", "r p99",
              "r max");
  std::printf("%-46s %6s | %8s %8s %8s | %8s %8s %8s\n", "", "", "mm", "mm", "mm", "mrad", "mrad", "mrad");
  for (const Design& d : designs) {
    SimulationOptions so;
    so.latitudes_rad = d.lat;
    so.azimuths = d.az;
    so.rolls_rad = d.rolls;
    so.tilt_rad = d.tilt;
    so.cycle_rolls = d.cycle;
    SolveOptions o;
    o.noise = so.noise;
    std::vector<double> et, er;
    size_t poses = 0;
    for (int k = 0; k < trials; ++k) {
      Rng rng(1 + k);
      const SimulatedData s = simulate_half_sphere(so, rng);
      poses = s.measured.T_base_flange.size();
      const PoseError e = pose_error(solve_hand_eye(s.measured, o).X, s.X);
      et.push_back(1e3 * e.translation_m);
      er.push_back(1e3 * e.rotation_rad);
    }
    std::printf("%-46s %6zu | %8.3f %8.3f %8.3f | %8.3f %8.3f %8.3f\n", d.name.c_str(), poses, quantile(et, 0.5),
                quantile(et, 0.99), quantile(et, 1.0), quantile(er, 0.5), quantile(er, 0.99), quantile(er, 1.0));
  }
  return 0;
}
