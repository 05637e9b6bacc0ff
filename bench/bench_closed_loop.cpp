// Closed-loop throughput on one core: FK + Jacobian + ua-DARE + plant + cost per step.
#include <benchmark/benchmark.h>

#include "controllers/registry.hpp"
#include "config/config.hpp"
#include "experiment/experiment.hpp"
#include "experiment/runner.hpp"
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

// The constrained MPC (ua_mpc_box, BHU's belief) with the plant enforcing the Fetch's limits.
void BM_ClosedLoopBoxBhu(benchmark::State& state) {
  const Setup& s = setup();
  ControllerContext c = s.context;
  c.limits = s.robot.limits();
  ControllerSpec spec = spec_with_defaults(*find_controller_kind("ua_mpc_box"), "bhu");
  const auto box = make_controller(spec, c);
  LoopSettings loop = s.loop;
  loop.enforce_limits = true;
  for (auto _ : state) {
    benchmark::DoNotOptimize(simulate(s.robot, default_initial_state(), s.nominal, s.human, loop, *box));
  }
  state.counters["steps_per_second"] =
      benchmark::Counter(static_cast<double>(state.iterations() * s.loop.steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosedLoopBoxBhu)->Unit(benchmark::kMillisecond);

// One trial of one grid point as `uampc run` does it: the library's run_trial with the
// controllers of configs/table1.yaml (the default pair) on one human draw.
void BM_TrialBothControllers(benchmark::State& state) {
  static const Experiment e = load_experiment(UAMPC_SOURCE_DIR "/configs/table1.yaml",
                                              {{"sweep", "{}"}, {"output.per_step", "false"}});
  static const std::vector<PreparedPoint> points = prepare_points(e);
  const auto controllers = make_controllers(points[0]);
  int trial = 0;
  for (auto _ : state) {
    const HumanPath h = human_for_trial(e, points[0], trial++);
    benchmark::DoNotOptimize(run_trial(points[0], controllers, trial, h));
  }
}
BENCHMARK(BM_TrialBothControllers)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
