// FK + Jacobian per call: uampc's analytic model against orocos-kdl's recursive FK and
// Jacobian solvers on a chain built from the same URDF, in the same run.
//
//   bench_kinematics --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <vector>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include "kdl_chain.hpp"
#include "world/random.hpp"
#include "robot/robot.hpp"
#include "fetch_sizes.hpp"
#include "robot/trig.hpp"

namespace {

using namespace uampc;

const char* const kUrdf = UAMPC_SOURCE_DIR "/data/fetch.urdf";
constexpr int kConfigs = 256;  // cycled through, so no call sees the previous one's input

std::vector<RobotState> random_states(const Robot& robot) {
  Engine e(20240521);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * e.uniform(); };
  std::vector<RobotState> xs(kConfigs);
  for (auto& x : xs) {
    x.theta[0] = uniform(-std::numbers::pi, std::numbers::pi);
    for (int i = 0; i < kArm; ++i) {
      const JointInfo& j = robot.joints()[i];
      x.theta[i + 1] = j.continuous ? uniform(-std::numbers::pi, std::numbers::pi) : uniform(j.lower, j.upper);
    }
    x.base << uniform(-5, 5), uniform(-5, 5);
  }
  return xs;
}

RobotSpec spec() {
  RobotSpec s;
  s.urdf = kUrdf;
  return s;
}

void BM_uampc_pose_and_jacobian(benchmark::State& state) {
  const Robot robot = Robot::load(spec());
  const auto xs = random_states(robot);
  Vec6 s;
  Mat6U jac;
  std::size_t i = 0;
  for (auto _ : state) {
    robot.pose_and_jacobian(xs[i++ % kConfigs], s, jac);
    benchmark::DoNotOptimize(s.data());
    benchmark::DoNotOptimize(jac.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_uampc_pose_and_jacobian);

void BM_uampc_pose(benchmark::State& state) {
  const Robot robot = Robot::load(spec());
  const auto xs = random_states(robot);
  std::size_t i = 0;
  for (auto _ : state) {
    Vec6 s = robot.pose(xs[i++ % kConfigs]);
    benchmark::DoNotOptimize(s.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_uampc_pose);

// KDL's FK and Jacobian of the arm chain in base_link (torso included as a joint at
// its locked value), without the world, base and RPY mapping uampc does on top.
void BM_kdl_fk_and_jacobian(benchmark::State& state) {
  const Robot robot = Robot::load(spec());
  const auto xs = random_states(robot);
  const auto c = testing::make_kdl_chain(kUrdf, "base_link", "gripper_link");
  KDL::ChainFkSolverPos_recursive fk(c.chain);
  KDL::ChainJntToJacSolver jac_solver(c.chain);
  const unsigned n = c.chain.getNrOfJoints();
  std::vector<KDL::JntArray> qs(kConfigs, KDL::JntArray(n));
  for (int k = 0; k < kConfigs; ++k) {
    for (unsigned j = 0; j < n; ++j) {
      const int idx = robot.joint_index(c.joint_names[j]);
      qs[k](j) = idx >= 0 ? xs[k].theta[idx + 1] : 0.0;
    }
  }
  KDL::Frame tip;
  KDL::Jacobian jac(n);
  std::size_t i = 0;
  for (auto _ : state) {
    const KDL::JntArray& q = qs[i++ % kConfigs];
    fk.JntToCart(q, tip);
    jac_solver.JntToJac(q, jac);
    benchmark::DoNotOptimize(&tip);
    benchmark::DoNotOptimize(jac.data.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_kdl_fk_and_jacobian);

// The trigonometry of one FK call on its own: 8 sin/cos pairs and 3 atan2, from libm
// and from src/trig.hpp.
void BM_libm_trig(benchmark::State& state) {
  const Robot robot = Robot::load(spec());
  const auto xs = random_states(robot);
  std::size_t i = 0;
  double s[kTheta], c[kTheta], a[3];
  for (auto _ : state) {
    const RobotState& x = xs[i++ % kConfigs];
    for (int k = 0; k < kTheta; ++k) {
      s[k] = std::sin(x.theta[k]);
      c[k] = std::cos(x.theta[k]);
    }
    for (int k = 0; k < 3; ++k) a[k] = std::atan2(s[k], c[k + 1]);
    benchmark::DoNotOptimize(a);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_libm_trig);

void BM_uampc_trig(benchmark::State& state) {
  const Robot robot = Robot::load(spec());
  const auto xs = random_states(robot);
  std::size_t i = 0;
  double s[kTheta], c[kTheta], a[4];
  for (auto _ : state) {
    const RobotState& x = xs[i++ % kConfigs];
    sincos_batch<kTheta>(x.theta.data(), s, c);
    const double y[4] = {s[0], s[1], s[2], 0.0}, w[4] = {c[1], c[2], c[3], 1.0};
    atan2_batch<4>(y, w, a);
    benchmark::DoNotOptimize(a);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_uampc_trig);

}  // namespace

BENCHMARK_MAIN();
