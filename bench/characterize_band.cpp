// Is the characterisation's uncertainty band honest on the shipped cabinet
// (issue 12)? Over S seeds, each its own scan error of the believed mesh
// (0.02 mm per axis on the decimated true cabinet, or a given scanned mesh),
// its own noise (1 % pressure, 0.2 mm position) and its own turn errors
// (0.05 degrees per turned set-up), the chain's acoustics stage
// (characterize_acoustics) reconstructs; the true errors against the
// simulated sources are counted below the stated median and 90 % quantile,
// far (0.8 m), near (2.5 cm) and on the surface velocity. An honest band has
// about S/2 below its median and 0.9 S below its p90 (for S = 20, 15 or
// fewer below p90 happens 4 % of the time). The box's version of this is the
// test CharacterizeAcoustics.BandHoldsAsOftenAsItSaysOverTwentySeeds; this
// is the shipped object, too slow for the test suite (about 40 s per seed
// and frequency on 2 cores).
//
// Measured on the main job's scanned cabinet at 2 kHz, 20 seeds, no hole
// (below the stated median / p90): with the damped modes' exponent
// integrated down to white (holography.hpp) far 10 / 18, near 2 / 10,
// velocity 1 / 20; the near errors' median 1.066 times the band's median and
// equal to its p90, the velocity's 1.04 times. With the head's exponent in
// the tail and the draws' stencil factor (before): far 10 / 18, near 1 / 3,
// velocity 9 / 19.
//
//   build/bench/characterize_band [--seeds 20] [--frequencies 2000] [--mesh SCANNED.ply] [--edge 0.012]
//                                 [--perturb 0.00002] [--lambda L] [--noise 1]
// (--noise 0 --lambda L: noise-free data at a fixed lambda, the regularisation's bias alone)
//                                 [--hole X,Y,Z,R]   (points within R of X,Y,Z unmeasured; default none)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "characterize_acoustics_object.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/pipelines/characterize.hpp"
#include "metrobot/pipelines/characterize_acoustics.hpp"
#include "metrobot/pipelines/turntable_decimate.hpp"
#include "turntable_measure.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;
using namespace metrobot::pipelines;

namespace {

std::vector<double> numbers(const char* text) {
  std::vector<double> v;
  for (const char* p = text; *p;) {
    char* end = nullptr;
    v.push_back(std::strtod(p, &end));
    p = *end == ',' ? end + 1 : end;
    if (end == p && *p) break;
  }
  return v;
}

struct Count {
  int below_median = 0, below_p90 = 0;
  void add(double error, double median, double p90) {
    below_median += error <= median;
    below_p90 += error <= p90;
  }
};

}  // namespace

int run(int argc, char** argv);

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "characterize_band: %s\n", e.what());
    return 2;
  }
}

