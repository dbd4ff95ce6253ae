// Baseline timings of the planning pipeline on the seed's spherical campaign:
// Panda, 0.5 m sphere at 5 cm resolution around the studied object of
// data/cells/table-wall.yaml (table + wall). Prints the median IK time per
// pose (reachability check: IK with free rotation, collisions, singularity)
// and the median planning time per reachable waypoint.
//   build/bench/bench_planning [repeats]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "metrobot/planning/trajectory_plan.hpp"
#include "metrobot/robot/ik.hpp"
#include "metrobot/robot/kinematics.hpp"

using namespace metrobot;
using namespace metrobot::plan;

static double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 1;
  const std::string src = METROBOT_SOURCE_DIR;
  auto robot = RobotModel::from_urdf_file(src + "/data/robots/panda.urdf");
  auto chain = robot.chain("panda_link8");
  auto env = Environment::from_yaml_file(src + "/data/cells/table-wall.yaml");
  auto poses = generate_trajectory(TrajectorySpec::from_yaml_file(src + "/data/trajectories/sphere.yaml"), env);
  CollisionWorld world(robot, chain, env);
  Eigen::VectorXd home(7);
  home << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;
  std::vector<double> ik, plan, total;
  int reachable = 0;
  for (int r = 0; r < repeats; ++r) {
    TrajectoryPlanOptions o;
    o.seed = 1 + r;
    const auto t0 = std::chrono::steady_clock::now();
    auto tp = plan_trajectory(chain, world, poses, home, o);
    total.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ik.insert(ik.end(), tp.ik_time_s.begin(), tp.ik_time_s.end());
    plan.insert(plan.end(), tp.planning_time_s.begin(), tp.planning_time_s.end());
    reachable = tp.reachable;
  }
  // Plain IK (one pose, no collision checks) on reachable random poses, for reference.
  Rng rng(5);
  std::vector<double> raw;
  std::uniform_real_distribution<double> U(0, 1);
  for (int i = 0; i < 300; ++i) {
    Eigen::VectorXd q(7);
    for (int j = 0; j < 7; ++j) q[j] = chain.lower()[j] + U(rng) * (chain.upper()[j] - chain.lower()[j]);
    const Iso3 T = forward_kinematics(chain, q);
    const auto t0 = std::chrono::steady_clock::now();
    solve_ik(chain, T, home, rng);
    raw.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::printf("Panda, %zu-point sphere (0.5 m, 5 cm) in the table-and-wall cell, %d run(s)\n", poses.size(), repeats);
  std::printf("  reachable waypoints                        %d\n", reachable);
  std::printf("  median IK + checks per pose                %.3f ms\n", 1e3 * median(ik));
  std::printf("  median planning time per waypoint          %.3f ms\n", 1e3 * median(plan));
  std::printf("  whole campaign plan                        %.2f s\n", median(total));
  std::printf("  median plain IK solve (random pose, DLS)   %.3f ms\n", 1e3 * median(raw));
  return 0;
}
