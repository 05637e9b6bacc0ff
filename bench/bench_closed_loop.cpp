// Closed-loop throughput on one core: FK + Jacobian + ua-DARE + plant + cost per step.
#include <benchmark/benchmark.h>

#include "controllers/pose.hpp"
#include "controllers/preview.hpp"
#include "controllers/registry.hpp"
#include "config/config.hpp"
#include "experiment/experiment.hpp"
#include "experiment/runner.hpp"
#include "world/human.hpp"
#include "world/random.hpp"
#include "experiment/simulate.hpp"
#include "plants/plant.hpp"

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

// The kinematic plant on the setup's robot, its limits enforced or ignored.
std::unique_ptr<Plant> kinematic_plant(const Robot& robot, bool enforce_limits) {
  RobotSpec settings = robot.spec();
  settings.plant = "kinematic";
  settings.enforce_limits = enforce_limits;
  return make_plant(robot, settings);
}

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
  const auto plant = kinematic_plant(s.robot, false);
  for (auto _ : state) {
    benchmark::DoNotOptimize(simulate(s.robot, *plant, default_initial_state(), s.nominal, s.human, s.loop, *bhu));
  }
  state.SetItemsProcessed(state.iterations() * s.loop.steps);
  state.counters["steps_per_second"] =
      benchmark::Counter(static_cast<double>(state.iterations() * s.loop.steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosedLoopBhu)->Unit(benchmark::kMillisecond);

// The same run on the MuJoCo plant at its defaults (timestep 2 ms: 50 physics steps per
// control step, gravity on): control steps and physics steps per second on one core.
void BM_ClosedLoopBhuMujoco(benchmark::State& state) {
  const Setup& s = setup();
  const auto controllers = default_controllers();
  const auto bhu = make_controller(controllers[0], s.context);
  RobotSpec settings = s.robot.spec();
  settings.plant = "mujoco";
  settings.mujoco.model = UAMPC_SOURCE_DIR "/data/fetch_mujoco.xml";
  const auto plant = make_plant(s.robot, settings);
  for (auto _ : state) {
    benchmark::DoNotOptimize(simulate(s.robot, *plant, default_initial_state(), s.nominal, s.human, s.loop, *bhu));
  }
  const double steps = static_cast<double>(state.iterations() * s.loop.steps);
  state.SetItemsProcessed(state.iterations() * s.loop.steps);
  state.counters["steps_per_second"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
  state.counters["physics_steps_per_second"] =
      benchmark::Counter(steps * s.loop.tau / settings.mujoco.timestep, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosedLoopBhuMujoco)->Unit(benchmark::kMillisecond);

// The constrained MPC (ua_mpc_box, BHU's belief) with the plant enforcing the Fetch's limits,
// with the pose score `score` (none: the plain kind).
void closed_loop_box(benchmark::State& state, const std::string& score) {
  const Setup& s = setup();
  ControllerContext c = s.context;
  c.limits = s.robot.limits();
  ControllerSpec spec = spec_with_defaults(*find_controller_kind("ua_mpc_box"), "bhu");
  for (auto& [k, v] : spec.params)
    if (k == "pose.score") v = score;
  const auto box = make_controller(spec, c);
  const auto plant = kinematic_plant(s.robot, true);
  for (auto _ : state) {
    benchmark::DoNotOptimize(simulate(s.robot, *plant, default_initial_state(), s.nominal, s.human, s.loop, *box));
  }
  state.counters["steps_per_second"] =
      benchmark::Counter(static_cast<double>(state.iterations() * s.loop.steps), benchmark::Counter::kIsRate);
}
void BM_ClosedLoopBoxBhu(benchmark::State& state) { closed_loop_box(state, "none"); }
BENCHMARK(BM_ClosedLoopBoxBhu)->Unit(benchmark::kMillisecond);

// The same constrained MPC choosing its arm pose by predicted cost (K = 16 every 5 steps),
// as configs/pose.yaml runs it: the score is the ua-DARE's J*, so candidate 0 costs a solve
// of its own, and the null-space drive goes through the QP's input clip.
void BM_ClosedLoopBoxBhuPose(benchmark::State& state) { closed_loop_box(state, "predicted_cost"); }
BENCHMARK(BM_ClosedLoopBoxBhuPose)->Unit(benchmark::kMillisecond);

// BHU choosing its arm pose by predicted cost: K candidates every N steps (default K = 16,
// N = 5), each generated on the self-motion manifold and scored by a ua-DARE solve, and
// the null-space drive every step. Arg: 0 predicted_cost, 1 manipulability.
void BM_ClosedLoopBhuPose(benchmark::State& state) {
  const Setup& s = setup();
  ControllerSpec spec = default_controllers()[0];
  for (auto& [k, v] : spec.params)
    if (k == "pose.score") v = std::string(state.range(0) == 0 ? "predicted_cost" : "manipulability");
  const auto bhu = make_controller(spec, s.context);
  const auto plant = kinematic_plant(s.robot, false);
  for (auto _ : state) {
    benchmark::DoNotOptimize(simulate(s.robot, *plant, default_initial_state(), s.nominal, s.human, s.loop, *bhu));
  }
  state.counters["steps_per_second"] =
      benchmark::Counter(static_cast<double>(state.iterations() * s.loop.steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosedLoopBhuPose)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// One decision alone, K = 16, H = 5: candidate generation (null space, Gauss-Newton on the
// FK) and K ua-DARE solves; compare with 16 x BM_UaDare/5 of bench_ua_dare and with
// BM_PoseCandidatesOnly below.
void BM_PoseDecision(benchmark::State& state) {
  const Setup& s = setup();
  PoseSettings settings;
  settings.score = PoseScore::predicted_cost;
  settings.candidates = static_cast<int>(state.range(0));
  PoseSelector selector(settings, s.context.weights, 0.1);
  const RobotState x = default_initial_state();
  Vec6 pose;
  Mat6U J;
  s.robot.pose_and_jacobian(x, pose, J);
  const Vec6 e = pose_difference(pose, s.nominal.at(0));
  const Vec3 h = Vec3::Zero();
  const std::vector<Vec3> history = {h};
  const Observation o{0, 0.1, x, pose, J, h, std::span<const Vec3>(history), s.nominal, e, &s.robot};
  Horizon hz;
  hz.H = 5;
  hz.human = s.belief;
  fill_horizon(o, Preview::nominal, hz);
  for (auto _ : state) benchmark::DoNotOptimize(selector.step(o, hz, 1.0));
  state.counters["candidates"] = static_cast<double>(selector.candidates().size() - 1);
}
BENCHMARK(BM_PoseDecision)->Arg(16)->Unit(benchmark::kMicrosecond);

void BM_PoseCandidatesOnly(benchmark::State& state) {
  const Setup& s = setup();
  const RobotState x = default_initial_state();
  Vec6 pose;
  Mat6U J;
  s.robot.pose_and_jacobian(x, pose, J);
  std::array<PoseCandidate, kMaxPoseCandidates + 1> out;
  const int K = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(pose_candidates(s.robot, x, pose, J, K, 0.2, out));
}
BENCHMARK(BM_PoseCandidatesOnly)->Arg(16)->Unit(benchmark::kMicrosecond);

// One trial of one grid point as `uampc run` does it: the library's run_trial with the
// controllers of configs/table1.yaml (the default pair) on one human draw.
void BM_TrialBothControllers(benchmark::State& state) {
  static const Experiment e = load_experiment(UAMPC_SOURCE_DIR "/configs/table1.yaml",
                                              {{"sweep", "{}"}, {"output.per_step", "false"}});
  static const std::vector<PreparedPoint> points = prepare_points(e);
  const auto controllers = make_controllers(points[0]);
  const auto plant = make_plant(points[0]);
  int trial = 0;
  for (auto _ : state) {
    const HumanPath h = human_for_trial(e, points[0], trial++);
    benchmark::DoNotOptimize(run_trial(points[0], controllers, *plant, trial, h));
  }
}
BENCHMARK(BM_TrialBothControllers)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