int run(int argc, char** argv) {
  int seeds = 20;
  std::vector<double> freqs = {2000};
  std::string mesh_path;
  std::vector<double> hole;
  double edge = 0.012;    // the chain's decimation target (m): the believed mesh's resolution
  double perturb = 2e-5;  // m per axis and vertex: the believed mesh's scan error (0.1 mm folds the cabinet's
                          // thin parts into themselves)
  double lambda = 0;      // > 0: a fixed Tikhonov lambda (relative) instead of GCV
  double noise = 1;       // scales the simulated and stated noise (0: noise-free data, the bias alone)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : "";
    if (a == "--seeds")
      seeds = std::atoi(v), ++i;
    else if (a == "--frequencies")
      freqs = numbers(v), ++i;
    else if (a == "--mesh")
      mesh_path = v, ++i;
    else if (a == "--hole")
      hole = numbers(v), ++i;
    else if (a == "--edge")
      edge = std::atof(v), ++i;
    else if (a == "--perturb")
      perturb = std::atof(v), ++i;
    else if (a == "--lambda")
      lambda = std::atof(v), ++i;
    else if (a == "--noise")
      noise = std::atof(v), ++i;
    else {
      std::fprintf(stderr,
                   "usage: characterize_band [--seeds N] [--frequencies F,..] [--mesh PLY] [--edge M] [--perturb M] "
                   "[--hole X,Y,Z,R]\n");
      return 2;
    }
  }
  if (!hole.empty() && hole.size() != 4) {
    std::fprintf(stderr, "--hole X,Y,Z,R (m)\n");
    return 2;
  }
  // The shipped example's object and sources, where its configuration puts them (characterize_config.hpp).
  const Iso3 pose = make_transform(Vec3(0.55, 0.0, 0.30), Vec3(0.0, 0.0, 0.3));
  TriMesh truth_mesh = read_mesh(std::string(METROBOT_SOURCE_DIR) + "/data/objects/cabinet.ply");
  for (auto& x : truth_mesh.vertices_m) x = pose * x;
  std::vector<Source> sources = parse_source_spec(cabinet_example_sources(), "cabinet_example_sources");
  for (auto& s : sources) {
    s.position_m = pose * s.position_m;
    s.axis = pose.linear() * s.axis;
  }
  const AcousticTruth truth{sources};
  DecimateOptions d;
  d.target_edge_m = edge;
  const TriMesh decimated = decimate_closed_surface(truth_mesh, d).mesh;
  const TriMesh scanned = mesh_path.empty() ? TriMesh{} : read_mesh(mesh_path);
  CharacterizeAcousticsOptions o;
  o.frequencies_hz = freqs;
  o.compare = false;
  o.sigma_turn_rad = noise * 0.05 * M_PI / 180;
  o.sigma_measure *= noise;
  o.sigma_position_m *= noise;
  if (lambda > 0) o.regularisation = {RegularisationKind::Fixed, lambda};
  o.turn_axis_point_m = pose.translation();
  o.turn_axis = Vec3::UnitZ();
  std::printf("cabinet, %zu triangles believed (%s), %d seeds, sigma 1 %% / 0.2 mm / 0.05 deg, %s\n",
              (mesh_path.empty() ? decimated : scanned).triangles.size(),
              mesh_path.empty() ? "decimated truth, perturbed per seed" : mesh_path.c_str(), seeds,
              hole.empty() ? "no hole" : "with a hole");
  std::vector<Count> far(freqs.size()), near(freqs.size()), velocity(freqs.size());
  for (int seed = 0; seed < seeds; ++seed) {
    o.seed = 100 + seed;
    const TriMesh believed = mesh_path.empty() ? testutil::perturbed(decimated, perturb, 700 + seed) : scanned;
    int unmeasured = 0;
    const Vec3 hc = hole.empty() ? Vec3(1e9, 1e9, 1e9) : Vec3(hole[0], hole[1], hole[2]);
    const auto r = characterize_acoustics(
        believed, o, testutil::turntable_like_measure(sources, o, hc, hole.empty() ? 0.0 : hole[3], unmeasured),
        &truth);
    for (size_t k = 0; k < r.frequencies.size(); ++k) {
      const auto& f = r.frequencies[k];
      const auto& e = f.holography_error;
      far[k].add(e.far, f.far_band.pressure_rel_median, f.far_band.pressure_rel_p90);
      near[k].add(e.near, f.near_band.pressure_rel_median, f.near_band.pressure_rel_p90);
      velocity[k].add(e.velocity, f.far_band.velocity_rel_median, f.far_band.velocity_rel_p90);
      std::printf(
          "seed %2d %4.0f Hz (%d unmeasured): far %.2e (band %.2e / %.2e)  near %.2e (%.2e / %.2e)  velocity %.3f "
          "(%.3f / %.3f)  alpha %.1f  stencil %.3f\n",
          seed, f.frequency_hz, unmeasured, e.far, f.far_band.pressure_rel_median, f.far_band.pressure_rel_p90, e.near,
          f.near_band.pressure_rel_median, f.near_band.pressure_rel_p90, e.velocity, f.far_band.velocity_rel_median,
          f.far_band.velocity_rel_p90, f.far_band.prior_alpha, f.far_band.velocity_stencil_rel);
      std::fflush(stdout);
    }
  }
  std::printf("\nbelow the stated median / p90 over %d seeds (honest: about %.0f / %.0f)\n", seeds, 0.5 * seeds,
              0.9 * seeds);
  for (size_t k = 0; k < freqs.size(); ++k)
    std::printf("%5.0f Hz: far %2d / %2d   near %2d / %2d   velocity %2d / %2d\n", freqs[k], far[k].below_median,
                far[k].below_p90, near[k].below_median, near[k].below_p90, velocity[k].below_median,
                velocity[k].below_p90);
  return 0;
}
