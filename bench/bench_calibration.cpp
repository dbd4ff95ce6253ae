// Google Benchmark timings of the calibration kernels on the Panda case of
// the seed (98 configurations, 7 markers, 0.2 mm tracker noise).
//   build/bench/bench_calibration
// The side-by-side comparison with a scipy peer is bench/identify_vs_scipy.py.
#include <benchmark/benchmark.h>

#include "metrobot/calibration/identification.hpp"
#include "metrobot/calibration/sampling.hpp"
#include "metrobot/calibration/selection.hpp"
#include "metrobot/calibration/simulation.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "metrobot/robot/kinematics.hpp"

using namespace metrobot;
using namespace metrobot::calib;

namespace {
struct PandaCase {
  RobotModel robot = RobotModel::from_urdf_file(std::string(METROBOT_DATA_DIR) + "/robots/panda.urdf");
  KinematicChain chain = robot.chain("panda_link8");
  std::vector<Vec3> markers = read_point_list_yaml(std::string(METROBOT_DATA_DIR) + "/tools/markers7.yaml", "markers");
  CalibrationModel model = CalibrationModel::build(chain, markers, MeasurementKind::Points);
  std::vector<Eigen::VectorXd> pool;
  std::vector<Observation> data;
  PandaCase() {
    Rng rng(7);
    pool = sample_configurations(robot, chain, markers, 600, SamplingOptions{}, rng).configurations;
    auto sel = select_configurations(model, pool, 98);
    std::vector<Eigen::VectorXd> qs;
    for (int i : sel.selected) qs.push_back(pool[i]);
    TrueRobot truth = make_true_robot(chain, markers, SimulationOptions{}, rng);
    data = simulate_measurements(truth, qs, SimulationOptions{}, rng);
  }
};
PandaCase& panda() {
  static PandaCase c;
  return c;
}
}  // namespace

static void BM_IdentifyPanda98(benchmark::State& st) {
  auto& c = panda();
  for (auto _ : st) benchmark::DoNotOptimize(identify(c.model, c.data));
}
BENCHMARK(BM_IdentifyPanda98)->Unit(benchmark::kMillisecond);

static void BM_IdentifyPanda98Cauchy(benchmark::State& st) {
  auto& c = panda();
  IdentifyOptions o;
  o.robust_loss = metrobot::RobustLoss::Cauchy;
  for (auto _ : st) benchmark::DoNotOptimize(identify(c.model, c.data, o));
}
BENCHMARK(BM_IdentifyPanda98Cauchy)->Unit(benchmark::kMillisecond);

static void BM_Select98Of600(benchmark::State& st) {
  auto& c = panda();
  for (auto _ : st) benchmark::DoNotOptimize(select_configurations(c.model, c.pool, 98));
}
BENCHMARK(BM_Select98Of600)->Unit(benchmark::kMillisecond);

static void BM_ModelJacobian(benchmark::State& st) {
  auto& c = panda();
  auto free = c.model.free_indices();
  Eigen::VectorXd v = c.model.nominal_values();
  Eigen::MatrixXd J;
  size_t i = 0;
  for (auto _ : st) {
    c.model.jacobian(Iso3::Identity(), v, c.pool[i++ % c.pool.size()], free, J);
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_ModelJacobian);

static void BM_ForwardKinematics(benchmark::State& st) {
  auto& c = panda();
  size_t i = 0;
  for (auto _ : st) benchmark::DoNotOptimize(forward_kinematics(c.chain, c.pool[i++ % c.pool.size()]));
}
BENCHMARK(BM_ForwardKinematics);

BENCHMARK_MAIN();
