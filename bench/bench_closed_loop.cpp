// Closed-loop throughput on one core: FK + Jacobian + ua-DARE + plant + cost per step.
#include <benchmark/benchmark.h>

#include "controllers/registry.hpp"
#include "experiment/experiment.hpp"
#include "world/human.hpp"
#include "world/random.hpp"
#include "experiment/simulate.hpp"

using namespace uampc;

namespace {

struct Setup {
  Robot robot;
  Trajectory nominal;
  HumanPath human;
  LoopSettings loop;
  HumanBelief belief;
  ControllerContext context;
};

const Setup& setup() {
  static const Setup s = [] {
    RobotSpec spec;
    spec.urdf = UAMPC_SOURCE_DIR "/data/fetch.urdf";
    Setup out{Robot::load(spec), read_trajectory(UAMPC_SOURCE_DIR "/data/trajectories/A.csv", "A"), {}, {}, {}, {}};
    out.loop.steps = out.nominal.steps();
    out.loop.score.Q = 10000.0 * Mat6::Identity();
    out.belief.mu = Vec3(0.0052, 0.0047, 0.0021);
    out.belief.sigma = Vec3(0.014 * 0.014, 0.025 * 0.025, 0.010 * 0.010).asDiagonal();
    out.context.weights = out.loop.score;
    out.context.model = out.belief;
    out.human = sample_human(HumanProcess::random_walk, out.belief.mu, out.belief.sigma, out.loop.steps, 1);
    return out;
  }();
  return s;
}

void BM_ClosedLoopBhu(benchmark::State& state) {
  const Setup& s = setup();
  const auto controllers = default_controllers();
  const auto bhu = make_controller(controllers[0], s.context);
  for (auto _ : state) {
    benchmark::DoNotOptimize(simulate(s.robot, default_initial_state(), s.nominal, s.human, s.loop, *bhu));
  }
  state.SetItemsProcessed(state.iterations() * s.loop.steps);
  state.counters["steps_per_second"] =
      benchmark::Counter(static_cast<double>(state.iterations() * s.loop.steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosedLoopBhu)->Unit(benchmark::kMillisecond);

// One trial of one grid point: both controllers on one human draw, as `uampc run` does.
void BM_TrialBothControllers(benchmark::State& state) {
  const Setup& s = setup();
  std::uint64_t trial = 0;
  for (auto _ : state) {
    const HumanPath h = sample_human(HumanProcess::random_walk, s.belief.mu, s.belief.sigma, s.loop.steps,
                                     derive_seed(1, trial++));
    const auto controllers = default_controllers();
    const auto bhu = make_controller(controllers[0], s.context);
    const auto nbhu = make_controller(controllers[1], s.context);
    benchmark::DoNotOptimize(simulate(s.robot, default_initial_state(), s.nominal, h, s.loop, *bhu));
    benchmark::DoNotOptimize(simulate(s.robot, default_initial_state(), s.nominal, h, s.loop, *nbhu));
  }
}
BENCHMARK(BM_TrialBothControllers)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
