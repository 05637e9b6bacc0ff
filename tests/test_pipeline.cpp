// The pipeline above the kernels, stage by stage: the closed loop and what a controller
// observes, the controllers of the registry, the runner, the reduction into tables, the
// report's columns, the publish stage and shard results.
#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <fstream>

#include <Eigen/Cholesky>
#include <yaml-cpp/yaml.h>

#include "config/config.hpp"
#include "controllers/horizon_parts.hpp"
#include "controllers/online_belief.hpp"
#include "controllers/registry.hpp"
#include "error.hpp"
#include "fetch_sizes.hpp"
#include "experiment/fingerprint.hpp"
#include "experiment/runner.hpp"
#include "output/compare.hpp"
#include "output/output.hpp"
#include "output/publish.hpp"
#include "output/report.hpp"
#include "output/shard.hpp"
#include "sha256.hpp"
#include "specs.hpp"
#include "test_files.hpp"
#include "world/random.hpp"

using namespace uampc;
using Catch::Contains;
using Catch::EndsWith;
using uampc::testing::fresh_dir;
using uampc::testing::read_text;
using uampc::testing::write_text;

namespace {

const std::string kSrc = UAMPC_SOURCE_DIR;

// A small experiment: trajectory A cut to `steps` steps, the paper's human.
std::filesystem::path small_config(const std::filesystem::path& dir, int steps, const std::string& extra = "") {
  std::ifstream in(kSrc + "/data/trajectories/A.csv");
  std::ofstream out(dir / "A.csv");
  std::string line;
  for (int i = 0; i < steps + 2 && std::getline(in, line); ++i) out << line << "\n";
  out.close();
  const auto cfg = dir / "small.yaml";
  write_text(cfg, fmt::format(R"(robot: {{urdf: {}/data/fetch.urdf}}
simulation: {{steps: {}, tau: 0.1}}
controller: {{horizon: 5, Q: 10000, R: 1}}
human:
  mu: [0.0052, 0.0047, 0.0021]
  stddev: [0.014, 0.025, 0.010]
trajectories: {{A: A.csv}}
seed: 11
{}
)",
                              kSrc, steps, extra));
  return cfg;
}

// A controller that records what it observes and applies a fixed small input.
class Recorder final : public Controller {
 public:
  const std::string& name() const override { return name_; }
  void reset() override { ++resets; }
  void plan(const Observation& o, Plan& out, std::span<double>) override {
    ts.push_back(o.t);
    history_sizes.push_back(o.history.size());
    hs.push_back(o.h);
    poses.push_back(o.pose);
    errors.push_back(o.error);
    jacobians.push_back(o.jacobian);
    states.push_back(o.state);
    nominal_next.push_back(o.nominal.at(o.t + 1));
    out.u[0] = Vec9::Constant(0.01);
  }
  int resets = 0;
  std::vector<int> ts;
  std::vector<std::size_t> history_sizes;
  std::vector<Vec3> hs;
  std::vector<Vec6> poses, errors, nominal_next;
  std::vector<Mat69> jacobians;
  std::vector<RobotState> states;

 private:
  std::string name_ = "recorder";
};

// A controller that never moves the robot.
class Idle final : public Controller {
 public:
  const std::string& name() const override { return name_; }
  void plan(const Observation&, Plan& out, std::span<double>) override { out.u[0].setZero(); }

 private:
  std::string name_ = "idle";
};

struct World {
  Robot robot;
  Trajectory nominal;
  HumanPath human;
  LoopSettings loop;
};

World world(int steps) {
  RobotSpec spec;
  spec.urdf = kSrc + "/data/fetch.urdf";
  World w{Robot::load(spec), read_trajectory(kSrc + "/data/trajectories/A.csv", "A"), {}, {}};
  w.loop.steps = steps;
  w.loop.score.Q = 10000.0 * Mat6::Identity();
  w.human = sample_human(HumanProcess::random_walk, Vec3(0.0052, 0.0047, 0.0021),
                         Vec3(0.014 * 0.014, 0.025 * 0.025, 0.01 * 0.01).asDiagonal(), steps, 5);
  return w;
}

// The kinematic plant on `robot`, its limits enforced or (as the paper's robot) ignored.
std::unique_ptr<Plant> kinematic(const Robot& robot, bool enforce_limits = false) {
  RobotSpec settings = robot.spec();
  settings.enforce_limits = enforce_limits;
  return make_plant(robot, settings);
}

Vec6 held(const World& w, int t) {
  Vec6 r = w.nominal.at(t);
  r.head<3>() += w.human.h[static_cast<std::size_t>(t)];
  return r;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// The closed loop

TEST_CASE("the closed loop shows each controller the observed world at every step", "[loop]") {
  const World w = world(30);
  Recorder rec;
  Trace trace_t;
  auto& trace = trace_t.steps;
  const double total = simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop, rec, &trace_t);
  CHECK(rec.resets == 1);
  REQUIRE(rec.ts.size() == 30);
  double sum = 0.0;
  RobotState x = default_initial_state();
  for (int t = 0; t < 30; ++t) {
    const auto i = static_cast<std::size_t>(t);
    CHECK(rec.ts[i] == t);
    CHECK(rec.history_sizes[i] == i + 1);  // h(0..t)
    CHECK(rec.hs[i] == w.human.h[i]);
    CHECK(rec.states[i].theta == x.theta);
    Vec6 s;
    Mat6U J;
    w.robot.pose_and_jacobian(x, s, J);
    CHECK(rec.poses[i] == s);
    CHECK(rec.jacobians[i] == J);
    CHECK(rec.errors[i] == pose_difference(s, held(w, t)));  // e(t) = s(t) - (r(t) + D h(t))
    CHECK(rec.nominal_next[i] == w.nominal.at(t + 1));
    x = w.robot.step(x, Vec9::Constant(0.01), w.loop.tau);
    // The stage cost scores e(t+1) and u(t) with the loop's weights.
    const Vec6 e = trace[i].error;
    if (i + 1 < rec.errors.size()) CHECK(e == rec.errors[i + 1]);  // what the next step observes
    sum += e.dot(w.loop.score.Q * e) + Vec9::Constant(0.01).squaredNorm();
    CHECK(trace[i].cumulative_cost == Approx(sum).epsilon(1e-14));
    CHECK(trace[i].stage_tracking == e.dot(w.loop.score.Q * e));
    CHECK(trace[i].stage_effort == Vec9::Constant(0.01).dot(w.loop.score.R * Vec9::Constant(0.01)));
    CHECK(trace[i].stage_tracking + trace[i].stage_effort == trace[i].stage_cost);
  }
  CHECK(total == trace.back().cumulative_cost);
  simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop, rec);
  CHECK(rec.resets == 2);
}

TEST_CASE("the closed loop refuses a short human path and a diverging controller", "[loop]") {
  World w = world(10);
  Recorder rec;
  HumanPath short_path{std::vector<Vec3>(5, Vec3::Zero())};
  CHECK_THROWS_WITH(simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, short_path, w.loop, rec),
                    Contains("holds 5 offsets, the run needs 11"));
  class Wild final : public Controller {
   public:
    const std::string& name() const override { return n_; }
    void plan(const Observation&, Plan& out, std::span<double>) override { out.u[0] = Vec9::Constant(1e300); }
    std::string n_ = "wild";
  } wild;
  CHECK_THROWS_WITH(simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop, wild),
                    Contains("controller 'wild' diverged"));
}

// ---------------------------------------------------------------------------------------
// Controllers

TEST_CASE("the registry holds the ua_dare kind and the default pair", "[controllers]") {
  const auto pair = default_controllers();
  REQUIRE(pair.size() == 2);
  CHECK(pair[0].name == "bhu");
  CHECK(pair[1].name == "nbhu");
  CHECK(pair[0].kind == "ua_dare");
  CHECK(pair[0].get<BeliefSpec>("belief").source == BeliefSpec::Source::model);
  CHECK(pair[1].get<BeliefSpec>("belief").source == BeliefSpec::Source::none);
  CHECK(pair[0].get<std::string>("preview") == "nominal");
  CHECK(kDefaultBaseline == "nbhu");
  for (const auto& kind : controller_kinds()) {
    CHECK(kind.make != nullptr);
    CHECK(find_controller_kind(kind.kind) == &kind);
    for (const auto& p : kind.params) CHECK_FALSE(p.doc.empty());
  }
  CHECK(find_controller_kind("nope") == nullptr);
  HumanBelief model;
  model.mu = Vec3(1, 2, 3);
  CHECK(resolve_belief(BeliefSpec{}, model).mu == model.mu);
  CHECK(resolve_belief(BeliefSpec{BeliefSpec::Source::none, {}}, model).mu == Vec3::Zero());
  BeliefSpec given{BeliefSpec::Source::given, {}};
  given.given.mu = Vec3(4, 5, 6);
  CHECK(resolve_belief(given, model).mu == Vec3(4, 5, 6));
}

// u*(0) of the first step from a dense 9x9 recursion written here (model.md, ua-DARE),
// for a window that holds r(t) at every k: d_k = -D mu.
Vec9 regulator_control(const Weights& w, const Mat69& B, const Vec6& e0, const Vec3& mu, int H) {
  Vec6 d = Vec6::Zero();
  d.head<3>() = -mu;
  Mat6 P = w.Q;
  Vec6 p = Vec6::Zero();
  Vec9 u = Vec9::Zero();
  for (int k = H - 1; k >= 0; --k) {
    const Mat9 S = w.R + B.transpose() * P * B;
    const Mat96 M = S.ldlt().solve(B.transpose());
    const Vec6 g = P * d + p;
    if (k == 0) u = -M * (P * (e0 + d) + p);
    const Mat6 Pk = w.Q + P - P * B * M * P;
    p = g - P * B * M * g;
    P = Pk;
  }
  return u;
}

TEST_CASE("preview none plans on the current error without the nominal feed-forward", "[controllers]") {
  const World w = world(1);
  ControllerContext c;
  c.weights = w.loop.score;
  c.horizon = 5;
  c.tau = w.loop.tau;
  c.model.mu = Vec3(0.0052, 0.0047, 0.0021);
  Vec6 s;
  Mat6U J;
  const RobotState x0 = default_initial_state();
  w.robot.pose_and_jacobian(x0, s, J);
  const Vec6 e0 = pose_difference(s, held(w, 0));
  for (const char* belief : {"none", "model"}) {
    ControllerSpec spec = spec_with_defaults(*find_controller_kind("ua_dare"), "reg");
    for (auto& [k, v] : spec.params) {
      if (k == "preview") v = std::string("none");
      if (k == "belief" && std::string(belief) == "none") v = BeliefSpec{BeliefSpec::Source::none, {}};
    }
    const auto ctrl = make_controller(spec, c);
    Trace trace_t;
    auto& trace = trace_t.steps;
    LoopSettings loop = w.loop;
    simulate(w.robot, *kinematic(w.robot), x0, w.nominal, w.human, loop, *ctrl, &trace_t);
    const Vec3 mu = std::string(belief) == "none" ? Vec3::Zero() : c.model.mu;
    const Vec9 truth = regulator_control(c.weights, c.tau * J, e0, mu, 5);
    INFO("belief " << belief);
    CHECK((trace[0].u - truth).norm() <= 1e-9 * truth.norm());
    // and it is not the nominal-preview control
    ControllerSpec nominal = spec;
    for (auto& [k, v] : nominal.params)
      if (k == "preview") v = std::string("nominal");
    const auto with_preview = make_controller(nominal, c);
    simulate(w.robot, *kinematic(w.robot), x0, w.nominal, w.human, loop, *with_preview, &trace_t);
    CHECK((trace[0].u - truth).norm() > 1e-6 * truth.norm());
  }
}

// ---------------------------------------------------------------------------------------
// Statistics of a point

TEST_CASE("point statistics pair every controller with the baseline", "[results]") {
  PointStats p(3, 1);  // controllers a, b (baseline), c
  REQUIRE(p.others == std::vector<std::size_t>{0, 2});
  const double trials[][3] = {{1.0, 2.0, 3.0}, {3.0, 2.5, 1.0}, {2.0, 4.0, 5.0}};
  for (const auto& t : trials) p.add(t);
  CHECK(p.trials() == 3);
  CHECK(p.wins[0] == 2);  // a < b in trials 0 and 2
  CHECK(p.wins[1] == 1);  // c < b in trial 1
  CHECK(p.win_fraction(0) == Approx(2.0 / 3.0));
  CHECK(p.diff[0].mean == Approx((1.0 - 0.5 + 2.0) / 3.0));
  CHECK(p.diff[1].mean == Approx((-1.0 + 1.5 - 1.0) / 3.0));
  CHECK(p.cost[1].mean - p.cost[0].mean == Approx(p.diff[0].mean));
  CHECK(p.cost_q[2].quantile(0.5) == 3.0);
  CHECK(p.diff_q[0].quantile(0.5) == 1.0);
  // Merging blocks gives what adding one by one gives.
  PointStats a(3, 1), b(3, 1);
  a.add(trials[0]);
  b.add(trials[1]);
  b.add(trials[2]);
  a.merge(b);
  CHECK(a.cost[0].mean == p.cost[0].mean);
  CHECK(a.wins == p.wins);
  CHECK(a.diff_q[1] == p.diff_q[1]);
}

namespace {

// Every trial row a run hands its sink, in job order.
struct TrialRows final : RunSink {
  std::vector<TrialCosts> rows;
  void trials(std::span<const TrialCosts> r) override { rows.insert(rows.end(), r.begin(), r.end()); }
};

// The same experiment on one thread and on two, each with its trial rows.
struct OneAndTwoThreads {
  Results one, two;
  TrialRows rows1, rows2;
};
OneAndTwoThreads run_on_one_and_two_threads(const Experiment& e) {
  OneAndTwoThreads r;
  RunOptions o;
  o.threads = 1;
  o.trials = true;
  r.one = run_experiment(e, o, &r.rows1);
  o.threads = 2;
  r.two = run_experiment(e, o, &r.rows2);
  return r;
}

// An outcome whose parts are distinct functions of (trial, controller).
TrialOutcome outcome_of(double tracking, double effort, double scale) {
  TrialOutcome o;
  o.tracking = tracking;
  o.effort = effort;
  o.cost = tracking + effort;
  o.rms_position_error = 0.01 * scale;
  o.max_position_error = 0.03 * scale;
  o.rms_orientation_error = 0.002 * scale;
  return o;
}

}  // namespace

TEST_CASE("point statistics break every controller's cost into its parts, paired with the baseline", "[results]") {
  REQUIRE(kPartNames[static_cast<std::size_t>(Part::effort)] == std::string("effort"));
  REQUIRE(kPartNames[static_cast<std::size_t>(Part::max_position_error)] == std::string("max_position_error"));
  NormalSampler z(21);
  constexpr int kTrials = 150;  // three blocks' worth, with a remainder
  std::vector<std::vector<TrialOutcome>> outcomes;
  for (int t = 0; t < kTrials; ++t) {
    std::vector<TrialOutcome> o;
    for (int c = 0; c < 3; ++c) o.push_back(outcome_of(1000 + 50 * z() + 10 * c, 200 + 20 * z(), 1 + 0.1 * z()));
    outcomes.push_back(std::move(o));
  }
  auto costs = [](const std::vector<TrialOutcome>& o) {
    std::vector<double> c;
    for (const auto& x : o) c.push_back(x.cost);
    return c;
  };
  PointStats all(3, 1);
  for (const auto& o : outcomes) all.add(costs(o), o);
  CHECK(all.trials() == kTrials);
  for (std::size_t c = 0; c < 3; ++c) {
    for (std::size_t p = 0; p < kPartCount; ++p) {
      INFO("controller " << c << ", part " << kPartNames[p]);
      // The parts are the outcomes' values, each one once.
      RunningStats direct;
      std::vector<double> values;
      for (const auto& o : outcomes) {
        direct.add(part_value(o[c], static_cast<Part>(p)));
        values.push_back(part_value(o[c], static_cast<Part>(p)));
      }
      CHECK(all.parts[c][p].stats.n == kTrials);
      CHECK(all.parts[c][p].stats.mean == direct.mean);
      CHECK(all.parts[c][p].quantiles.count() == kTrials);
      std::sort(values.begin(), values.end());
      CHECK(all.parts[c][p].quantiles.order_statistic(7) == values[7]);
    }
    // Tracking and effort add up to the cost.
    CHECK(all.parts[c][0].stats.mean + all.parts[c][1].stats.mean == Approx(all.cost[c].mean).epsilon(1e-12));
  }
  CHECK(part_value(outcomes[3][2], Part::rms_orientation_error) == outcomes[3][2].rms_orientation_error);
  // Paired differences: baseline - controller, whose mean is the difference of the means.
  for (std::size_t j = 0; j < 2; ++j)
    for (std::size_t p = 0; p < kPartCount; ++p) {
      const std::size_t c = all.others[j];
      CHECK(all.part_diff[j][p].n == kTrials);
      CHECK(all.part_diff[j][p].mean ==
            Approx(all.parts[1][p].stats.mean - all.parts[c][p].stats.mean).epsilon(1e-12).margin(1e-15));
    }
  // The other controller's difference is not the first one's: each pairs with its own.
  CHECK(all.part_diff[0][0].mean != all.part_diff[1][0].mean);

  // Two blocks merged: the sketches are bitwise those of adding all; the statistics are
  // bitwise the merge of each half's own, so results depend on the block order only.
  PointStats first(3, 1), second(3, 1), merged(3, 1);
  for (int t = 0; t < kTrials; ++t) (t < 64 ? first : second).add(costs(outcomes[t]), outcomes[t]);
  merged.merge(first);
  merged.merge(second);
  const auto same_bits = [](const RunningStats& a, const RunningStats& b) {
    return a.n == b.n && std::bit_cast<std::uint64_t>(a.mean) == std::bit_cast<std::uint64_t>(b.mean) &&
           std::bit_cast<std::uint64_t>(a.m2) == std::bit_cast<std::uint64_t>(b.m2);
  };
  for (std::size_t c = 0; c < 3; ++c)
    for (std::size_t p = 0; p < kPartCount; ++p) {
      RunningStats a, b;
      for (int t = 0; t < kTrials; ++t) (t < 64 ? a : b).add(part_value(outcomes[t][c], static_cast<Part>(p)));
      a.merge(b);
      CHECK(same_bits(merged.parts[c][p].stats, a));
      CHECK(merged.parts[c][p].quantiles == all.parts[c][p].quantiles);
      CHECK(merged.parts[c][p].stats.mean == Approx(all.parts[c][p].stats.mean).epsilon(1e-14));
    }
  for (std::size_t j = 0; j < 2; ++j)
    for (std::size_t p = 0; p < kPartCount; ++p) {
      RunningStats a, b;
      for (int t = 0; t < kTrials; ++t)
        (t < 64 ? a : b).add(part_value(outcomes[t][1], static_cast<Part>(p)) -
                             part_value(outcomes[t][all.others[j]], static_cast<Part>(p)));
      a.merge(b);
      CHECK(same_bits(merged.part_diff[j][p], a));
    }

  // Without outcomes the parts stay empty; with the wrong number of them add refuses.
  PointStats bare(3, 1);
  const double c3[] = {1.0, 2.0, 3.0};
  bare.add(c3);
  CHECK(bare.trials() == 1);
  CHECK(bare.parts[0][0].stats.n == 0);
  CHECK(bare.parts[2][4].quantiles.count() == 0);
  CHECK(bare.part_diff[1][1].n == 0);
  CHECK_THROWS_AS(bare.add(c3, std::span<const TrialOutcome>(outcomes[0].data(), 2)), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// The runner

TEST_CASE("run_experiment is independent of threads and equals the trials it runs", "[runner]") {
  const auto dir = fresh_dir("runner");
  const Experiment e = load_experiment(small_config(dir, 20), {{"trials", "70"}});
  const OneAndTwoThreads runs = run_on_one_and_two_threads(e);
  const Results &r1 = runs.one, &r2 = runs.two;
  const TrialRows &rows1 = runs.rows1, &rows2 = runs.rows2;
  CHECK(format_table_csv(r1.table) == format_table_csv(r2.table));
  REQUIRE(rows1.rows.size() == 70);
  CHECK(rows1.rows[69].trial == 69);
  RunningStats bhu;
  for (std::size_t i = 0; i < rows1.rows.size(); ++i) {
    CHECK(rows1.rows[i].cost == rows2.rows[i].cost);
    bhu.add(rows1.rows[i].cost[0]);
  }
  CHECK(r1.table.rows[0].stats.cost[0].mean == bhu.mean);
  CHECK(r1.total_jobs == 2);  // 70 trials in blocks of 64

  // One trial through the library call equals run_trial on the prepared point.
  const auto points = prepare_points(e);
  const auto controllers = make_controllers(points[0]);
  const TrialCosts t5 = run_trial(points[0], controllers, *make_plant(points[0]), 5, human_for_trial(e, points[0], 5));
  CHECK(t5.cost == rows1.rows[5].cost);

  // A range runs only its jobs and keeps their blocks.
  RunOptions part;
  part.threads = 1;
  part.trials = true;
  part.range = JobRange{1, 2};
  part.keep_blocks = true;
  const Results r3 = run_experiment(e, part);
  REQUIRE(r3.blocks.size() == 1);
  CHECK(r3.blocks[0].stats.trials() == 6);
  CHECK(r3.table.rows[0].stats.trials() == 6);
}

TEST_CASE("a stopped run throws and a traced run hands every controller's steps to the sink", "[runner]") {
  const auto dir = fresh_dir("runner_stop");
  const Experiment e = load_experiment(small_config(dir, 10), {{"trials", "3"}});
  std::atomic<bool> stop{true};
  RunOptions o;
  o.stop = &stop;
  CHECK_THROWS_WITH(run_experiment(e, o), Contains("interrupted after 0 of 1 jobs"));
  // The message says so itself, and the error carries that as a flag (cmd_run adds nothing).
  try {
    run_experiment(e, o);
  } catch (const Error& ex) {
    CHECK(ex.states_nothing_written());
  }
  struct Traces final : RunSink {
    std::mutex m;
    std::vector<std::string> seen;
    void traces(int point, int trial, const HumanPath& h, std::span<const ControllerTrace> t) override {
      std::lock_guard lock(m);
      CHECK(h.h.size() == 11);
      for (const auto& c : t) {
        CHECK(c.steps->steps.size() == 10);
        seen.push_back(fmt::format("{}:{}:{}", point, trial, *c.name));
      }
    }
  } sink;
  RunOptions traced;
  traced.traces = true;
  run_experiment(e, traced, &sink);
  std::sort(sink.seen.begin(), sink.seen.end());
  CHECK(sink.seen == std::vector<std::string>{"0:0:bhu", "0:0:nbhu", "0:1:bhu", "0:1:nbhu", "0:2:bhu", "0:2:nbhu"});
}

TEST_CASE("a stop request ends a trial within a step, and a figure that is not finite fails the run (fixes "
          "#29.8, #29.10)",
          "[runner]") {
  const auto dir = fresh_dir("runner_finite");
  const Experiment e = load_experiment(small_config(dir, 5), {{"robot.plant", "mujoco"}});
  const auto points = prepare_points(e);
  const auto controllers = make_controllers(points[0]);
  const HumanPath human = human_for_trial(e, points[0], 3);
  // Stopped: within the trial, not after it.
  std::atomic<bool> stop{true};
  CHECK_THROWS_AS(run_trial(points[0], controllers, *make_plant(points[0]), 3, human, nullptr, &stop), StopRequested);
  stop = false;
  CHECK_NOTHROW(run_trial(points[0], controllers, *make_plant(points[0]), 3, human, nullptr, &stop));
  // A plant whose servos' work overflowed: the run fails naming the point, the trial, the
  // controller and the measure, not later in the statistics as an internal error.
  class Overflowing final : public Plant {
   public:
    explicit Overflowing(std::unique_ptr<Plant> inner) : inner_(std::move(inner)) {}
    void reset(const RobotState& x) override { inner_->reset(x); }
    bool step(const VecU& u, double tau, VecU& executed, std::span<double> d) override {
      return inner_->step(u, tau, executed, d);
    }
    void human_moves(const Vec6& now, const Vec6& next) override { inner_->human_moves(now, next); }
    const RobotState& state() const override { return inner_->state(); }
    const DiagnosticList& diagnostics() const override { return inner_->diagnostics(); }
    const DiagnosticList& measures() const override { return inner_->measures(); }
    void trial_measures(std::span<double> out) const override {
      inner_->trial_measures(out);
      out[1] = std::numeric_limits<double>::infinity();
    }

   private:
    std::unique_ptr<Plant> inner_;
  };
  Overflowing overflowing(make_plant(points[0]));
  REQUIRE(overflowing.measures().at(1).name == "actuator_work");
  try {
    run_trial(points[0], controllers, overflowing, 3, human);
    FAIL("a measure of inf was taken");
  } catch (const Error& ex) {
    CHECK(ex.kind() == Error::Kind::run);
    CHECK_THAT(ex.what(), Contains("grid point 0") && Contains("trial 3") && Contains("controller 'bhu'") &&
                              Contains("'actuator_work' is not finite (inf)"));
  }
}

// ---------------------------------------------------------------------------------------
// The report

Table three_controller_table() {
  Table t;
  t.label_header = {"trajectory", "Q", "q"};
  t.controllers = {"a", "b", "c"};
  t.baseline = 1;
  TableRow row{{"A", "10", "1"}, PointStats(3, 1)};
  const double trials[][3] = {{1.0, 2.0, 3.0}, {3.0, 2.5, 1.0}};
  for (const auto& x : trials) row.stats.add(x);
  t.rows.push_back(row);
  return t;
}

TEST_CASE("the default pair keeps its column names, and more controllers name theirs", "[report]") {
  Table pair = three_controller_table();
  pair.controllers = {"bhu", "nbhu"};
  pair.rows[0].stats = PointStats(2, 1);
  const double x[] = {1.0, 2.0};
  pair.rows[0].stats.add(x);
  const std::string csv = format_table_csv(pair);
  CHECK(csv.rfind("trajectory,Q,q,trials,bhu,nbhu,ratio,diff,bhu_sd,bhu_se,bhu_ci95_lo,bhu_ci95_hi,"
                  "nbhu_sd,nbhu_se,nbhu_ci95_lo,nbhu_ci95_hi,diff_sd,diff_se,diff_ci95_lo,diff_ci95_hi,"
                  "bhu_win_fraction,bhu_median,bhu_q25,bhu_q75,bhu_q05,bhu_q95,nbhu_median,nbhu_q25,nbhu_q75,"
                  "nbhu_q05,nbhu_q95,diff_median,bhu_limited_steps,bhu_unreachable_fraction,nbhu_limited_steps,"
                  "nbhu_unreachable_fraction,bhu_tracking_mean,bhu_tracking_ci95_lo,bhu_tracking_ci95_hi,"
                  "bhu_tracking_median,bhu_tracking_median_ci95_lo,bhu_tracking_median_ci95_hi,bhu_effort_mean,",
                  0) == 0);
  const std::string pair_header = csv.substr(0, csv.find('\n'));
  CHECK(std::count(pair_header.begin(), pair_header.end(), ',') + 1 == 36 + 2 * 5 * 6 + 2 * 3);
  CHECK_THAT(pair_header, Contains(",nbhu_max_position_error_median_ci95_lo,"));
  CHECK_THAT(pair_header, Contains(",bhu_rms_orientation_error_median_ci95_hi,nbhu_tracking_mean,"));
  CHECK_THAT(pair_header, EndsWith(",nbhu_rms_orientation_error_median_ci95_hi,diff_tracking_mean,"
                                   "diff_tracking_ci95_lo,diff_tracking_ci95_hi,diff_effort_mean,diff_effort_ci95_lo,"
                                   "diff_effort_ci95_hi"));
  CHECK(trials_csv_header(pair).rfind("point,trajectory,Q,q,trial,bhu,nbhu,diff,bhu_tracking,bhu_effort,", 0) == 0);

  const Table t = three_controller_table();
  const std::string three = format_table_csv(t);
  const std::string header = three.substr(0, three.find('\n'));
  CHECK(header.rfind("trajectory,Q,q,trials,a,b,c,ratio_a,diff_a,ratio_c,diff_c,a_sd,", 0) == 0);
  CHECK_THAT(header, Contains(",diff_a_sd,diff_a_se,diff_a_ci95_lo,diff_a_ci95_hi,diff_c_sd,"));
  CHECK_THAT(header, Contains(",a_win_fraction,c_win_fraction,a_median,"));
  CHECK_THAT(header, Contains(",c_q95,diff_a_median,diff_c_median"));
  CHECK_THAT(header, Contains(",c_rms_orientation_error_median_ci95_hi,diff_a_tracking_mean,"));
  CHECK_THAT(header, EndsWith(",diff_a_effort_ci95_hi,diff_c_tracking_mean,diff_c_tracking_ci95_lo,"
                              "diff_c_tracking_ci95_hi,diff_c_effort_mean,diff_c_effort_ci95_lo,diff_c_effort_ci95_hi"));
  // values: a's mean 2, b's 2.25, c's 2; ratio_a = 2.25 / 2; a wins 1 of 2
  const std::string row = three.substr(three.find('\n') + 1);
  CHECK(row.rfind("A,10,1,2,2,2.25,2,1.125,0.25,1.125,0.25,", 0) == 0);
  CHECK(trials_csv_header(t).rfind("point,trajectory,Q,q,trial,a,b,c,diff_a,diff_c,a_tracking,", 0) == 0);
  CHECK_THAT(trials_csv_header(t), Contains(",c_limited_steps,c_unreachable\n"));
  CHECK(format_trial_row(t, TrialCosts{0, 4, {1.0, 2.0, 3.5}, {}}) == "0,A,10,1,4,1,2,3.5,1,-1.5\n");
}

namespace {

// The cells of data row `row` (1-based) of a CSV without quoted cells, by column name.
std::map<std::string, std::string> csv_row(const std::string& csv, int row) {
  auto split = [](const std::string& line) {
    std::vector<std::string> out;
    std::size_t start = 0;
    for (;;) {
      const auto comma = line.find(',', start);
      out.push_back(line.substr(start, comma - start));
      if (comma == std::string::npos) return out;
      start = comma + 1;
    }
  };
  std::istringstream in(csv);
  std::string header, line;
  std::getline(in, header);
  for (int i = 0; i < row; ++i) std::getline(in, line);
  const auto names = split(header), cells = split(line);
  REQUIRE(names.size() == cells.size());
  std::map<std::string, std::string> out;
  for (std::size_t i = 0; i < names.size(); ++i) out[names[i]] = cells[i];
  return out;
}

}  // namespace

TEST_CASE("the table carries each part's mean and median with intervals, blank only where undefined", "[report]") {
  Table t;
  t.label_header = {"trajectory", "Q", "q"};
  t.controllers = {"bhu", "nbhu"};
  t.baseline = 1;
  // Row 1: 7 trials; bhu tracks 10..16 with effort 1 + k/2, nbhu 20 + 2k with effort 1.
  TableRow seven{{"A", "10", "1"}, PointStats(2, 1)};
  for (int k = 0; k < 7; ++k) {
    const TrialOutcome o[] = {outcome_of(10 + k, 1 + 0.5 * k, 1 + k), outcome_of(20 + 2 * k, 1, 2)};
    const double c[] = {o[0].cost, o[1].cost};
    seven.stats.add(c, o);
  }
  // Row 2: one trial; row 3: statistics without outcomes (parts empty).
  TableRow one{{"A", "10", "2"}, PointStats(2, 1)};
  const TrialOutcome o1[] = {outcome_of(5, 2, 1), outcome_of(6, 3, 1)};
  const double c1[] = {o1[0].cost, o1[1].cost};
  one.stats.add(c1, o1);
  TableRow bare{{"A", "10", "4"}, PointStats(2, 1)};
  bare.stats.add(c1);
  t.rows = {seven, one, bare};
  const std::string csv = format_table_csv(t);

  const auto r = csv_row(csv, 1);
  CHECK(r.at("bhu_tracking_mean") == "13");
  CHECK(r.at("bhu_tracking_median") == "13");
  // n = 7: l = 1 (2 P(B <= 0) = 1/64 <= 0.05 < 2 P(B <= 1) = 1/8), so [x_(1), x_(7)].
  CHECK(r.at("bhu_tracking_median_ci95_lo") == "10");
  CHECK(r.at("bhu_tracking_median_ci95_hi") == "16");
  CHECK(r.at("bhu_effort_mean") == "2.5");
  CHECK(r.at("nbhu_effort_mean") == "1");
  CHECK(r.at("nbhu_effort_ci95_lo") == "1");  // no spread, no width
  CHECK(r.at("bhu_max_position_error_median") == format_cell(0.03 * 4));
  CHECK(r.at("nbhu_rms_orientation_error_mean") == format_cell(0.002 * 2));
  // Paired: nbhu - bhu tracks 10 + k, mean 13, t interval 13 -+ t(0.975, 6) sd / sqrt(7).
  CHECK(r.at("diff_tracking_mean") == "13");
  const double half = 2.446911851144969 * std::sqrt(28.0 / 6.0) / std::sqrt(7.0);
  CHECK(std::stod(r.at("diff_tracking_ci95_lo")) == Approx(13 - half).epsilon(1e-12));
  CHECK(std::stod(r.at("diff_tracking_ci95_hi")) == Approx(13 + half).epsilon(1e-12));
  CHECK(std::stod(r.at("diff_effort_mean")) == Approx(-1.5).epsilon(1e-14));
  CHECK(std::stod(r.at("bhu_effort_ci95_hi")) - std::stod(r.at("bhu_effort_ci95_lo")) == Approx(half));

  // One trial: the means and medians are that trial's; no interval is defined.
  const auto r1 = csv_row(csv, 2);
  CHECK(r1.at("bhu_tracking_mean") == "5");
  CHECK(r1.at("nbhu_effort_median") == "3");
  CHECK(r1.at("diff_effort_mean") == "1");
  for (const char* blank : {"bhu_tracking_ci95_lo", "bhu_tracking_median_ci95_hi", "diff_tracking_ci95_hi"})
    CHECK(r1.at(blank).empty());
  // No outcomes: every part cell blank, the cost columns as before.
  const auto r2 = csv_row(csv, 3);
  CHECK(r2.at("bhu") == "7");
  for (const char* blank : {"bhu_tracking_mean", "nbhu_effort_median", "diff_tracking_mean", "diff_effort_ci95_lo"})
    CHECK(r2.at(blank).empty());
}

TEST_CASE("a plant's per-trial measures: per controller, paired baseline - controller, blank where undeclared",
          "[results][report]") {
  Table t;
  t.label_header = {"trajectory", "Q", "q"};
  t.controllers = {"bhu", "nbhu"};
  t.baseline = 1;
  t.measures = {"force_rms", "work"};
  // Row 1: 5 trials, force_rms bhu 1 + k, nbhu 3 (bhu below it in trials k = 0, 1), work
  // bhu 10, nbhu 10 + k (bhu below in k = 1..4). Row 2: a plant that declares only
  // force_rms (work NaN). Row 3: no measure at all (a kinematic point beside MuJoCo ones).
  auto with = [](TrialOutcome o, double a, double b) {
    o.measures[0] = a;
    o.measures[1] = b;
    return o;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  TableRow five{{"A", "10", "1"}, PointStats(2, 1, 2)};
  for (int k = 0; k < 5; ++k) {
    const TrialOutcome o[] = {with(outcome_of(10, 1, 1), 1.0 + k, 10.0), with(outcome_of(20, 1, 1), 3.0, 10.0 + k)};
    const double c[] = {o[0].cost, o[1].cost};
    five.stats.add(c, o);
  }
  TableRow half{{"A", "10", "2"}, PointStats(2, 1, 2)};
  TableRow none{{"A", "10", "4"}, PointStats(2, 1, 2)};
  for (int k = 0; k < 3; ++k) {
    const TrialOutcome o[] = {with(outcome_of(10, 1, 1), 2.0, nan), with(outcome_of(20, 1, 1), 1.0, nan)};
    const double c[] = {o[0].cost, o[1].cost};
    half.stats.add(c, o);
    const TrialOutcome bare[] = {outcome_of(10, 1, 1), outcome_of(20, 1, 1)};
    none.stats.add(c, bare);
  }
  REQUIRE(std::isnan(outcome_of(1, 1, 1).measures[0]));  // an outcome without measures holds NaN
  CHECK(five.stats.measure[0][0].stats.mean == 3.0);
  CHECK(five.stats.measure[1][1].stats.mean == 12.0);
  CHECK(five.stats.measure_diff[0][0].mean == 0.0);  // 3 - (1..5)
  CHECK(five.stats.measure_diff[0][1].mean == 2.0);  // (10..14) - 10: baseline - controller
  CHECK(five.stats.measure_lower[0][0] == 2);        // bhu's force below nbhu's in k = 0, 1 (not the 2 above)
  CHECK(five.stats.measure_lower[0][1] == 4);
  CHECK(half.stats.measure[0][1].stats.n == 0);
  CHECK(half.stats.measure_diff[0][1].n == 0);
  // Merged blocks: the statistics of adding every trial to one.
  PointStats a(2, 1, 2), b(2, 1, 2);
  a.merge(five.stats);
  b.merge(half.stats);
  a.merge(b);
  CHECK(a.measure[0][0].stats.n == 8);
  CHECK(a.measure[0][1].stats.n == 5);
  CHECK(a.measure_lower[0][0] == 2);
  CHECK(a.measure_lower_fraction(0, 0) == 0.25);
  CHECK(a.measure_lower_fraction(0, 1) == 0.8);

  t.rows = {five, half, none};
  const std::string csv = format_table_csv(t);
  const auto r = csv_row(csv, 1);
  CHECK(r.at("bhu_force_rms_mean") == "3");
  CHECK(r.at("bhu_force_rms_median") == "3");
  CHECK(r.at("nbhu_work_mean") == "12");
  CHECK(r.at("diff_work_mean") == "2");
  const double half_width = 2.7764451051977987 * std::sqrt(2.5) / std::sqrt(5.0);  // t(0.975, 4) sd / sqrt(5)
  CHECK(std::stod(r.at("diff_work_ci95_lo")) == Approx(2 - half_width).margin(1e-12));
  CHECK(r.at("bhu_force_rms_lower_fraction") == "0.4");
  CHECK(r.at("bhu_work_lower_fraction") == "0.8");
  const auto r2 = csv_row(csv, 2);
  CHECK(r2.at("bhu_force_rms_mean") == "2");
  CHECK(r2.at("diff_force_rms_mean") == "-1");
  CHECK(r2.at("bhu_force_rms_lower_fraction") == "0");
  for (const char* blank : {"bhu_work_mean", "diff_work_mean", "bhu_work_lower_fraction", "nbhu_work_median"})
    CHECK(r2.at(blank).empty());
  const auto r3 = csv_row(csv, 3);
  CHECK(r3.at("bhu") == "11");
  for (const char* blank : {"bhu_force_rms_mean", "diff_force_rms_ci95_hi", "bhu_force_rms_lower_fraction"})
    CHECK(r3.at(blank).empty());
  // The measures come after every other column, so a run without them keeps its columns.
  const auto header = columns_of(output_names(t), NameSpace::table_csv);
  Table plain = t;
  plain.measures.clear();
  const auto before = columns_of(output_names(plain), NameSpace::table_csv);
  REQUIRE(header.size() > before.size());
  CHECK(std::equal(before.begin(), before.end(), header.begin()));

  // trials.csv: a measure per controller, after its other fields; blank where undeclared.
  TrialCosts row;
  row.point = 1;
  row.trial = 7;
  row.cost = {11, 21};
  row.outcome = {with(outcome_of(10, 1, 1), 2.5, nan), with(outcome_of(20, 1, 1), 1.0, nan)};
  const std::string line = format_trial_row(t, row);
  const auto trial_header = columns_of(output_names(t), NameSpace::trials_csv);
  const std::string tail = ",bhu_force_rms,bhu_work,nbhu_force_rms,nbhu_work";
  CHECK(fmt::format("{}", fmt::join(trial_header, ",")).ends_with(tail));
  CHECK(line.ends_with(",2.5,,1,\n"));
  CHECK(std::count(line.begin(), line.end(), ',') + 1 == static_cast<long>(trial_header.size()));
}

// ---------------------------------------------------------------------------------------
// Publishing

TEST_CASE("labels shown on the console and in Markdown stay on one line and in their cell", "[publish]") {
  CHECK(display_label("A") == "A");
  CHECK(display_label("x,\"y\"\nz") == "x,\"y\"\\nz");
  CHECK(display_label("a\tb\rc\x01") == "a\\tb\\rc\\x01");
  CHECK(display_label("p|q") == "p|q");
  CHECK(display_label("p|q", true) == "p\\|q");
  // The console summary of a table with such a label has one line per grid point.
  Table t = three_controller_table();
  t.rows.front().labels[0] = "two\nlines";
  const std::string s = format_summary(t);
  CHECK(std::count(s.begin(), s.end(), '\n') == static_cast<long>(t.rows.size()) + 1);
  CHECK(s.find("two\\nlines") != std::string::npos);
}

TEST_CASE("the publish stage writes the table, trials, traces and manifest of a run", "[publish]") {
  const auto dir = fresh_dir("publish");
  const Table t = three_controller_table();
  {
    FileSink sink(dir / "out", t, true, true);
    const TrialCosts rows[] = {{0, 0, {1.0, 2.0, 3.0}, {}}};
    sink.trials(rows);
    Trace steps;
    steps.steps.resize(2);
    const std::string names[] = {"a", "b", "c"};
    const ControllerTrace traces[] = {{&names[0], &steps}, {&names[1], &steps}, {&names[2], &steps}};
    sink.traces(0, 0, HumanPath{std::vector<Vec3>(3, Vec3::Zero())}, traces);
    // Not committed: no trials.csv, no temporary file left.
  }
  CHECK_FALSE(std::filesystem::exists(dir / "out" / "trials.csv"));
  for (const char* f : {"a", "b", "c", "human"})
    CHECK(std::filesystem::exists(dir / "out" / "steps" / fmt::format("point000_trial00000_{}.csv", f)));
  FileSink sink(dir / "out", t, true, false);
  const TrialCosts rows[] = {{0, 0, {1.0, 2.0, 3.0}, {}}};
  sink.trials(rows);
  sink.commit();
  CHECK(read_text(dir / "out" / "trials.csv") == trials_csv_header(t) + "0,A,10,1,0,1,2,3,1,-1\n");

  // The publish path of run and merge: the files into the unit's staging directory, then
  // the unit in place, then the summary naming the published table.
  RunInfo info{"run", "x.yaml", "seed: 1\n", "", 1, 0.5, 2, "", {}, "", ""};
  std::ostringstream console;
  {
    OutputDirectory unit(dir / "published", OutputDirectory::Mode::replace);
    publish(unit, t, info, console, std::string("trials\n"));
  }
  const auto out = dir / "published";
  CHECK(read_text(out / "table.csv") == format_table_csv(t));
  CHECK(read_text(out / "trials.csv") == "trials\n");
  const std::string manifest = read_text(out / "manifest.yaml");
  CHECK_THAT(manifest, Contains("controllers: [a, b, c]"));
  CHECK_THAT(manifest, Contains("baseline: b"));
  CHECK_THAT(console.str(), Contains("ratio_a"));
  CHECK_THAT(console.str(), Contains("wrote " + (out / "table.csv").string()));
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir))
    CHECK(entry.path().filename().string().find(".tmp.") == std::string::npos);
}

// ---------------------------------------------------------------------------------------
// Shard results

namespace {

ShardResult make_shard(int index, int count, std::size_t total, std::uint64_t fp = 0xabcdef) {
  ShardResult s;
  s.identity.keys = {{"uampc", 0x17}, {"controller.Q", fp}, {"controllers.bhu.pose.every", 0x2a}};
  s.identity.fingerprint = fp;
  s.shard = {index, count};
  s.total_jobs = total;
  s.range = shard_range(total, s.shard);
  s.config_file = "configs/x.yaml";
  s.resolved = "seed: 1\ntrials: 100\n";
  s.label_header = {"trajectory", "Q", "q"};
  s.labels = {{"A", "10000", "1"}, {"A", "5000", "1"}};
  s.controllers = {"bhu", "nbhu", "wrong"};
  s.baseline = 1;
  // Two measures; point 1's plant declares only the first.
  s.measures = {"force_rms", "work"};
  NormalSampler z(static_cast<std::uint64_t>(index));
  for (std::size_t j = s.range.begin; j < s.range.end; ++j) {
    JobBlock b{static_cast<int>(j % 2), PointStats(3, 1, 2)};
    for (int i = 0; i < 5; ++i) {
      TrialOutcome o[] = {outcome_of(90 + z(), 10 + z(), 1 + 0.1 * z()), outcome_of(91 + z(), 10 + z(), 1),
                          outcome_of(92 + z(), 10, 1 + 0.1 * z())};
      for (auto& x : o) {
        x.measures[0] = 5 + z();
        if (b.point == 0) x.measures[1] = 100 + z();
      }
      const double x[] = {o[0].cost, o[1].cost, o[2].cost};
      b.stats.add(x, o);
    }
    s.blocks.push_back(b);
  }
  s.has_trials = true;
  s.per_step = true;
  s.inputs = {InputFile{"config", "x.yaml", sha256_hex("x")},
              InputFile{"robot.mujoco.model[parts/a b.xml]", "/d/parts/a b.xml", sha256_hex("y")}};
  s.place = RunPlace{"node7", "Linux 6.1 #1 SMP x86_64", "2026-01-02T03:04:05.006Z", "2026-01-02T03:04:06.007Z"};
  for (std::size_t j = s.range.begin; j < s.range.end; ++j)
    for (int i = 0; i < 5; ++i) s.trial_rows += fmt::format("0,A,10000,1,{},1.5,2.5,3,1,-0.5\n", index);
  return s;
}

}  // namespace

TEST_CASE("SHA-256 gives the digests of FIPS 180-4's examples, of a file read in blocks too", "[digest]") {
  CHECK(sha256_hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(sha256_hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const std::string two_blocks = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
  CHECK(sha256_hex(two_blocks) == "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // The same data in pieces, split anywhere.
  Sha256 pieces;
  pieces.update(two_blocks.substr(0, 3)).update("").update(two_blocks.substr(3, 40)).update(two_blocks.substr(43));
  CHECK(pieces.hex() == sha256_hex(two_blocks));
  CHECK_THROWS_WITH(pieces.hex(), Contains("already taken"));
  // A million 'a': a file longer than the blocks sha256_file reads.
  const auto dir = fresh_dir("sha256");
  write_text(dir / "a.txt", std::string(1'000'000, 'a'));
  CHECK(sha256_file(dir / "a.txt") == "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  write_text(dir / "empty.txt", "");
  CHECK(sha256_file(dir / "empty.txt") == sha256_hex(""));
  CHECK_THROWS_WITH(sha256_file(dir / "none.txt"), Contains("none.txt") && Contains("cannot read"));
  CHECK(is_sha256_hex(sha256_hex("abc")));
  CHECK_FALSE(is_sha256_hex(sha256_hex("abc").substr(1)));
  CHECK_FALSE(is_sha256_hex(std::string(64, 'A')));
}

TEST_CASE("a shard result reads back bitwise", "[shard]") {
  const ShardResult s = make_shard(2, 3, 10);
  const auto file = fresh_dir("shard") / "s.txt";
  write_file_atomic(file, format_shard(s));
  const ShardResult r = parse_shard_file(file);
  CHECK(r.identity.fingerprint == s.identity.fingerprint);
  CHECK(r.identity.keys == s.identity.keys);
  CHECK(r.per_step == s.per_step);
  CHECK(r.range.begin == s.range.begin);
  CHECK(r.range.end == s.range.end);
  CHECK(r.labels == s.labels);
  CHECK(r.controllers == s.controllers);
  CHECK(r.baseline == 1);
  CHECK(r.resolved == s.resolved);
  CHECK(r.trial_rows == s.trial_rows);
  REQUIRE(r.blocks.size() == s.blocks.size());
  for (std::size_t i = 0; i < r.blocks.size(); ++i) {
    CHECK(r.blocks[i].point == s.blocks[i].point);
    CHECK(r.blocks[i].stats.cost[2].mean == s.blocks[i].stats.cost[2].mean);
    CHECK(r.blocks[i].stats.diff[1].m2 == s.blocks[i].stats.diff[1].m2);
    CHECK(r.blocks[i].stats.wins == s.blocks[i].stats.wins);
    CHECK(r.blocks[i].stats.cost_q[0] == s.blocks[i].stats.cost_q[0]);
    CHECK(r.blocks[i].stats.diff_q[1] == s.blocks[i].stats.diff_q[1]);
    for (std::size_t c = 0; c < 3; ++c)
      for (std::size_t p = 0; p < kPartCount; ++p) {
        CHECK(r.blocks[i].stats.parts[c][p].stats.n == 5);
        CHECK(r.blocks[i].stats.parts[c][p].stats.mean == s.blocks[i].stats.parts[c][p].stats.mean);
        CHECK(r.blocks[i].stats.parts[c][p].stats.m2 == s.blocks[i].stats.parts[c][p].stats.m2);
        CHECK(r.blocks[i].stats.parts[c][p].quantiles == s.blocks[i].stats.parts[c][p].quantiles);
      }
    for (std::size_t j = 0; j < 2; ++j)
      for (std::size_t p = 0; p < kPartCount; ++p) {
        CHECK(r.blocks[i].stats.part_diff[j][p].mean == s.blocks[i].stats.part_diff[j][p].mean);
        CHECK(r.blocks[i].stats.part_diff[j][p].m2 == s.blocks[i].stats.part_diff[j][p].m2);
      }
    const bool both = s.blocks[i].point == 0;
    for (std::size_t c = 0; c < 3; ++c)
      for (std::size_t k = 0; k < 2; ++k) {
        CHECK(r.blocks[i].stats.measure[c][k].stats.n == (k == 0 || both ? 5 : 0));
        CHECK(r.blocks[i].stats.measure[c][k].stats.m2 == s.blocks[i].stats.measure[c][k].stats.m2);
        CHECK(r.blocks[i].stats.measure[c][k].quantiles == s.blocks[i].stats.measure[c][k].quantiles);
      }
    for (std::size_t j = 0; j < 2; ++j)
      for (std::size_t k = 0; k < 2; ++k) {
        CHECK(r.blocks[i].stats.measure_diff[j][k].mean == s.blocks[i].stats.measure_diff[j][k].mean);
        CHECK(r.blocks[i].stats.measure_lower[j][k] == s.blocks[i].stats.measure_lower[j][k]);
      }
  }
  CHECK(r.measures == s.measures);
  REQUIRE(r.inputs.size() == s.inputs.size());
  for (std::size_t i = 0; i < r.inputs.size(); ++i) {
    CHECK(r.inputs[i].role == s.inputs[i].role);
    CHECK(r.inputs[i].path == s.inputs[i].path);
    CHECK(r.inputs[i].sha256 == s.inputs[i].sha256);
  }
  CHECK(r.place.host == "node7");
  CHECK(r.place.os == s.place.os);
  CHECK(r.place.started == s.place.started);
  CHECK(r.place.finished == s.place.finished);
  CHECK(r.file_sha256 == sha256_hex(read_text(file)));
  CHECK(format_shard(r) == format_shard(s));
}

TEST_CASE("shard ranges partition the job list", "[shard]") {
  for (std::size_t jobs : {1u, 7u, 18u, 100u}) {
    for (int n = 1; n <= 7; ++n) {
      std::size_t next = 0;
      for (int i = 1; i <= n; ++i) {
        const JobRange r = shard_range(jobs, Shard{i, n});
        CHECK(r.begin == next);
        next = r.end;
      }
      CHECK(next == jobs);
    }
  }
  CHECK_THROWS_WITH(parse_shard("0/3"), Contains("1 <= i <= n"));
  CHECK_THROWS_WITH(parse_shard("4/3"), Contains("got '4/3'"));
  CHECK_THROWS_WITH(parse_shard("x"), Contains("--shard must be i/n"));
  CHECK(parse_shard("2/5").index == 2);
}

TEST_CASE("merge folds shards in job order and refuses mismatches", "[shard]") {
  std::vector<ShardResult> all = {make_shard(3, 3, 10), make_shard(1, 3, 10), make_shard(2, 3, 10)};
  const MergedShards m = merge_shards(all);
  REQUIRE(m.table.rows.size() == 2);
  CHECK(m.table.controllers == std::vector<std::string>{"bhu", "nbhu", "wrong"});
  PointStats expect0(3, 1, 2);
  for (int i : {1, 2, 3})
    for (const auto& b : make_shard(i, 3, 10).blocks)
      if (b.point == 0) expect0.merge(b.stats);
  CHECK(m.table.rows[0].stats.cost[0].mean == expect0.cost[0].mean);
  CHECK(m.table.rows[0].stats.cost[2].n == expect0.cost[2].n);
  CHECK(m.table.rows[0].stats.diff_q[1] == expect0.diff_q[1]);
  CHECK(m.table.rows[0].stats.parts[2][1].stats.mean == expect0.parts[2][1].stats.mean);
  CHECK(m.table.rows[0].stats.parts[0][3].quantiles == expect0.parts[0][3].quantiles);
  CHECK(m.table.rows[0].stats.part_diff[1][0].m2 == expect0.part_diff[1][0].m2);
  CHECK(m.table.measures == std::vector<std::string>{"force_rms", "work"});
  CHECK(m.table.rows[0].stats.measure[1][1].quantiles == expect0.measure[1][1].quantiles);
  CHECK(m.table.rows[0].stats.measure_lower[0][0] == expect0.measure_lower[0][0]);
  CHECK(m.table.rows[1].stats.measure[1][1].stats.n == 0);
  CHECK(format_table_csv(m.table) == [&] {
    Table t = m.table;
    t.rows[0].stats = expect0;
    t.rows[1].stats = m.table.rows[1].stats;
    return format_table_csv(t);
  }());
  CHECK(m.trial_rows.find("0,A,10000,1,1,") == 0);  // shard 1's rows first

  CHECK_THROWS_WITH(merge_shards({make_shard(1, 3, 10), make_shard(3, 3, 10)}), Contains("missing shard(s) 2 of 3"));
  CHECK_THROWS_WITH(merge_shards({make_shard(1, 2, 10), make_shard(2, 2, 10, 0x1234)}),
                    Contains("belongs to a different experiment") && Contains("(they differ in controller.Q)"));
  CHECK_THROWS_WITH(merge_shards({make_shard(1, 2, 10), make_shard(1, 2, 10)}), Contains("given more than once"));
  // Controller names that clash are refused as a run refuses them, whatever wrote the shards.
  std::vector<ShardResult> human = {make_shard(1, 2, 10), make_shard(2, 2, 10)};
  for (auto& s : human) s.controllers[2] = "human";
  try {
    merge_shards(human);
    FAIL("shards with a controller named human were merged");
  } catch (const Error& ex) {
    CHECK(ex.exit_status() == 2);
    CHECK_THAT(ex.what(), Catch::StartsWith("merge: configs/x.yaml: controllers.human: the name gives the file "
                                     "steps/pointPPP_trialTTTTT_human.csv") &&
                              Contains("the human's offsets file"));
  }
}

TEST_CASE("a damaged shard file is refused with its name and line", "[shard]") {
  const auto dir = fresh_dir("shard_bad");
  const auto file = dir / "bad.txt";
  std::string text = format_shard(make_shard(1, 2, 4));
  text.resize(text.size() / 2);
  write_file_atomic(file, text);
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("bad.txt") && Contains("not a valid uampc shard"));
  CHECK_THROWS_WITH(parse_shard_file(dir / "none.txt"), Contains("cannot read shard result"));
  // Any edit is caught by the checksum, and what a correct run cannot write is refused
  // even with a matching checksum.
  const auto with_checksum = [](std::string content) {
    content.resize(content.rfind("sha256 "));
    return content + "sha256 " + sha256_hex(content) + "\n";
  };
  std::string edited = format_shard(make_shard(1, 2, 4));
  edited.replace(edited.find("qsketch1"), 8, "qsketch9");
  write_file_atomic(file, edited);
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("bad.txt") && Contains("checksum does not match"));
  write_file_atomic(file, with_checksum(edited));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("bad.txt:") && Contains("qsketch"));
  // A relabelled shard: its job range is not its part of the job list.
  std::string relabelled = format_shard(make_shard(1, 2, 4));
  relabelled.replace(relabelled.find("shard 1 2"), 9, "shard 2 2");
  write_file_atomic(file, with_checksum(relabelled));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("are not part 2/2 of 4 jobs"));
  // A negative count, a NaN mean, a dropped trial row.
  ShardResult s = make_shard(1, 2, 4);
  s.blocks[0].stats.cost[0].n = -3;
  write_file_atomic(file, format_shard(s));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("inconsistent"));
  s = make_shard(1, 2, 4);
  s.blocks[0].stats.diff[1].mean = std::numeric_limits<double>::quiet_NaN();
  write_file_atomic(file, format_shard(s));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("inconsistent"));
  s = make_shard(1, 2, 4);
  s.trial_rows.erase(s.trial_rows.rfind('0'));
  s.trial_rows.resize(s.trial_rows.rfind('\n') + 1);
  write_file_atomic(file, format_shard(s));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("trial rows for 10 trials"));
  // The parts: a count that is not the block's trial count, a sketch that disagrees with it,
  // a NaN mean of a paired difference, a missing or misnamed part line.
  s = make_shard(1, 2, 4);
  s.blocks[1].stats.parts[2][3].stats.n = 4;
  write_file_atomic(file, format_shard(s));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("bad.txt") && Contains("inconsistent"));
  s = make_shard(1, 2, 4);
  s.blocks[0].stats.parts[0][1].quantiles.add(3.0);
  write_file_atomic(file, format_shard(s));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("inconsistent"));
  s = make_shard(1, 2, 4);
  s.blocks[0].stats.part_diff[1][4].mean = std::numeric_limits<double>::quiet_NaN();
  write_file_atomic(file, format_shard(s));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("inconsistent"));
  // The measures: a count that is neither the block's nor 0, a statistic beside no trials
  // (a measure point 1's plant does not declare), a difference or a count of lower trials
  // that does not fit the trials both controllers have.
  // Edits 4 and 5 are consistent in themselves: a difference of 5 trials where the
  // measure has none, no difference where both controllers have it.
  for (int edit = 0; edit < 6; ++edit) {
    INFO("measure edit " << edit);
    s = make_shard(1, 2, 4);
    REQUIRE(s.blocks[1].point == 1);
    PointStats& st = s.blocks[edit == 1 || edit == 4 ? 1 : 0].stats;
    if (edit == 0) st.measure[0][0].stats.n = 4;
    if (edit == 1) st.measure[2][1].stats.mean = 1.0;
    if (edit == 2) st.measure_diff[0][1].n = 4;
    if (edit == 3) st.measure_lower[1][0] = 6;
    if (edit == 4) st.measure_diff[0][1] = RunningStats{5, 1.0, 0.0};
    if (edit == 5) st.measure_diff[1][0] = RunningStats{}, st.measure_lower[1][0] = 0;
    write_file_atomic(file, format_shard(s));
    CHECK_THROWS_WITH(parse_shard_file(file), Contains("inconsistent"));
  }
  std::string renamed = format_shard(make_shard(1, 2, 4));
  renamed.replace(renamed.find("part effort"), 11, "part efforT");
  write_file_atomic(file, with_checksum(renamed));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("expected part 'effort', got 'efforT'"));
  std::string dropped = format_shard(make_shard(1, 2, 4));
  const auto diff_line = dropped.find("part_diff");
  dropped.erase(diff_line, dropped.find('\n', diff_line) + 1 - diff_line);
  write_file_atomic(file, with_checksum(dropped));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("expected 'part_diff'"));
  // A shard of the previous format (without the parts) is refused with what to do, whatever
  // its checksum says.
  std::string old_format = format_shard(make_shard(1, 2, 4));
  old_format.replace(0, old_format.find('\n'), "uampc-shard 2");
  write_file_atomic(file, with_checksum(old_format));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("bad.txt") && Contains("format 'uampc-shard 2'") &&
                                                Contains("rerun that shard"));
  try {
    parse_shard_file(file);
    FAIL("an old-format shard was read");
  } catch (const Error& ex) {
    CHECK(ex.exit_status() == 2);
  }
  // The last format with an FNV-1a checksum, its checksum line as it wrote it: refused
  // with what changed and what to do.
  std::string fnv = format_shard(make_shard(1, 2, 4));
  fnv.replace(0, fnv.find('\n'), "uampc-shard 5");
  fnv.resize(fnv.rfind("sha256 "));
  fnv += fmt::format("checksum {:016x}\n", fingerprint(fnv));
  write_file_atomic(file, fnv);
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("bad.txt: shard result format 'uampc-shard 5' is not "
                                                     "'uampc-shard 6'") &&
                                                Contains("FNV-1a checksum where this version checks SHA-256") &&
                                                Contains("rerun that shard"));
  // A range that starts right but runs into the next part (its blocks counted to match).
  s = make_shard(1, 2, 4);
  s.range.end += 1;
  s.blocks.push_back(s.blocks.back());
  write_file_atomic(file, format_shard(s));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("jobs 0..3 are not part 1/2 of 4 jobs (0..2)"));
  // A quoted label may hold a line break: a trial row is a CSV record, not a line.
  s = make_shard(1, 2, 4);
  std::string rows;
  for (int i = 0; i < 10; ++i) rows += fmt::format("0,\"x,\"\"y\"\"\nz\",10000,1,{},1.5,2.5,3,1,-0.5\n", i);
  s.trial_rows = rows;
  write_file_atomic(file, format_shard(s));
  CHECK(parse_shard_file(file).trial_rows == rows);
  s.trial_rows = rows.substr(0, rows.rfind("0,\"x"));  // the last record dropped
  write_file_atomic(file, format_shard(s));
  CHECK_THROWS_WITH(parse_shard_file(file), Contains("it holds 9 trial rows for 10 trials"));
}

TEST_CASE("every count in a shard is checked against its block's trial count", "[shard]") {
  // Each edit goes through format_shard, so the checksum matches: only the consistency
  // check can refuse it. Every block, every controller and every part is edited in turn.
  const auto file = fresh_dir("shard_counts") / "s.txt";
  const auto outcome = [&](const ShardResult& s) -> std::string {
    write_file_atomic(file, format_shard(s));
    try {
      parse_shard_file(file);
    } catch (const Error& e) {
      return e.what();
    }
    return "accepted";
  };
  const ShardResult good = make_shard(1, 2, 4);
  REQUIRE(outcome(good) == "accepted");
  REQUIRE(good.blocks.size() == 2);
  const std::int64_t n = good.blocks[0].stats.trials();
  REQUIRE(n == 5);
  int edits = 0;
  const auto refused = [&](const std::string& what, const std::function<void(PointStats&)>& edit) {
    for (std::size_t block = 0; block < good.blocks.size(); ++block) {
      INFO(what << " in block " << block);
      ShardResult s = good;
      edit(s.blocks[block].stats);
      const std::string message = outcome(s);
      CHECK_THAT(message, Contains("s.txt:") && Contains("inconsistent"));
      ++edits;
    }
  };
  const auto accepted = [&](const std::string& what, const std::function<void(PointStats&)>& edit) {
    INFO(what);
    ShardResult s = good;
    for (auto& b : s.blocks) edit(b.stats);
    CHECK(outcome(s) == "accepted");
  };
  for (std::size_t c = 0; c < 3; ++c) {
    for (int d : {-1, 1}) {
      refused(fmt::format("cost[{}].n {:+}", c, d), [&](PointStats& p) { p.cost[c].n += d; });
      refused(fmt::format("limited[{}].n {:+}", c, d), [&](PointStats& p) { p.limited[c].n += d; });
    }
    refused(fmt::format("a value more in cost_q[{}]", c), [&](PointStats& p) { p.cost_q[c].add(90.0); });
    refused(fmt::format("unreachable[{}] = n + 1", c), [&](PointStats& p) { p.unreachable[c] = n + 1; });
    refused(fmt::format("unreachable[{}] = -1", c), [&](PointStats& p) { p.unreachable[c] = -1; });
    for (std::size_t part = 0; part < kPartCount; ++part) {
      for (int d : {-1, 1})
        refused(fmt::format("parts[{}][{}].n {:+}", c, part, d), [&](PointStats& p) { p.parts[c][part].stats.n += d; });
      refused(fmt::format("a value more in parts[{}][{}]'s sketch", c, part),
              [&](PointStats& p) { p.parts[c][part].quantiles.add(0.5); });
    }
  }
  for (std::size_t j = 0; j < 2; ++j) {
    for (int d : {-1, 1}) {
      refused(fmt::format("diff[{}].n {:+}", j, d), [&](PointStats& p) { p.diff[j].n += d; });
      for (std::size_t part = 0; part < kPartCount; ++part)
        refused(fmt::format("part_diff[{}][{}].n {:+}", j, part, d), [&](PointStats& p) { p.part_diff[j][part].n += d; });
    }
    refused(fmt::format("a value more in diff_q[{}]", j), [&](PointStats& p) { p.diff_q[j].add(1.0); });
    refused(fmt::format("wins[{}] = n + 1", j), [&](PointStats& p) { p.wins[j] = n + 1; });
    refused(fmt::format("wins[{}] = -1", j), [&](PointStats& p) { p.wins[j] = -1; });
  }
  CHECK(edits == 2 * (3 * (4 + 3 + kPartCount * 3) + 2 * (2 + 2 * kPartCount + 3)));
  // The bounds themselves are counts a run can write.
  accepted("every trial unreachable and every trial a win", [&](PointStats& p) {
    for (auto& u : p.unreachable) u = n;
    for (auto& w : p.wins) w = n;
  });
  accepted("no trial unreachable and no win", [&](PointStats& p) {
    for (auto& u : p.unreachable) u = 0;
    for (auto& w : p.wins) w = 0;
  });
  // One trial row more or fewer than the blocks' trials.
  ShardResult s = good;
  s.trial_rows += "0,A,10000,1,1,1.5,2.5,3,1,-0.5\n";
  CHECK_THAT(outcome(s), Contains("it holds 11 trial rows for 10 trials"));
  s = good;
  s.trial_rows.resize(s.trial_rows.rfind('\n', s.trial_rows.size() - 2) + 1);
  CHECK_THAT(outcome(s), Contains("it holds 9 trial rows for 10 trials"));
  // Without per-trial rows there is nothing to count.
  s = good;
  s.has_trials = false;
  s.trial_rows.clear();
  CHECK(outcome(s) == "accepted");
}

TEST_CASE("the experiment fingerprint follows what decides the numbers and the files, not where they go", "[shard]") {
  const auto dir = fresh_dir("fingerprint");
  const auto cfg = small_config(dir, 10);
  const auto fp = [&](std::vector<Override> o) { return load_experiment(cfg, o).identity.fingerprint; };
  const auto base = fp({});
  CHECK(fp({{"output.directory", "/elsewhere"}}) == base);
  CHECK(fp({{"output.trials", "true"}}) != base);
  CHECK(fp({{"output.per_step", "true"}}) != base);
  CHECK(fp({{"seed", "12"}}) != base);
  CHECK(fp({{"trials", "2"}}) != base);
  CHECK(fp({{"controller.R", "1.001"}}) != base);
  CHECK(fp({{"human.scale", "2"}}) != base);
  // The trajectory file's contents count, wherever it lies.
  std::filesystem::copy_file(dir / "A.csv", dir / "A2.csv");
  CHECK(fp({{"trajectories", fmt::format("{{A: {}}}", (dir / "A2.csv").string())}}) == base);
  std::string text = read_text(dir / "A2.csv");
  text.replace(text.rfind('0'), 1, "1");
  write_text(dir / "A2.csv", text);
  CHECK(fp({{"trajectories", fmt::format("{{A: {}}}", (dir / "A2.csv").string())}}) != base);
}

// ---------------------------------------------------------------------------------------
// Every kind of the registry

TEST_CASE("every controller kind with its defaults runs, resets and repeats bit for bit", "[controllers]") {
  const World w = world(40);
  ControllerContext c;
  c.weights = w.loop.score;
  c.model.mu = Vec3(0.0052, 0.0047, 0.0021);
  c.model.sigma = Vec3(0.014 * 0.014, 0.025 * 0.025, 0.01 * 0.01).asDiagonal();
  for (const auto& kind : controller_kinds()) {
    INFO("kind " << kind.kind);
    const auto ctrl = make_controller(spec_with_defaults(kind, "x"), c);
    CHECK(ctrl->name() == "x");
    Trace a, b;
    const double first = simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop, *ctrl, &a);
    const double again = simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop, *ctrl, &b);
    CHECK(std::isfinite(first));
    CHECK(first == again);  // reset() forgets everything a trial taught it
    // It tracks: far better than doing nothing.
    Idle idle;
    CHECK(first < 0.5 * simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop, idle));
  }
}

TEST_CASE("trial t of every point replays the human drawn from derive_seed(seed, t)", "[runner]") {
  const auto dir = fresh_dir("runner_seed");
  const Experiment e = load_experiment(small_config(dir, 15), {{"trials", "70"}});
  RunOptions o;
  o.trials = true;
  TrialRows rows;
  run_experiment(e, o, &rows);
  REQUIRE(rows.rows.size() == 70);
  const auto points = prepare_points(e);
  const HumanSettings& hs = e.grid[0].settings.human;
  for (int t : {0, 1, 63, 64, 65, 69}) {
    const HumanPath h = sample_human(hs.process, hs.mu, hs.sigma(), 15, derive_seed(e.seed, static_cast<std::uint64_t>(t)));
    const auto controllers = make_controllers(points[0]);
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      const double direct = simulate(points[0].robot, *make_plant(points[0]), e.grid[0].settings.initial, points[0].nominal, h, points[0].loop,
                                     *controllers[c]);
      CHECK(rows.rows[static_cast<std::size_t>(t)].cost[c] == direct);
    }
  }
  CHECK(rows.rows[0].cost[0] != rows.rows[64].cost[0]);  // a new block is not the first one again
}

TEST_CASE("CSV cells with a comma, quote or line break are quoted as RFC 4180 says", "[report]") {
  Table t = three_controller_table();
  t.rows[0].labels = {"A,1", "say \"x\"", "[0, 0, 0]"};
  const std::string csv = format_table_csv(t);
  const std::string row = csv.substr(csv.find('\n') + 1);
  CHECK(row.rfind("\"A,1\",\"say \"\"x\"\"\",\"[0, 0, 0]\",2,", 0) == 0);
  CHECK(format_trial_row(t, TrialCosts{0, 1, {1.0, 2.0, 3.0}, {}}).rfind("0,\"A,1\",", 0) == 0);
}

// ---------------------------------------------------------------------------------------
// ua_mpc_box in the closed loop

namespace {

ControllerSpec box_spec(const std::string& name, bool model_belief, double margin = 0.02) {
  ControllerSpec spec = spec_with_defaults(*find_controller_kind("ua_mpc_box"), name);
  for (auto& [k, v] : spec.params) {
    if (k == "belief" && !model_belief) v = BeliefSpec{BeliefSpec::Source::none, {}};
    if (k == "margin") v = margin;
  }
  return spec;
}

ControllerContext fetch_context(const World& w) {
  ControllerContext c;
  c.weights = w.loop.score;
  c.model.mu = Vec3(0.0052, 0.0047, 0.0021);
  c.model.sigma = Vec3(0.014 * 0.014, 0.025 * 0.025, 0.01 * 0.01).asDiagonal();
  c.limits = w.robot.limits();
  return c;
}

}  // namespace

TEST_CASE("ua_mpc_box is the ua-DARE when no limit binds, and Sigma never moves its control", "[controllers]") {
  const World w = world(60);
  ControllerContext c = fetch_context(w);
  // Without limits the constrained MPC is the ua-DARE bit for bit, trace and cost.
  ControllerContext free = c;
  free.limits = PlantLimits{};
  ControllerSpec dare = spec_with_defaults(*find_controller_kind("ua_dare"), "d");
  Trace a_t, b_t;
  auto& a = a_t.steps;
  auto& b = b_t.steps;
  const double cd = simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop,
                             *make_controller(dare, free), &a_t);
  const double cb = simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop,
                             *make_controller(box_spec("b", true), free), &b_t);
  CHECK(cd == cb);
  for (std::size_t i = 0; i < a.size(); ++i) CHECK(a[i].u == b[i].u);
  // With the Fetch's limits, under a plant that enforces them: a belief with another Sigma
  // (same mu) gives the same inputs bit for bit.
  LoopSettings loop = w.loop;
  ControllerContext other = c;
  other.model.sigma *= 9.0;
  Trace s1_t, s9_t;
  auto& s1 = s1_t.steps;
  auto& s9 = s9_t.steps;
  simulate(w.robot, *kinematic(w.robot, true), default_initial_state(), w.nominal, w.human, loop, *make_controller(box_spec("b", true), c), &s1_t);
  simulate(w.robot, *kinematic(w.robot, true), default_initial_state(), w.nominal, w.human, loop, *make_controller(box_spec("b", true), other), &s9_t);
  for (std::size_t i = 0; i < s1.size(); ++i) CHECK(s1[i].u == s9[i].u);
}

TEST_CASE("ua_mpc_box keeps every input and joint within the limits it plans for", "[controllers]") {
  World w = world(200);
  // A human drifting fast enough upwards that the arm runs into its limits.
  w.human = sample_human(HumanProcess::random_walk, Vec3(0.004, 0.0, 0.02), Mat3::Identity() * 1e-6, 200, 9);
  const ControllerContext c = fetch_context(w);
  LoopSettings loop = w.loop;
  const double margin = 0.05;
  auto box = make_controller(box_spec("b", true, margin), c);
  Trace trace_t;
  auto& trace = trace_t.steps;
  TrialOutcome outcome;
  simulate(w.robot, *kinematic(w.robot, true), default_initial_state(), w.nominal, w.human, loop, *box, &trace_t, &outcome);
  // Its own plan never asks for more than the plant can do: the plant clips nothing.
  CHECK(outcome.limited_steps == 0);
  const PlantLimits& l = w.robot.limits();
  RobotState x = default_initial_state();
  bool some_joint_near_limit = false;
  for (const auto& r : trace) {
    for (int i = 0; i < kInput; ++i) CHECK(std::abs(r.u[i]) <= l.max_input[i] * (1 + 1e-12));
    x = w.robot.step(x, r.u, w.loop.tau);
    for (int j = 0; j < kArm; ++j) {
      if (!l.limited[static_cast<std::size_t>(j)]) continue;
      CHECK(x.theta[1 + j] >= l.lower[j] + margin - 1e-9);
      CHECK(x.theta[1 + j] <= l.upper[j] - margin + 1e-9);
      some_joint_near_limit |= x.theta[1 + j] > l.upper[j] - margin - 1e-3 || x.theta[1 + j] < l.lower[j] + margin + 1e-3;
    }
  }
  CHECK(some_joint_near_limit);  // the case does exercise a position constraint
  // The same human with the unconstrained ua-DARE under the enforcing plant hits the limits.
  auto dare = make_controller(spec_with_defaults(*find_controller_kind("ua_dare"), "d"), c);
  TrialOutcome clipped;
  simulate(w.robot, *kinematic(w.robot, true), default_initial_state(), w.nominal, w.human, loop, *dare, nullptr, &clipped);
  CHECK(clipped.limited_steps > 0);
}

TEST_CASE("the closed loop advances the plant by the executed input and scores that input", "[loop][plant]") {
  World w = world(200);
  // A human drifting fast enough upwards that the unconstrained ua-DARE runs into the limits.
  w.human = sample_human(HumanProcess::random_walk, Vec3(0.004, 0.0, 0.02), Mat3::Identity() * 1e-6, 200, 9);
  const ControllerContext c = fetch_context(w);
  auto dare = make_controller(spec_with_defaults(*find_controller_kind("ua_dare"), "d"), c);
  const auto plant = kinematic(w.robot, true);
  Trace recorded;
  const auto& trace = recorded.steps;
  TrialOutcome outcome;
  const double total = simulate(w.robot, *plant, default_initial_state(), w.nominal, w.human, w.loop, *dare,
                                &recorded, &outcome);
  REQUIRE(outcome.limited_steps > 0);
  // The plant ends where the recorded (executed) inputs take the robot, and every one of
  // them is within the limits: the trace and the cost hold the executed input.
  CHECK(plant->state().theta != default_initial_state().theta);
  const PlantLimits& l = w.robot.limits();
  RobotState x = default_initial_state();
  double effort = 0.0;
  for (const auto& r : trace) {
    for (int i = 0; i < kInput; ++i) CHECK(std::abs(r.u[i]) <= l.max_input[i] * (1 + 1e-12));
    VecU again;
    x = w.robot.step_within_limits(x, r.u, w.loop.tau, again);
    CHECK(again == r.u);  // executed inputs execute unchanged
    CHECK(pose_difference(w.robot.pose(x), r.pose).cwiseAbs().maxCoeff() < 1e-12);
    effort += r.u.dot(w.loop.score.R * r.u);
  }
  CHECK(x.theta == plant->state().theta);
  CHECK(outcome.effort == Approx(effort).epsilon(1e-12));
  CHECK(total == outcome.cost);
  // A second run on the same plant starts again from the initial state: the same bits.
  Trace again;
  CHECK(simulate(w.robot, *plant, default_initial_state(), w.nominal, w.human, w.loop, *dare, &again) == total);
  for (std::size_t i = 0; i < trace.size(); ++i) CHECK(again.steps[i].u == trace[i].u);
}

TEST_CASE("robot.plant is kinematic by default, shown in the resolved dump, and an unknown kind is exit 2", "[config][plant]") {
  const auto dir = fresh_dir("plant_key");
  const Experiment e = load_experiment(small_config(dir, 5));
  CHECK(e.grid[0].settings.robot.plant == "kinematic");
  CHECK_THAT(describe_experiment(e), Contains("  plant: kinematic  # default\n"));
  try {
    load_experiment(small_config(dir, 5), {{"robot.plant", "bullet"}});
    FAIL("an unknown plant kind was accepted");
  } catch (const Error& ex) {
    CHECK(ex.exit_status() == 2);
    CHECK_THAT(std::string(ex.what()), Contains("robot.plant must be one of kinematic | mujoco, got bullet"));
  }
}

TEST_CASE("robot.mujoco: defaults, and bad values are exit 2 naming the key or the file", "[config][plant][mujoco]") {
  const auto dir = fresh_dir("mujoco_keys");
  const auto cfg = small_config(dir, 5);
  const Experiment e = load_experiment(cfg, {{"robot.plant", "mujoco"}});
  const MujocoSpec& m = e.grid[0].settings.robot.mujoco;
  CHECK(m.model.filename() == "fetch_mujoco.xml");
  CHECK(m.timestep == 0.002);
  CHECK(m.servo_gain == 1.0);
  CHECK(m.gravity);
  CHECK(m.coupling == "none");
  CHECK_THAT(describe_experiment(e), Contains("    timestep: 0.002  # default\n") && Contains("    gravity: true  # default\n"));
  auto refused = [&](std::vector<Override> overrides, const std::string& want) {
    INFO("expected: " << want);
    try {
      load_experiment(cfg, overrides);
      FAIL("accepted");
    } catch (const Error& ex) {
      CHECK(ex.exit_status() == 2);
      CHECK_THAT(std::string(ex.what()), Contains(want));
    }
  };
  refused({{"robot.plant", "mujoco"}, {"robot.mujoco.timestep", "0.003"}},
          "robot.mujoco.timestep = 0.003 s must divide simulation.tau = 0.1 s into a whole number of physics steps");
  refused({{"robot.plant", "mujoco"}, {"robot.mujoco.timestep", "0"}}, "robot.mujoco.timestep must be a number > 0");
  refused({{"robot.plant", "mujoco"}, {"robot.mujoco.servo_gain", "-1"}}, "robot.mujoco.servo_gain must be a number > 0");
  refused({{"robot.plant", "mujoco"}, {"robot.mujoco.gravity", "maybe"}}, "robot.mujoco.gravity must be true or false");
  refused({{"robot.plant", "mujoco"}, {"robot.mujoco.coupling", "glue"}}, "robot.mujoco.coupling must be one of none | spring");
  refused({{"robot.plant", "mujoco"}, {"robot.mujoco.stiffness", "100"}},
          "robot.mujoco.stiffness is the spring of robot.mujoco.coupling: spring, which no grid point uses");
  refused({{"robot.plant", "mujoco"}, {"robot.mujoco.model", (dir / "absent.xml").string()}},
          "robot.mujoco.model: file not found: " + (dir / "absent.xml").string());
  std::ofstream(dir / "bad.xml") << "<mujoco><worldbody><body><joint type=\"hinge\"/></body></worldbody></mujoco>";
  refused({{"robot.plant", "mujoco"}, {"robot.mujoco.model", (dir / "bad.xml").string()}},
          "robot.mujoco.model: " + (dir / "bad.xml").string() + ": MuJoCo: ");
  // A key of the mujoco plant where no grid point steps it would be ignored: refused.
  refused({{"robot.mujoco.timestep", "0.001"}}, "robot.mujoco.timestep configures the mujoco plant, which no grid point uses");
  // At its default (as the resolved dump writes it) it changes nothing and loads.
  CHECK(load_experiment(cfg, {{"robot.mujoco.timestep", "0.002"}, {"robot.mujoco.stiffness", "300"}})
            .grid[0]
            .settings.robot.plant == "kinematic");
  // A sweep over tau checks every point.
  refused({{"robot.plant", "mujoco"}, {"sweep", "{simulation.tau: [0.1, 0.0501]}"}}, "simulation.tau = 0.0501 s");
}

TEST_CASE("a margin that leaves a joint no range is refused with the key named", "[controllers]") {
  const World w = world(1);
  CHECK_THROWS_WITH(make_controller(box_spec("box", true, 1.5), fetch_context(w)),
                    Contains("controllers.box.margin: 1.5 leaves no range for arm joint") &&
                        Contains("less than half the joint's range"));
}

// ---------------------------------------------------------------------------------------
// Choosing the arm's pose (controllers/pose.hpp)

using uampc::testing::with_params;

TEST_CASE("pose score none is today's controller bit for bit, and its files keep their columns", "[controllers][pose]") {
  const World w = world(60);
  const ControllerContext c = fetch_context(w);
  LoopSettings loop = w.loop;
  for (const char* kind : {"ua_dare", "ua_mpc_box"}) {
    INFO("kind " << kind);
    const ControllerSpec plain = spec_with_defaults(*find_controller_kind(kind), "p");
    const ControllerSpec none = with_params(plain, {{"pose.score", std::string("none")},
                                                    {"pose.every", 3LL},
                                                    {"pose.candidates", 7LL},
                                                    {"pose.reach", 0.9},
                                                    {"pose.gain", 5.0}});
    Trace a_t, b_t;
    auto& a = a_t.steps;
    auto& b = b_t.steps;
    TrialOutcome oa, ob;
    const double ca = simulate(w.robot, *kinematic(w.robot, true), default_initial_state(), w.nominal, w.human, loop, *make_controller(plain, c), &a_t, &oa);
    const double cb = simulate(w.robot, *kinematic(w.robot, true), default_initial_state(), w.nominal, w.human, loop, *make_controller(none, c), &b_t, &ob);
    CHECK(ca == cb);
    CHECK(oa.tracking == ob.tracking);
    CHECK(oa.effort == ob.effort);
    for (std::size_t i = 0; i < a.size(); ++i) CHECK(a[i].u == b[i].u);
    CHECK(b_t.columns.empty());
    CHECK(format_steps_csv(a_t) == format_steps_csv(b_t));
    CHECK_THAT(format_steps_csv(b_t).substr(0, format_steps_csv(b_t).find('\n')), EndsWith(",stage_effort"));
  }
}

TEST_CASE("a pose-choosing MPC records its choice, moves through the null space and repeats bit for bit",
          "[controllers][pose]") {
  const World w = world(40);
  const ControllerContext c = fetch_context(w);
  for (const char* kind : {"ua_dare", "ua_mpc_box"}) {
    for (const char* score : {"predicted_cost", "manipulability"}) {
      INFO("kind " << kind << ", score " << score);
      const ControllerSpec plain = spec_with_defaults(*find_controller_kind(kind), "p");
      const ControllerSpec pose = with_params(plain, {{"pose.score", std::string(score)}, {"pose.transition", 0.0}});
      const auto ctrl = make_controller(pose, c);
      Trace a, b, p;
      const double first = simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop, *ctrl, &a);
      const double again = simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop, *ctrl, &b);
      const double today = simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop,
                                    *make_controller(plain, c), &p);
      CHECK(first == again);
      for (std::size_t i = 0; i < a.steps.size(); ++i) CHECK(a.steps[i].u == b.steps[i].u);
      CHECK(a.values == b.values);
      // Every row carries the choice in force; a new choice only every 5 steps.
      REQUIRE(a.column("pose_candidate") == 0);
      REQUIRE(a.column("pose_score") == 1);
      bool moved = false;
      for (std::size_t i = 0; i < a.steps.size(); ++i) {
        const double candidate = a.value(i, "pose_candidate"), chosen_score = a.value(i, "pose_score");
        CHECK(candidate >= 0);
        CHECK(candidate <= 16);
        CHECK(candidate == std::floor(candidate));
        CHECK(std::isfinite(chosen_score));
        if (i % 5 != 0) {
          CHECK(candidate == a.value(i - 1, "pose_candidate"));
          CHECK(chosen_score == a.value(i - 1, "pose_score"));
        }
        moved |= candidate > 0;
      }
      CHECK(moved);
      // The arm took another route than today's while the end effector kept tracking.
      CHECK(a.steps.back().u != p.steps.back().u);
      CHECK(first < 1.5 * today);
      const std::string csv = format_steps_csv(a);
      CHECK_THAT(csv.substr(0, csv.find('\n')), EndsWith(",stage_effort,pose_candidate,pose_score"));
    }
  }
}

TEST_CASE("each pose parameter reaches the setting it names", "[controllers][pose]") {
  // The controller built from the spec against HorizonParts built from PoseSettings filled
  // by hand, step by step on the same states: every value is off its default and apart
  // from the others, and each one moves the choice or the drive, so a parameter read into
  // another member (or not read) changes a bit of the plan or its diagnostics. The table
  // is the one of every MPC kind (horizon_tail); ua_dare shows it without an input clip.
  const World w = world(12);
  const ControllerContext c = fetch_context(w);
  {
    const ControllerSpec plain = spec_with_defaults(*find_controller_kind("ua_dare"), "p");
    const ControllerSpec pose = with_params(plain, {{"pose.score", std::string("predicted_cost")},
                                                    {"pose.every", 3LL},
                                                    {"pose.candidates", 7LL},
                                                    {"pose.reach", 0.35},
                                                    {"pose.transition", 0.25},
                                                    {"pose.gain", 1.7}});
    HorizonSettings hs;
    hs.pose.score = PoseScore::predicted_cost;
    hs.pose.every = 3;
    hs.pose.candidates = 7;
    hs.pose.reach = 0.35;
    hs.pose.transition = 0.25;
    hs.pose.gain = 1.7;
    const auto chooser = make_controller(pose, c);
    const auto today = make_controller(plain, c);
    HorizonParts parts(hs, c);
    RobotState x = default_initial_state();
    std::vector<Vec3> history;
    std::set<double> scores;
    for (int t = 0; t < 10; ++t) {
      INFO("step " << t);
      Vec6 s;
      Mat6U J;
      w.robot.pose_and_jacobian(x, s, J);
      history.push_back(w.human.h[static_cast<std::size_t>(t)]);
      const Vec6 e = pose_difference(s, held(w, t));
      const Observation o{t, 0.1, x, s, J, history.back(), std::span<const Vec3>(history), w.nominal, e, &w.robot};
      Plan with, reference;
      std::array<double, 2> got{};
      std::array<double, 8> want{};  // room for every diagnostic finish() may write
      want.fill(-1.0);
      chooser->plan(o, with, got);
      today->plan(o, reference, {});
      parts.prepare(o);
      parts.finish(o, reference.cost, reference, want);
      CHECK(with.first() == reference.first());
      CHECK(got[0] == want[0]);
      CHECK(got[1] == want[1]);
      CHECK(want[2] == -1.0);  // no belief columns
      scores.insert(got[1]);
      x = w.robot.step(x, with.first(), 0.1);
    }
    CHECK(scores.size() == 4);  // decisions at t = 0, 3, 6, 9
  }
}

TEST_CASE("the null-space drive leaves the end effector unmoved to first order", "[controllers][pose]") {
  const World w = world(10);
  const ControllerContext c = fetch_context(w);
  const ControllerSpec plain = spec_with_defaults(*find_controller_kind("ua_dare"), "p");
  const ControllerSpec pose = with_params(plain, {{"pose.score", std::string("manipulability")}, {"pose.reach", 0.4}});
  const RobotState x = default_initial_state();
  Vec6 s;
  Mat6U J;
  w.robot.pose_and_jacobian(x, s, J);
  const Vec6 e = pose_difference(s, held(w, 0));
  const std::vector<Vec3> history = {w.human.h[0]};
  const Observation o{0, 0.1, x, s, J, w.human.h[0], std::span<const Vec3>(history), w.nominal, e, &w.robot};
  Plan with, without;
  std::array<double, 2> choice{};
  const auto chooser = make_controller(pose, c);
  REQUIRE(chooser->diagnostics().size() == 2);
  chooser->plan(o, with, choice);
  make_controller(plain, c)->plan(o, without, {});
  REQUIRE(choice[0] > 0);
  const Vec9 drive = with.first() - without.first();
  REQUIRE(drive.norm() > 1e-3);
  CHECK((J * drive).norm() < 1e-12 * drive.norm());
  // Scaling the step by eps: the end effector with and without the drive differs by
  // O(eps^2), so halving eps quarters the difference.
  auto gap = [&](double eps) {
    return pose_difference(w.robot.pose(w.robot.step(x, eps * with.first(), 0.1)),
                           w.robot.pose(w.robot.step(x, eps * without.first(), 0.1)))
        .norm();
  };
  CHECK(gap(0.02) / gap(0.01) == Approx(4.0).epsilon(0.1));
  CHECK(gap(0.01) / gap(0.005) == Approx(4.0).epsilon(0.05));
}

TEST_CASE("the pose parameter is a map whose keys and values are checked, with the key named", "[controllers][pose]") {
  const auto dir = fresh_dir("pose_config");
  auto load = [&](const std::string& pose) {
    return load_experiment(small_config(dir, 5, "controllers: {b: {kind: ua_dare, pose: " + pose + "}}"));
  };
  const Experiment e = load("{score: predicted_cost, every: 4, candidates: 8, reach: 0.1, transition: 2, gain: 0.5}");
  const ControllerSpec& spec = e.grid.front().settings.controllers.front();
  CHECK(spec.get<std::string>("pose.score") == "predicted_cost");
  CHECK(spec.get<long long>("pose.every") == 4);
  CHECK(spec.get<long long>("pose.candidates") == 8);
  CHECK(spec.get<double>("pose.reach") == 0.1);
  CHECK(spec.get<double>("pose.transition") == 2.0);
  CHECK(spec.get<double>("pose.gain") == 0.5);
  // A key of the group is a sweep axis like any parameter.
  const Experiment swept = load_experiment(small_config(
      dir, 5, "controllers: {b: {kind: ua_dare, pose: {score: manipulability}}}\nsweep: {controllers.b.pose.every: [3, 7]}"));
  REQUIRE(swept.grid.size() == 2);
  CHECK(swept.grid[0].settings.controllers.front().get<long long>("pose.every") == 3);
  CHECK(swept.grid[1].settings.controllers.front().get<long long>("pose.every") == 7);
  CHECK(swept.grid[1].settings.controllers.front().get<std::string>("pose.score") == "manipulability");
  CHECK_THROWS_WITH(load("{evrey: 5}"), Contains("unknown key 'controllers.b.pose.evrey'") &&
                                           Contains("did you mean 'controllers.b.pose.every'"));
  CHECK_THROWS_WITH(load("5"), Contains("controllers.b.pose must be a map {score, every, candidates, reach, "
                                        "transition, gain}, got 5"));
  CHECK_THROWS_WITH(load("{every: 0}"), Contains("controllers.b.pose.every must be an integer between 1 and 100000"));
  CHECK_THROWS_WITH(load("{candidates: 65}"), Contains("controllers.b.pose.candidates must be an integer between 1 and 64"));
  CHECK_THROWS_WITH(load("{score: best}"), Contains("controllers.b.pose.score") && Contains("predicted_cost"));
  try {
    load("{reach: -1}");
    FAIL("a negative reach was accepted");
  } catch (const Error& ex) {
    CHECK(ex.exit_status() == 2);
    CHECK_THAT(std::string(ex.what()), Contains("controllers.b.pose.reach must be a number between 0 and 2"));
  }
}

// ---------------------------------------------------------------------------------------
// The output directory as one unit

namespace {

int usage_status(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.exit_status();
  }
  return 0;
}

std::vector<std::string> names_in(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir))
    names.push_back(std::filesystem::relative(entry.path(), dir).string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

TEST_CASE("a run into a used output directory replaces it, keeping only its shards", "[unit]") {
  const auto dir = fresh_dir("unit_replace");
  const auto out = dir / "out";
  std::filesystem::create_directories(out / "steps");
  std::filesystem::create_directories(out / "shards");
  write_text(out / "manifest.yaml", "format: uampc-output 1\n");
  write_text(out / "table.csv", "old\n");
  write_text(out / "trials.csv", "old\n");
  write_text(out / "steps" / "point000_trial00000_bhu.csv", "old\n");
  write_text(out / "shards" / "shard-0001-of-0002.txt", "shard\n");
  {
    OutputDirectory unit(out, OutputDirectory::Mode::replace);
    CHECK(unit.dir() != out);
    CHECK(unit.dir().parent_path() == std::filesystem::absolute(dir).lexically_normal());
    write_file_atomic(unit.dir() / "table.csv", "new\n");
    write_file_atomic(unit.dir() / "manifest.yaml", "command: run\n");
    CHECK(read_text(out / "table.csv") == "old\n");  // nothing visible before publish()
    unit.publish();
  }
  CHECK(read_text(out / "table.csv") == "new\n");
  CHECK(names_in(out) ==
        std::vector<std::string>{"manifest.yaml", "shards", "shards/shard-0001-of-0002.txt", "table.csv"});
  // Beside it only its lock file, which stays.
  CHECK(names_in(dir) == std::vector<std::string>{".out.lock", "out", "out/manifest.yaml", "out/shards",
                                                  "out/shards/shard-0001-of-0002.txt", "out/table.csv"});
}

TEST_CASE("without an atomic exchange the output is replaced by two renames, or left as it was", "[unit]") {
  const auto dir = fresh_dir("unit_renames");
  std::filesystem::create_directories(dir / "out");
  std::filesystem::create_directories(dir / "fresh");
  write_text(dir / "out" / "table.csv", "old\n");
  write_text(dir / "fresh" / "table.csv", "new\n");
  replace_by_renames(dir / "fresh", dir / "out", "out");
  CHECK(read_text(dir / "out" / "table.csv") == "new\n");
  CHECK(names_in(dir) == std::vector<std::string>{"out", "out/table.csv"});  // the old one is gone
  // When the new directory cannot be moved in, the old one stays where it was.
  CHECK_THROWS_WITH(replace_by_renames(dir / "missing", dir / "out", "out"), Contains("cannot replace out"));
  CHECK(read_text(dir / "out" / "table.csv") == "new\n");
  CHECK(names_in(dir) == std::vector<std::string>{"out", "out/table.csv"});
}

TEST_CASE("an output directory that is not a uampc output is never replaced", "[unit]") {
  const auto dir = fresh_dir("unit_foreign");
  std::filesystem::create_directories(dir / "mine");
  write_text(dir / "mine" / "thesis.tex", "keep\n");
  CHECK(usage_status([&] { OutputDirectory unit(dir / "mine", OutputDirectory::Mode::replace); }) == 2);
  CHECK_THROWS_WITH(OutputDirectory(dir / "mine", OutputDirectory::Mode::replace),
                    Contains("mine") && Contains("not a uampc output"));
  CHECK(names_in(dir) == std::vector<std::string>{"mine", "mine/thesis.tex"});
  // An empty directory, or none, is fine.
  std::filesystem::create_directories(dir / "empty");
  { OutputDirectory unit(dir / "empty", OutputDirectory::Mode::replace); unit.publish(); }
  { OutputDirectory unit(dir / "new", OutputDirectory::Mode::replace); unit.publish(); }
  CHECK(std::filesystem::is_directory(dir / "new"));
}

TEST_CASE("a uampc output is known by its manifest and by every entry being one uampc writes", "[unit]") {
  const auto dir = fresh_dir("unit_known");
  const auto manifest = dir / "m.yaml";
  const auto known = [&](const std::string& text) {
    write_text(manifest, text);
    return is_uampc_manifest(manifest);
  };
  // The marker, and the manifests of versions before it (all four of their parts needed).
  const std::string uampc = "uampc: {version: 0.9.0, git_revision: abc}\n", command = "command: merge\n",
                    resolved = "resolved_config: |\n  seed: 1\n", before = uampc + command + resolved;
  Table layout;
  layout.controllers = {"a", "b"};
  RunInfo run;
  run.command = "run";
  CHECK(known(format_manifest(layout, run)));
  // The outputs, read back line by line as yaml-cpp wrote them, names that need quotes too.
  const std::vector<FileDigest> digests = {{"steps/a: b.csv", sha256_hex("1")}, {"#x", sha256_hex("2")},
                                           {"table.csv", sha256_hex("3")}, {"'q'", sha256_hex("4")}};
  const std::string with_outputs = format_manifest(layout, run, digests);
  CHECK(known(with_outputs));
  const ManifestText split = split_manifest(with_outputs);
  REQUIRE(split.has_outputs);
  CHECK(YAML::Load(split.head)["format"].as<std::string>() == "uampc-output 2");
  const auto listed = manifest_outputs(split, "m.yaml");
  REQUIRE(listed.size() == digests.size());
  for (std::size_t i = 0; i < listed.size(); ++i) {
    CHECK(listed[i].first == digests[i].name);
    CHECK(listed[i].second == digests[i].sha256);
  }
  CHECK(YAML::Load(with_outputs)["outputs"]["steps/a: b.csv"].as<std::string>() == sha256_hex("1"));
  CHECK_FALSE(split_manifest(format_manifest(layout, run)).outputs.size());
  CHECK(split_manifest(format_manifest(layout, run)).has_outputs);
  ManifestText odd = split;
  odd.outputs.push_back("  table.csv: {a: b}");
  CHECK_THROWS_WITH(manifest_outputs(odd, "m.yaml"), Contains("m.yaml:") && Contains("expected '  NAME: SHA256'"));
  CHECK(known("format: uampc-output 2\n"));
  CHECK(known(before));
  CHECK_FALSE(known("format: uampc-output\n" + before));
  CHECK_FALSE(known("format: uampc-output 1x\n"));
  CHECK_FALSE(known("format: thesis 1\n" + before));
  for (const std::string& part : {uampc, command, resolved}) {
    std::string without = before;
    without.erase(without.find(part), part.size());
    CHECK_FALSE(known(without));
  }
  CHECK_FALSE(known("uampc: {version: 0.9.0}\ncommand: run\nresolved_config: x\n"));
  CHECK_FALSE(known("uampc: {version: 0.9.0, git_revision: abc}\ncommand: estimate\nresolved_config: x\n"));
  CHECK_FALSE(known("[format, uampc-output 1]\n"));
  CHECK_FALSE(known("format: [uampc-output 1\n"));
  CHECK_FALSE(is_uampc_manifest(dir / "none.yaml"));

  // Everything a run, a merge, a shard or a dead process's temporary leaves is uampc's.
  const auto out = dir / "out";
  std::filesystem::create_directories(out / "steps");
  std::filesystem::create_directories(out / "shards");
  std::filesystem::create_directories(out / "logs");
  for (const auto f : kOutputFiles) write_text(out / f, "x\n");
  for (const char* f : {"table1.png", "distributions.png", "fig3_A.png"}) write_text(out / f, "x\n");
  write_text(out / "manifest.yaml", before);
  write_text(out / ".table.csv.tmp.99999999.0", "x\n");
  write_text(out / ".probe.tmp.99999999.1", "");
  write_text(out / "steps" / "point000_trial00000_bhu.csv", "x\n");
  write_text(out / "steps" / "point1234_trial123456_x_2.csv", "x\n");
  write_text(out / "steps" / ".point000_trial00001_human.csv.tmp.99999999.2", "x\n");
  write_text(out / "shards" / "anything", "x\n");
  write_text(out / "logs" / "job-1.err", "x\n");
  CHECK(foreign_entries(out).empty());
  CHECK(foreign_entries(dir / "none").empty());
  // Anything else is not, nor are uampc's names in the wrong place or of the wrong kind.
  for (const std::string name :
       {"steps/point000_trial00000_.csv", "steps/point_trial00000_bhu.csv", "steps/point000_trial00000_1x.csv",
        "steps/point000_trial00000_bhu.txt", "steps/table.csv", ".notes.txt.tmp.99999999.0", ".table.csv.tmp.x.0",
        "point000_trial00000_bhu.csv", "fig3_.png", "fig4_A.png", "steps/fig3_A.png"}) {
    write_text(out / name, "x\n");
    CHECK(foreign_entries(out) == std::vector<std::string>{name});
    std::filesystem::remove(out / name);
  }
  std::filesystem::remove_all(out / "logs");
  write_text(out / "logs", "x\n");
  std::filesystem::remove(out / "table.csv");
  std::filesystem::create_symlink("trials.csv", out / "table.csv");
  CHECK(foreign_entries(out) == std::vector<std::string>{"logs", "table.csv"});
  std::filesystem::remove(out / "logs");
  std::filesystem::remove(out / "table.csv");
  write_text(out / "table.csv", "x\n");
  // Beside a manifest uampc did not write, its own file names are not its either.
  write_text(out / "manifest.yaml", "title: mine\n");
  const auto unmarked = foreign_entries(out);
  REQUIRE(unmarked.size() == std::size(kOutputFiles) + 3);
  CHECK(unmarked.front() == "comparison.csv (beside no uampc manifest.yaml)");

  // Files added while a run computes are found before the target is replaced.
  write_text(out / "manifest.yaml", before);
  OutputDirectory unit(out, OutputDirectory::Mode::replace);
  write_text(out / "notes.txt", "keep\n");
  CHECK(usage_status([&] { unit.publish(); }) == 1);
  CHECK_THROWS_WITH(unit.publish(), Contains("holds what uampc did not write (notes.txt)") &&
                                        Contains("the new outputs were not published"));
  CHECK(read_text(out / "notes.txt") == "keep\n");
  CHECK(read_text(out / "manifest.yaml") == before);
}

TEST_CASE("an unpublished output leaves only its lock file, and a second run is locked out", "[unit]") {
  const auto dir = fresh_dir("unit_lock");
  {
    OutputDirectory unit(dir / "out", OutputDirectory::Mode::replace);
    write_file_atomic(unit.dir() / "steps" / "x.csv", "x\n");
    CHECK(usage_status([&] { OutputDirectory other(dir / "out", OutputDirectory::Mode::replace); }) == 1);
    CHECK_THROWS_WITH(OutputDirectory(dir / "out", OutputDirectory::Mode::shared),
                      Contains("out") && Contains("in use by another uampc run"));
    // Not published (a failure, an interrupt): the staging directory goes; the lock file
    // beside the directory stays (see OutputDirectory::release_lock).
  }
  CHECK(names_in(dir) == std::vector<std::string>{".out.lock"});
  {
    OutputDirectory a(dir / "out", OutputDirectory::Mode::shared);
    OutputDirectory b(dir / "out", OutputDirectory::Mode::shared);  // parallel shards
    CHECK(usage_status([&] { OutputDirectory c(dir / "out", OutputDirectory::Mode::replace); }) == 1);
  }
  CHECK(names_in(dir) == std::vector<std::string>{".out.lock", "out"});
}

TEST_CASE("the temporaries of dead processes are removed by the next run", "[unit]") {
  const auto dir = fresh_dir("unit_stale");
  const auto out = dir / "out";
  std::filesystem::create_directories(out / "shards");
  write_text(out / "manifest.yaml", "command: run\n");
  write_text(out / ".table.csv.tmp.99999999.0", "dead\n");
  write_text(out / "shards" / ".shard-0001-of-0002.txt.tmp.99999999.4", "dead\n");
  const std::string alive = fmt::format(".trials.csv.tmp.{}.0", ::getpid());
  write_text(out / alive, "alive\n");
  std::filesystem::create_directories(dir / ".out.staging.99999999.2" / "steps");
  write_text(dir / ".out.staging.99999999.2" / "steps" / "a.csv", "dead\n");
  std::filesystem::create_directories(dir / ".other.staging.99999999.2");
  CHECK_FALSE(process_alive(99999999));
  CHECK(process_alive(::getpid()));
  CHECK(remove_stale_temporaries(out) == 3);
  CHECK(names_in(dir) == std::vector<std::string>{".other.staging.99999999.2", "out", "out/" + alive,
                                                  "out/manifest.yaml", "out/shards"});
}

TEST_CASE("a name whose PID is no process ID is a foreign entry, never an error", "[unit]") {
  const auto dir = fresh_dir("unit_stale_pid");
  const auto out = dir / "out";
  std::filesystem::create_directories(out);
  write_text(out / "manifest.yaml", "format: uampc-output 1\n");
  // More digits than a long holds, and more than a pid_t holds.
  for (const std::string pid : {"99999999999999999999", "4294967297"}) {
    const std::string temp = fmt::format(".table.csv.tmp.{}.0", pid), staging = fmt::format(".out.staging.{}.0", pid);
    write_text(out / temp, "x\n");
    std::filesystem::create_directories(dir / staging);
    CHECK(foreign_entries(out) == std::vector<std::string>{temp});
    int removed = -1;
    CHECK_NOTHROW(removed = remove_stale_temporaries(out));
    CHECK(removed == 0);
    CHECK(std::filesystem::exists(out / temp));
    CHECK(std::filesystem::is_directory(dir / staging));
    CHECK_THROWS_WITH(OutputDirectory(out, OutputDirectory::Mode::replace),
                      Contains("not a uampc output") && Contains(temp));
    std::filesystem::remove(out / temp);
    // Beside the directory it is not looked at.
    { OutputDirectory unit(out, OutputDirectory::Mode::replace); unit.publish(); }
    CHECK(std::filesystem::is_directory(dir / staging));
    std::filesystem::remove(dir / staging);
  }
}

TEST_CASE("a staging directory left by an earlier process with this PID is never taken over", "[unit]") {
  const auto dir = fresh_dir("unit_staging_pid");
  // PIDs are reused: a dead process that had this one left its staging directories.
  std::vector<std::filesystem::path> stale;
  for (int n = 0; n < 200; ++n) {
    stale.push_back(dir / fmt::format(".out.staging.{}.{}", ::getpid(), n));
    write_file_atomic(stale.back() / "comparison.md", "stale\n");
  }
  {
    OutputDirectory unit(dir / "out", OutputDirectory::Mode::replace);
    CHECK(std::find(stale.begin(), stale.end(), unit.dir()) == stale.end());
    CHECK(std::filesystem::is_empty(unit.dir()));
    write_file_atomic(unit.dir() / "table.csv", "new\n");
    unit.publish();
  }
  CHECK(names_in(dir / "out") == std::vector<std::string>{"table.csv"});
  for (const auto& s : stale) CHECK(read_text(s / "comparison.md") == "stale\n");
}

TEST_CASE("a dead process's staging directory gives back the shards and logs it carried", "[unit]") {
  const auto dir = fresh_dir("unit_stale_carried");
  const auto out = dir / "out";
  std::filesystem::create_directories(out);
  write_file_atomic(out / "manifest.yaml", "format: uampc-output 1\n");
  // Killed between moving shards/ and logs/ into its staging directory and the exchange.
  const auto stale = dir / ".out.staging.99999999.1";
  write_file_atomic(stale / "shards" / "shard-0001-of-0002.txt", "shard\n");
  write_file_atomic(stale / "logs" / "job-1.err", "log\n");
  write_file_atomic(stale / "table.csv", "new\n");
  CHECK(remove_stale_temporaries(out) == 1);
  CHECK(names_in(dir) == std::vector<std::string>{"out", "out/logs", "out/logs/job-1.err", "out/manifest.yaml",
                                                  "out/shards", "out/shards/shard-0001-of-0002.txt"});
  // When the target holds shards/ of its own, the stale directory stays, and nothing is lost.
  write_file_atomic(stale / "shards" / "shard-0002-of-0002.txt", "shard\n");
  CHECK(remove_stale_temporaries(out) == 0);
  CHECK(read_text(stale / "shards" / "shard-0002-of-0002.txt") == "shard\n");
  CHECK(read_text(out / "shards" / "shard-0001-of-0002.txt") == "shard\n");
}

TEST_CASE("a directory brought into the outputs goes back when publishing fails", "[unit]") {
  const auto dir = fresh_dir("unit_bring");
  const auto out = dir / "out";
  write_file_atomic(out / "manifest.yaml", "format: uampc-output 1\n");
  write_file_atomic(dir / "kept" / "steps" / "point000_trial00000_human.csv", "h\n");
  {
    OutputDirectory unit(out, OutputDirectory::Mode::replace);
    unit.bring(dir / "kept" / "steps", "steps");
    write_file_atomic(unit.dir() / "manifest.yaml", "format: uampc-output 1\n");
    write_file_atomic(out / "notes.txt", "added while it ran\n");
    CHECK(usage_status([&] { unit.publish(); }) == 1);
  }
  CHECK(read_text(dir / "kept" / "steps" / "point000_trial00000_human.csv") == "h\n");
  std::filesystem::remove(out / "notes.txt");
  {
    OutputDirectory unit(out, OutputDirectory::Mode::replace);
    unit.bring(dir / "kept" / "steps", "steps");
    unit.publish();
  }
  CHECK(read_text(out / "steps" / "point000_trial00000_human.csv") == "h\n");
  CHECK_FALSE(std::filesystem::exists(dir / "kept" / "steps"));
}

TEST_CASE("runs beyond the output limits are refused with their estimate", "[unit]") {
  const auto dir = fresh_dir("unit_limits");
  const Experiment small = load_experiment(small_config(dir, 20), {{"trials", "10"}});
  const OutputEstimate est = estimate_outputs(small, std::nullopt, false);
  CHECK(est.closed_loop_steps == 10 * 2 * 20);
  CHECK(est.files == 2);
  CHECK_NOTHROW(check_output_limits(est));
  const Experiment big =
      load_experiment(small_config(dir, 20), {{"trials", "40000"}, {"output.per_step", "true"}});
  const OutputEstimate many = estimate_outputs(big, std::nullopt, false);
  CHECK(many.files == 40000 * 3 + 2);
  CHECK(many.bytes == 40000 * 21 * (2 * kStepFileBytesPerStep + kHumanStepFileBytesPerStep));
  CHECK(usage_status([&] { check_output_limits(many); }) == 2);
  CHECK_THROWS_WITH(check_output_limits(many), Contains("120002 files") && Contains("--force"));
  // A shard estimates its own part.
  const auto jobs = expand_jobs(big).size();
  CHECK(estimate_outputs(big, shard_range(jobs, {1, 2}), true).files < many.files);
}

TEST_CASE("the work estimate counts the MuJoCo plant's physics steps (fixes #29.8)", "[unit]") {
  const auto dir = fresh_dir("unit_physics_steps");
  const auto cfg = small_config(dir, 20);
  CHECK(estimate_outputs(load_experiment(cfg, {{"trials", "10"}}), std::nullopt, false).physics_steps == 0);
  const Experiment physics = load_experiment(cfg, {{"trials", "10"}, {"robot.plant", "mujoco"}});
  const OutputEstimate est = estimate_outputs(physics, std::nullopt, false);
  CHECK(est.physics_steps == 10 * 2 * 20 * 50);  // 50 physics steps per control step of 0.1 s
  CHECK_NOTHROW(check_output_limits(est));
  // 10^5 physics steps per control step: 5000 trials are 2e10 physics steps, 2e5 closed-loop ones.
  const Experiment fine = load_experiment(
      cfg, {{"trials", "5000"}, {"robot.plant", "mujoco"}, {"robot.mujoco.timestep", "1e-6"}});
  const OutputEstimate many = estimate_outputs(fine, std::nullopt, false);
  CHECK(many.physics_steps == 5000.0 * 2 * 20 * 1e5);
  CHECK(many.closed_loop_steps < kMaxClosedLoopSteps);
  CHECK(usage_status([&] { check_output_limits(many); }) == 2);
  CHECK_THROWS_WITH(check_output_limits(many), Contains("20000000000 physics steps") &&
                                                   Contains("more than 1e+10 physics steps") && Contains("--force"));
}

TEST_CASE("the manifest records the command line and the output directory", "[publish]") {
  const Table t = three_controller_table();
  RunInfo info{"run", "x.yaml", "seed: 1\n", "", 1, 0.5, 2, "", {"uampc", "run", "x.yaml", "--out", "o"}, "o", ""};
  const std::string manifest = format_manifest(t, info);
  CHECK_THAT(manifest, Contains("argv: [uampc, run, x.yaml, --out, o]"));
  CHECK_THAT(manifest, Contains("output_directory: o"));
  CHECK_FALSE(command_line().empty());
}

TEST_CASE("the console summary shows every grid axis", "[report]") {
  Table t = three_controller_table();
  t.label_header.push_back("human.scale");
  t.rows[0].labels.push_back("4");
  const std::string summary = format_summary(t);
  const std::string header = summary.substr(0, summary.find('\n'));
  CHECK(header.rfind("trajectory            Q      q human.scale", 0) == 0);
  const std::string row = summary.substr(summary.find('\n') + 1);
  CHECK(row.rfind("A                    10      1           4", 0) == 0);
}

TEST_CASE("a statistic beyond double precision is a failed run, not a blank cell", "[results]") {
  Table t = three_controller_table();
  CHECK_NOTHROW(require_finite_statistics(t));
  const double huge[] = {1e300, 2e300, 1e300};
  const double other[] = {-1e300, 3e300, 1e300};
  t.rows[0].stats.add(huge);
  t.rows[0].stats.add(other);
  CHECK_THROWS_WITH(require_finite_statistics(t),
                    Contains("grid point 0 (A, 10, 1): the mean or variance of controller 'a' is not finite"));
  try {
    require_finite_statistics(t);
  } catch (const Error& ex) {
    CHECK(ex.states_nothing_written());
  }
  CHECK_FALSE(run_error("another failure; nothing was written").states_nothing_written());  // never the text
}

// ---------------------------------------------------------------------------------------
// The comparison with a published table: error figures on a synthetic pair with known answers

TEST_CASE("the comparison's error figures have the values a synthetic pair is built for", "[compare]") {
  // Paper: bhu = s (100 + 50 q), nbhu = s (200 + 80 q) with s = Q / 10000, for trajectories
  // X, Y and Q in {10000, 5000}, q in {1, 2, 4}. Ours, per point, three trials whose median
  // is paper_bhu e^0.1 and paper_nbhu e^-0.2 and whose mean is d = 3 above that median.
  Table t;
  t.label_header = {"trajectory", "Q", "q"};
  t.controllers = {"bhu", "nbhu"};
  t.baseline = 1;
  std::vector<ReferenceRow> paper;
  const double d = 3.0;
  for (const char* traj : {"X", "Y"})
    for (double Q : {10000.0, 5000.0})
      for (double q : {1.0, 2.0, 4.0}) {
        const double s = Q / 10000.0;
        ReferenceRow p{traj, Q, q, s * (100 + 50 * q), s * (200 + 80 * q)};
        paper.push_back(p);
        TableRow row;
        row.labels = {traj, fmt::format("{}", Q), fmt::format("{}", q)};
        row.stats = PointStats(2, 1);
        const double b = p.bhu * std::exp(0.1), n = p.nbhu * std::exp(-0.2);
        for (double off : {0.0, 0.0, 3 * d}) {
          const double costs[] = {b + off, n + off};
          row.stats.add(costs);
        }
        t.rows.push_back(row);
      }
  const Comparison c = compare_with_reference(t, paper);
  auto fig = [&](const std::string& stat, const std::string& name, const std::string& controller = "",
                 const std::string& traj = "", const std::string& Q = "", const std::string& q = "") {
    const Figure* f = find_figure(c, stat, name, controller, traj, Q, q);
    REQUIRE(f != nullptr);
    return *f;
  };
  // Medians: every log error is exactly 0.1 (BHU) or -0.2 (N-BHU), every ratio e^-0.3.
  CHECK(fig("median", "E_BHU", "bhu").ours == Approx(0.1).epsilon(1e-12));
  CHECK(fig("median", "E_NBHU", "nbhu").ours == Approx(0.2).epsilon(1e-12));
  CHECK(fig("median", "E36").ours == Approx(std::sqrt((0.01 + 0.04) / 2)).epsilon(1e-12));
  CHECK(fig("median", "E36").n == 24);
  CHECK(fig("median", "E18").ours == Approx(0.3).epsilon(1e-12));
  CHECK(fig("median", "E18").n == 12);
  // Slopes in q: linear costs give their coefficients, per series and pooled per Q.
  CHECK(fig("median", "q_slope", "bhu", "X", "10000").ours == Approx(50 * std::exp(0.1)).epsilon(1e-12));
  CHECK(fig("median", "q_slope", "bhu", "X", "10000").paper == Approx(50).epsilon(1e-12));
  CHECK(fig("median", "q_slope", "nbhu", "", "5000").ours == Approx(40 * std::exp(-0.2)).epsilon(1e-12));
  CHECK(fig("median", "q_slope", "nbhu", "", "5000").paper == Approx(40).epsilon(1e-12));
  CHECK(fig("median", "q_slope", "nbhu", "", "5000").n == 2);
  // Gaps: ours nbhu - bhu by q, averaged over the four (trajectory, Q) rows at that q.
  auto gap = [](double q, double s, double eb, double en) {
    return s * (200 + 80 * q) * std::exp(en) - s * (100 + 50 * q) * std::exp(eb);
  };
  for (double q : {1.0, 2.0, 4.0}) {
    const Figure f = fig("median", "gap_by_q", "", "", "", fmt::format("{}", q));
    CHECK(f.ours == Approx((gap(q, 1.0, 0.1, -0.2) + gap(q, 0.5, 0.1, -0.2)) / 2).epsilon(1e-12));
    CHECK(f.paper == Approx((gap(q, 1.0, 0, 0) + gap(q, 0.5, 0, 0)) / 2).epsilon(1e-12));
    CHECK(f.n == 4);
  }
  CHECK(fig("median", "gap_by_Q", "", "", "5000").paper ==
        Approx((gap(1, 0.5, 0, 0) + gap(2, 0.5, 0, 0) + gap(4, 0.5, 0, 0)) / 3).epsilon(1e-12));
  // The gap rises with q in every series, ours and the paper's.
  CHECK(fig("median", "gap_grows_with_q").ours == 4);
  CHECK(fig("median", "gap_grows_with_q").paper == 4);
  CHECK(fig("median", "gap_grows_with_q", "", "Y", "5000").ours == 1);
  // Means: each cost is d above its median, and the figures follow the means.
  double sum = 0;
  for (const auto& p : paper) sum += std::pow(std::log((p.bhu * std::exp(0.1) + d) / p.bhu), 2);
  CHECK(fig("mean", "E_BHU", "bhu").ours == Approx(std::sqrt(sum / 12)).epsilon(1e-12));
  CHECK(fig("mean", "E_BHU", "bhu").ours != Approx(0.1).epsilon(1e-6));
  CHECK(fig("mean", "q_slope", "bhu", "X", "10000").ours == Approx(50 * std::exp(0.1)).epsilon(1e-12));
  // The verdicts as figures: claim (1) holds on both statistics (BHU cheaper in every row).
  CHECK(fig("median", "claim_1").ours == 1);
  CHECK(fig("mean", "claim_1").ours == 1);
  // The CSV holds every figure, one per line, under its header.
  const std::string csv = format_figures_csv(c);
  CHECK(csv.rfind("statistic,figure,controller,trajectory,Q,q,n,ours,paper\n", 0) == 0);
  CHECK(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')) == c.figures.size() + 1);
  CHECK_THAT(format_comparison_md(c), Contains("from the per-point medians") && Contains("from the per-point means"));
}

TEST_CASE("a gap that shrinks with q and a missing paper row are reported as such", "[compare]") {
  Table t;
  t.label_header = {"trajectory", "Q", "q"};
  t.controllers = {"bhu", "nbhu"};
  t.baseline = 1;
  std::vector<ReferenceRow> paper;
  for (double q : {1.0, 2.0, 4.0}) {
    TableRow row;
    row.labels = {"Z", "10000", fmt::format("{}", q)};
    row.stats = PointStats(2, 1);
    const double costs[] = {100 * q, 100 * q + 50 / q};  // the gap 50 / q falls with q
    row.stats.add(costs);
    t.rows.push_back(row);
    if (q != 4.0) paper.push_back(ReferenceRow{"Z", 10000, q, 100 * q, 200 * q});
  }
  const Comparison c = compare_with_reference(t, paper);
  const Figure* g = find_figure(c, "median", "gap_grows_with_q", "", "Z", "10000");
  REQUIRE(g != nullptr);
  CHECK(g->ours == 0);
  CHECK(std::isnan(g->paper));  // q = 4 has no paper row
  const Figure* e = find_figure(c, "median", "E36");
  REQUIRE(e != nullptr);
  CHECK(e->n == 4);  // two matched rows, two costs each
  // q = 1: bhu 100 vs 100, nbhu 150 vs 200; q = 2: bhu 200 vs 200, nbhu 225 vs 400.
  const double l1 = std::log(150.0 / 200.0), l2 = std::log(225.0 / 400.0);
  CHECK(e->ours == Approx(std::sqrt((l1 * l1 + l2 * l2) / 4)).epsilon(1e-12));
}

TEST_CASE("a figure pooled over rows has a paper value only when the paper has every one of its rows", "[compare]") {
  // Two series under one Q: X lacks its q = 4 row in the paper, Y has all three (X comes
  // first, so a rule that looks at the last series alone is caught too). Ours: bhu = 100 +
  // 50 q, nbhu = 200 + 80 q; paper: bhu = 100 + 40 q, nbhu = 200 + 100 q.
  auto comparison = [](bool x_complete) {
    Table t;
    t.label_header = {"trajectory", "Q", "q"};
    t.controllers = {"bhu", "nbhu"};
    t.baseline = 1;
    std::vector<ReferenceRow> paper;
    for (const char* traj : {"X", "Y"})
      for (double q : {1.0, 2.0, 4.0}) {
        TableRow row;
        row.labels = {traj, "10000", fmt::format("{}", q)};
        row.stats = PointStats(2, 1);
        const double costs[] = {100 + 50 * q, 200 + 80 * q};
        row.stats.add(costs);
        t.rows.push_back(row);
        if (x_complete || traj != std::string("X") || q != 4.0)
          paper.push_back(ReferenceRow{traj, 10000, q, 100 + 40 * q, 200 + 100 * q});
      }
    return compare_with_reference(t, paper);
  };
  const Comparison c = comparison(false), full = comparison(true);
  auto fig = [](const Comparison& cmp, const std::string& name, const std::string& controller,
                const std::string& traj, const std::string& Q, const std::string& q = "") {
    const Figure* f = find_figure(cmp, "median", name, controller, traj, Q, q);
    REQUIRE(f != nullptr);
    return *f;
  };
  for (const char* controller : {"bhu", "nbhu"}) {
    INFO("controller " << controller);
    const double ours = controller == std::string("bhu") ? 50 : 80, theirs = controller == std::string("bhu") ? 40 : 100;
    // Per series: the complete one has the paper's slope, the other none (not the slope of
    // the rows it has).
    CHECK(fig(c, "q_slope", controller, "Y", "10000").paper == Approx(theirs).epsilon(1e-12));
    CHECK(fig(c, "q_slope", controller, "X", "10000").ours == Approx(ours).epsilon(1e-12));
    CHECK(std::isnan(fig(c, "q_slope", controller, "X", "10000").paper));
    // Pooled at the Q: ours over both series, the paper's blank since one series is short.
    const Figure pooled = fig(c, "q_slope", controller, "", "10000");
    CHECK(pooled.ours == Approx(ours).epsilon(1e-12));
    CHECK(pooled.n == 2);
    CHECK(std::isnan(pooled.paper));
    // With the row present the same figure has its paper value.
    CHECK(fig(full, "q_slope", controller, "", "10000").paper == Approx(theirs).epsilon(1e-12));
    CHECK(fig(full, "q_slope", controller, "X", "10000").paper == Approx(theirs).epsilon(1e-12));
  }
  // The gap by q: complete at q = 1 and 2, blank at q = 4 (one of its two rows missing).
  CHECK(fig(c, "gap_by_q", "", "", "", "1").paper == Approx(160).epsilon(1e-12));
  CHECK(fig(c, "gap_by_q", "", "", "", "4").ours == Approx(220).epsilon(1e-12));
  CHECK(fig(c, "gap_by_q", "", "", "", "4").n == 2);
  CHECK(std::isnan(fig(c, "gap_by_q", "", "", "", "4").paper));
  CHECK(fig(full, "gap_by_q", "", "", "", "4").paper == Approx(340).epsilon(1e-12));
  CHECK(std::isnan(fig(c, "gap_by_Q", "", "", "10000").paper));
  CHECK(fig(full, "gap_by_Q", "", "", "10000").paper == Approx(100 + 60 * 7.0 / 3).epsilon(1e-12));
  // Does the gap rise with q: per series, then counted over the series.
  CHECK(fig(c, "gap_grows_with_q", "", "X", "10000").ours == 1);
  CHECK(std::isnan(fig(c, "gap_grows_with_q", "", "X", "10000").paper));
  CHECK(fig(c, "gap_grows_with_q", "", "Y", "10000").paper == 1);
  CHECK(fig(c, "gap_grows_with_q", "", "", "").ours == 2);
  CHECK(std::isnan(fig(c, "gap_grows_with_q", "", "", "").paper));
  CHECK(fig(full, "gap_grows_with_q", "", "", "").paper == 2);
  // The errors count the matched rows only.
  CHECK(fig(c, "E36", "", "", "").n == 10);
  CHECK(fig(full, "E36", "", "", "").n == 12);
  // A blank paper cell in the CSV: the pooled slope's line ends at its ours cell.
  const std::string csv = format_figures_csv(c);
  const auto at = csv.find("\nmedian,q_slope,bhu,,10000,,2,");
  REQUIRE(at != std::string::npos);
  const std::string line = csv.substr(at + 1, csv.find('\n', at + 1) - at - 1);
  CHECK_THAT(line, EndsWith(","));
  CHECK(line != "median,q_slope,bhu,,10000,,2,,");
}

TEST_CASE("claim (5) compares tracking and effort row by row and in total", "[compare]") {
  // Two rows, two trials each; BHU tracks better in both, and spends less effort in the
  // first row only unless `effort2` says otherwise.
  auto comparison = [](double effort2) {
    Table t;
    t.label_header = {"trajectory", "Q", "q"};
    t.controllers = {"bhu", "nbhu"};
    t.baseline = 1;
    for (int row = 0; row < 2; ++row) {
      TableRow r;
      r.labels = {"A", "10000", row == 0 ? "1" : "2"};
      r.stats = PointStats(2, 1);
      for (int trial = 0; trial < 2; ++trial) {
        TrialOutcome b, n;
        b.tracking = 10 + trial, n.tracking = 12 + trial;
        b.effort = row == 0 ? 5 : effort2, n.effort = 6;
        b.cost = b.tracking + b.effort, n.cost = n.tracking + n.effort;
        const double costs[] = {b.cost, n.cost};
        const TrialOutcome outcomes[] = {b, n};
        r.stats.add(costs, outcomes);
      }
      t.rows.push_back(r);
    }
    return compare_with_reference(t, {});
  };
  const Comparison worse = comparison(7.0), better = comparison(5.5);
  REQUIRE(worse.verdicts.size() == 5);
  CHECK_THAT(worse.verdicts[4].ours, Contains("tracking lower in 2 of 2 rows") && Contains("effort lower in 1 of 2 rows"));
  CHECK_FALSE(worse.verdicts[4].holds_ours);
  CHECK(better.verdicts[4].holds_ours);
  CHECK_FALSE(better.verdicts[4].paper_checkable);
  CHECK(worse.rows[1].bhu_effort == 7.0);
  CHECK(worse.rows[0].bhu_tracking == 10.5);
  CHECK(worse.rows[0].nbhu_tracking_median == 12.5);
  const Figure* f = find_figure(better, "median", "claim_5");
  REQUIRE(f != nullptr);
  CHECK(f->ours == 1);
  CHECK(std::isnan(f->paper));
  // Without outcomes there is nothing to judge.
  Table t;
  t.label_header = {"trajectory", "Q", "q"};
  t.controllers = {"bhu", "nbhu"};
  t.baseline = 1;
  TableRow r;
  r.labels = {"A", "10000", "1"};
  r.stats = PointStats(2, 1);
  const double costs[] = {1.0, 2.0};
  r.stats.add(costs);
  t.rows.push_back(r);
  const Comparison none = compare_with_reference(t, {});
  CHECK_THAT(none.verdicts[4].ours, Contains("not applicable"));
  CHECK_FALSE(none.verdicts[4].holds_ours);
}

namespace {

// A table of the trajectory X over `Qs` x q in {1, 2, 4}, with the given trials per point:
// costs(point row, trial) gives (bhu, nbhu). The rows carry the trials' statistics, and
// the trial rows come back as trials.csv text, written by the run's own row writer.
struct OneDrawCase {
  Table table;
  std::string trials_csv;
};
OneDrawCase one_draw_case(const std::vector<double>& Qs, int trials,
                          const std::function<std::pair<double, double>(double Q, double q, int k)>& costs,
                          const std::string& trajectory = "X") {
  OneDrawCase c;
  Table& t = c.table;
  t.label_header = {"trajectory", "Q", "q"};
  t.controllers = {"bhu", "nbhu"};
  t.baseline = 1;
  for (double Q : Qs)
    for (double q : {1.0, 2.0, 4.0}) {
      TableRow row;
      row.labels = {trajectory, fmt::format("{}", Q), fmt::format("{}", q)};
      row.stats = PointStats(2, 1);
      t.rows.push_back(row);
    }
  c.trials_csv = trials_csv_header(t);
  for (int k = 0; k < trials; ++k)
    for (std::size_t p = 0; p < t.rows.size(); ++p) {
      const auto [b, n] = costs(std::stod(t.rows[p].labels[1]), std::stod(t.rows[p].labels[2]), k);
      TrialCosts r;
      r.point = static_cast<int>(p);
      r.trial = k;
      r.cost = {b, n};
      const double cs[] = {b, n};
      t.rows[p].stats.add(cs);
      c.trials_csv += format_trial_row(t, r);
    }
  return c;
}

}  // namespace

TEST_CASE("one draw: the paper's cells placed among the one-trial values, ties counting one half", "[compare]") {
  // Paper: bhu = 100 q, nbhu = 200 q. Over 100 trials k = 0..99:
  //   q = 1: bhu = 50 + k and nbhu = 2 bhu: 50 below the paper, one tie: percentile 50.5;
  //          the ratio is the paper's in every trial: 50;
  //   q = 2: bhu = 300 + k, nbhu = 2 bhu: the paper below every trial (0, below the band);
  //   q = 4: bhu = 100 + k (the paper above every trial: 100, above the band), nbhu =
  //          800 (0.5 + 0.01 k) (50.5), so the ratio is above the paper's 2 in every trial (0).
  const auto c = one_draw_case({10000}, 100, [](double, double q, int k) {
    if (q == 1) return std::pair{50.0 + k, 2 * (50.0 + k)};
    if (q == 2) return std::pair{300.0 + k, 2 * (300.0 + k)};
    return std::pair{100.0 + k, 800 * (0.5 + 0.01 * k)};
  });
  std::vector<ReferenceRow> paper;
  for (double q : {1.0, 2.0, 4.0}) paper.push_back(ReferenceRow{"X", 10000, q, 100 * q, 200 * q});
  Comparison cmp = compare_with_reference(c.table, paper);
  CHECK(cmp.one_draw_trials == 0);
  CHECK_THAT(format_comparison_md(cmp), Contains("not computed (they need the trial rows (output.trials: true))"));
  add_one_draw_figures(cmp, read_trial_pairs(c.table, cmp, c.trials_csv));
  REQUIRE(cmp.one_draw_trials == 100);
  auto fig = [&](const std::string& stat, const std::string& name, const std::string& controller = "",
                 const std::string& q = "") {
    const Figure* f = find_figure(cmp, stat, name, controller, q.empty() ? "" : "X", q.empty() ? "" : "10000", q);
    REQUIRE(f != nullptr);
    return *f;
  };
  CHECK(fig("one_draw", "cell_percentile", "bhu", "1").ours == Approx(50.5).epsilon(1e-12));
  CHECK(fig("one_draw", "cell_percentile", "bhu", "1").paper == 100);
  CHECK(fig("one_draw", "cell_percentile", "nbhu", "1").ours == Approx(50.5).epsilon(1e-12));
  CHECK(fig("one_draw", "ratio_percentile", "", "1").ours == Approx(50).epsilon(1e-12));
  CHECK(fig("one_draw", "cell_percentile", "bhu", "2").ours == 0);
  CHECK(fig("one_draw", "cell_percentile", "nbhu", "2").ours == 0);
  CHECK(fig("one_draw", "cell_percentile", "bhu", "4").ours == 100);
  CHECK(fig("one_draw", "cell_percentile", "nbhu", "4").ours == Approx(50.5).epsilon(1e-12));
  CHECK(fig("one_draw", "ratio_percentile", "", "4").ours == 0);
  CHECK(fig("one_draw", "cell_percentile", "bhu", "4").n == 100);
  // Wilson's interval of 0 of 100 is [0, z^2 / (100 + z^2)]; of 100 of 100 its mirror.
  const double z2 = 1.959963984540054 * 1.959963984540054;
  CHECK(fig("one_draw_ci95_lo", "cell_percentile", "bhu", "2").ours == 0);
  CHECK(fig("one_draw_ci95_hi", "cell_percentile", "bhu", "2").ours == Approx(100 * z2 / (100 + z2)).epsilon(1e-12));
  CHECK(fig("one_draw_ci95_lo", "cell_percentile", "bhu", "4").ours == Approx(100 - 100 * z2 / (100 + z2)).epsilon(1e-12));
  // Beyond the central 99% band: three cells below (q = 2 twice, the ratio at q = 4), one
  // above. With 100 trials no cell is surely beyond it (0 of 100 allows 3.7%).
  CHECK(fig("one_draw", "cells_below_band").ours == 3);
  CHECK(fig("one_draw", "cells_above_band").ours == 1);
  CHECK(fig("one_draw", "cells_outside_band").ours == 4);
  CHECK(fig("one_draw", "cells_outside_band").n == 9);
  CHECK(fig("one_draw_ci95_lo", "cells_below_band").ours == 0);
  CHECK(fig("one_draw_ci95_hi", "cells_below_band").ours == 3);
  CHECK(fig("one_draw_ci95_hi", "cells_above_band").ours == 1);
  // Claim (1) holds in every one-trial table, as in the paper's; claim (2) in none (BHU's
  // cost falls from q = 2 to q = 4), while the paper's rises.
  CHECK(fig("one_draw", "claim_1").ours == 1);
  CHECK(fig("one_draw", "claim_1").paper == 1);
  CHECK(fig("one_draw", "claim_2").ours == 0);
  CHECK(fig("one_draw", "claim_2").n == 100);
  // The CSV holds them under their own statistics; comparison.md shows them.
  const std::string csv = format_figures_csv(cmp);
  CHECK_THAT(csv, Contains("\none_draw,cell_percentile,bhu,X,10000,1,100,50.5,100\n") &&
                      Contains("\none_draw_ci95_hi,cells_below_band,,,,,9,3,\n"));
  CHECK_THAT(format_comparison_md(cmp),
             Contains("each of the 100 trial indices") && Contains("4 of 9 (3 below, 1 above") &&
                 Contains("| X | 10000 | 1 | 50.5 ["));
}

TEST_CASE("one draw: the band's edges are the 0.5th and 99.5th percentiles", "[compare]") {
  // 200 trials; the paper: bhu = 100 q, nbhu = 200 q. Trial k's bhu is the paper's plus
  // 0.1 (k - c), nbhu twice that (so the ratio ties the paper's in every trial: 50): c
  // trials below the paper, one tie, the percentile 100 (c + 0.5) / 200. Just inside the
  // band at 99.25 and 0.75, just outside at 99.75 and 0.25.
  const std::map<std::pair<double, double>, double> below = {
      {{10000, 1}, 198}, {{10000, 2}, 199}, {{10000, 4}, 1}, {{5000, 1}, 0}, {{5000, 2}, 100}, {{5000, 4}, 100}};
  const auto c = one_draw_case({10000, 5000}, 200, [&](double Q, double q, int k) {
    const double b = 100 * q + 0.1 * (k - below.at({Q, q}));
    return std::pair{b, 2 * b};
  });
  std::vector<ReferenceRow> paper;
  for (double Q : {10000.0, 5000.0})
    for (double q : {1.0, 2.0, 4.0}) paper.push_back(ReferenceRow{"X", Q, q, 100 * q, 200 * q});
  Comparison cmp = compare_with_reference(c.table, paper);
  add_one_draw_figures(cmp, read_trial_pairs(c.table, cmp, c.trials_csv));
  REQUIRE(cmp.one_draw_trials == 200);
  auto fig = [&](const std::string& name, const std::string& controller = "", const std::string& Q = "",
                 const std::string& q = "") {
    const Figure* f = find_figure(cmp, "one_draw", name, controller, q.empty() ? "" : "X", Q, q);
    REQUIRE(f != nullptr);
    return *f;
  };
  for (const char* controller : {"bhu", "nbhu"}) {
    INFO(controller);
    CHECK(fig("cell_percentile", controller, "10000", "1").ours == Approx(99.25).epsilon(1e-12));
    CHECK(fig("cell_percentile", controller, "10000", "2").ours == Approx(99.75).epsilon(1e-12));
    CHECK(fig("cell_percentile", controller, "10000", "4").ours == Approx(0.75).epsilon(1e-12));
    CHECK(fig("cell_percentile", controller, "5000", "1").ours == Approx(0.25).epsilon(1e-12));
  }
  CHECK(fig("ratio_percentile", "", "10000", "1").ours == 50);
  // Outside: the two cells at 99.75 above, the two at 0.25 below; 99.25 and 0.75 are inside.
  CHECK(fig("cells_above_band").ours == 2);
  CHECK(fig("cells_below_band").ours == 2);
  CHECK(fig("cells_outside_band").ours == 4);
  CHECK(fig("cells_outside_band").n == 18);
}

TEST_CASE("one draw: claim (4) in one-trial tables, the series in which the gap rises, the paper's growth",
          "[compare]") {
  // BHU costs 100 q; the gap N-BHU - BHU is 100 (1 + g (q - 1) / 3) at Q = 10000 and
  // 50 (1 + h (q - 1) / 3) at Q = 5000, with g = (k - 20) / 100 and h = (k - 60) / 100 in
  // trial k = 0..99. The gap rises in no series for k <= 20 (21 trials), in one for
  // k = 21..60 (40), in both for k >= 61 (39). The mean gap grows from q = 1 to q = 4 by
  // (50 g + 25 h) / 75 = k / 100 - 1/3, which rises with q (claim 4, with the gap at
  // Q = 5000 below Q = 10000 in every trial) for k >= 34 (66 trials), and is below the
  // paper's 0.4 for k <= 73 (74 trials).
  const auto c = one_draw_case({10000, 5000}, 100, [](double Q, double q, int k) {
    const double g = (k - 20) / 100.0, h = (k - 60) / 100.0;
    const double gap = Q == 10000 ? 100 * (1 + g * (q - 1) / 3) : 50 * (1 + h * (q - 1) / 3);
    return std::pair{100 * q, 100 * q + gap};
  });
  // The paper's gap: 100, 120, 140 at Q = 10000 and 50, 60, 70 at Q = 5000 (growth 0.4).
  std::vector<ReferenceRow> paper;
  for (double Q : {10000.0, 5000.0})
    for (double q : {1.0, 2.0, 4.0}) {
      const double gap = (Q == 10000 ? 100 : 50) * (1 + 0.4 * (q - 1) / 3);
      paper.push_back(ReferenceRow{"X", Q, q, 100 * q, 100 * q + gap});
    }
  Comparison cmp = compare_with_reference(c.table, paper);
  add_one_draw_figures(cmp, read_trial_pairs(c.table, cmp, c.trials_csv));
  auto fig = [&](const std::string& stat, const std::string& name) {
    const Figure* f = find_figure(cmp, stat, name);
    REQUIRE(f != nullptr);
    return *f;
  };
  CHECK(fig("one_draw", "gap_rises_in_series_0").ours == Approx(0.21).epsilon(1e-12));
  CHECK(fig("one_draw", "gap_rises_in_series_1").ours == Approx(0.40).epsilon(1e-12));
  CHECK(fig("one_draw", "gap_rises_in_series_2").ours == Approx(0.39).epsilon(1e-12));
  CHECK(find_figure(cmp, "one_draw", "gap_rises_in_series_3") == nullptr);
  CHECK(fig("one_draw", "gap_rises_at_least_paper").paper == 2);
  CHECK(fig("one_draw", "gap_rises_at_least_paper").ours == Approx(0.39).epsilon(1e-12));
  CHECK(fig("one_draw", "claim_4").ours == Approx(0.66).epsilon(1e-12));
  CHECK(fig("one_draw", "claim_4").paper == 1);
  CHECK(fig("one_draw", "claim_1").ours == 1);
  // Wilson's interval of 66 of 100.
  const double z = 1.959963984540054, p = 0.66, n = 100, d = 1 + z * z / n;
  const double centre = (p + z * z / (2 * n)) / d, half = z / d * std::sqrt(p * (1 - p) / n + z * z / (4 * n * n));
  CHECK(fig("one_draw_ci95_lo", "claim_4").ours == Approx(centre - half).epsilon(1e-12));
  CHECK(fig("one_draw_ci95_hi", "claim_4").ours == Approx(centre + half).epsilon(1e-12));
  CHECK(fig("one_draw", "gap_growth_percentile").paper == Approx(0.4).epsilon(1e-12));
  CHECK(fig("one_draw", "gap_growth_percentile").ours == Approx(74).epsilon(1e-12));
  CHECK_THAT(format_comparison_md(cmp), Contains("at least the paper's 2: 0.390 [") && Contains("(+40%)"));
}

TEST_CASE("one draw: the trials needed, trial rows with quoted labels, and a malformed row", "[compare]") {
  const auto costs = [](double, double q, int k) { return std::pair{100 * q + k, 200 * q + k}; };
  std::vector<ReferenceRow> paper;
  const std::string name = "x,\"y\"\nz";  // a label that needs quoting
  for (double q : {1.0, 2.0, 4.0}) paper.push_back(ReferenceRow{name, 10000, q, 100 * q, 200 * q});
  for (int trials : {kOneDrawMinTrials - 1, kOneDrawMinTrials}) {
    const auto c = one_draw_case({10000}, trials, costs, name);
    Comparison cmp = compare_with_reference(c.table, paper);
    add_one_draw_figures(cmp, read_trial_pairs(c.table, cmp, c.trials_csv));
    const Figure* f = find_figure(cmp, "one_draw", "cell_percentile", "bhu", name, "10000", "1");
    if (trials < kOneDrawMinTrials) {
      CHECK(f == nullptr);
      CHECK(cmp.one_draw_trials == 0);
      CHECK_THAT(format_comparison_md(cmp), Contains(fmt::format("{} one-trial tables", trials)) &&
                                                Contains(fmt::format("at least {}", kOneDrawMinTrials)));
    } else {
      REQUIRE(f != nullptr);
      CHECK(f->ours == Approx(100.0 * 0.5 / trials).epsilon(1e-12));  // one tie at k = 0
      CHECK(cmp.one_draw_trials == trials);
    }
  }
  // A trial index missing at one grid point leaves that one-trial table out.
  auto c = one_draw_case({10000}, kOneDrawMinTrials + 1, costs, name);
  Comparison cmp = compare_with_reference(c.table, paper);
  auto rows = read_trial_pairs(c.table, cmp, c.trials_csv);
  REQUIRE(rows.size() == 3u * (kOneDrawMinTrials + 1));
  CHECK(rows[1].point == 1);
  CHECK(rows[1].nbhu == 400);
  rows.erase(rows.begin() + 4);  // trial 1 of point 1
  add_one_draw_figures(cmp, rows);
  CHECK(cmp.one_draw_trials == kOneDrawMinTrials);
  // A row that is not a trial row of this table is an error naming trials.csv.
  CHECK_THROWS_WITH(read_trial_pairs(c.table, cmp, c.trials_csv + "7,A,1\n"),
                    Contains("trials.csv: record") && Contains("not a trial row"));
}

// ---------------------------------------------------------------------------------------
// The online belief

namespace {

// Feeds h(0..t) to a tracker one step at a time, as the closed loop does, and returns the
// belief it plans step t with, for t = 0..T.
std::vector<HumanBelief> track(BeliefTracker& tracker, const std::vector<Vec3>& h) {
  const RobotState state = default_initial_state();
  const Vec6 pose = Vec6::Zero(), error = Vec6::Zero();
  const Mat69 jacobian = Mat69::Zero();
  Trajectory nominal;
  nominal.poses.assign(2, Vec6::Zero());
  std::vector<HumanBelief> out;
  tracker.reset();
  for (std::size_t t = 0; t < h.size(); ++t) {
    const Observation o{static_cast<int>(t), 0.1, state, pose, jacobian, h[t],
                        std::span<const Vec3>(h).first(t + 1), nominal, error};
    out.push_back(tracker.update(o));
  }
  return out;
}

BeliefSpec online(OnlineBeliefSpec::Prior prior, double strength, double forgetting) {
  BeliefSpec b{BeliefSpec::Source::online, {}};
  b.online.prior = prior;
  b.online.strength = strength;
  b.online.forgetting = forgetting;
  return b;
}

Mat3 paper_sigma() { return Vec3(0.014 * 0.014, 0.025 * 0.025, 0.01 * 0.01).asDiagonal(); }

}  // namespace

TEST_CASE("the online belief at lambda = 1 with a flat prior is eq. 3-4 on h(0..t) at every step", "[online]") {
  ControllerContext c;
  c.model.mu = Vec3(1, 2, 3);  // a flat prior ignores it once there are samples
  c.model.sigma = Mat3::Identity();
  for (auto process : {HumanProcess::random_walk, HumanProcess::offset}) {
    INFO("process " << to_string(process));
    c.process = process;
    const std::vector<Vec3> h = sample_human(process, Vec3(0.0052, -0.0047, 0.0021), paper_sigma(), 400, 8).h;
    BeliefTracker tracker(online(OnlineBeliefSpec::Prior::model, 0.0, 1.0), c);
    const auto beliefs = track(tracker, h);
    const std::size_t first = process == HumanProcess::random_walk ? 2 : 1;  // two samples
    if (process == HumanProcess::random_walk) {
      CHECK(beliefs[0].mu == c.model.mu);  // before any increment: the prior
      CHECK(beliefs[0].sigma == c.model.sigma);
    } else {
      CHECK(beliefs[0].mu == h[0]);  // one offset: its own mean, the prior's Sigma
      CHECK(beliefs[0].sigma == c.model.sigma);
    }
    int compared = 0;
    for (std::size_t t = first; t < h.size(); ++t) {
      const Estimate batch = estimate_from_offsets({h.begin(), h.begin() + static_cast<long>(t) + 1}, process);
      INFO("t = " << t);
      // To rounding: Welford's running mean against the two-pass sums.
      CHECK((beliefs[t].mu - batch.mu).cwiseAbs().maxCoeff() <= 1e-14 * std::max(1.0, batch.mu.cwiseAbs().maxCoeff()));
      CHECK((beliefs[t].sigma - batch.sigma).cwiseAbs().maxCoeff() <= 1e-12 * batch.sigma.cwiseAbs().maxCoeff());
      ++compared;
    }
    CHECK(compared == static_cast<int>(h.size() - first));
    CHECK(tracker.estimate().samples() == (process == HumanProcess::random_walk ? 400 : 401));
  }
}

TEST_CASE("the online posterior matches its closed form for a known prior and lambda", "[online]") {
  // mu_hat = (k mu0 + sum_i l^(t-i) x_i) / (k + sum_i l^(t-i)) and Sigma_hat =
  // (k Sigma0 + sum_i l^(t-i) (x_i - mu_hat)(x_i - mu_hat)' + k (mu0 - mu_hat)(mu0 - mu_hat)')
  // / (k + sum_i l^(t-i) - 1), written out here sum by sum.
  HumanBelief prior;
  prior.mu = Vec3(0.004, -0.001, 0.002);
  Mat3 a;
  a << 0.02, 0, 0, 0.005, 0.03, 0, -0.004, 0.002, 0.01;
  prior.sigma = a * a.transpose();
  const std::vector<Vec3> x = sample_human(HumanProcess::offset, Vec3(0.01, 0.0, -0.003), paper_sigma(), 120, 3).h;
  for (const double k : {0.5, 4.0, 25.0}) {
    for (const double lambda : {1.0, 0.97, 0.8}) {
      INFO("k = " << k << ", lambda = " << lambda);
      OnlineHumanEstimate e(prior, k, lambda);
      for (std::size_t t = 0; t < x.size(); ++t) {
        e.add(x[t]);
        double n = 0.0;
        Vec3 sum = Vec3::Zero();
        for (std::size_t i = 0; i <= t; ++i) {
          const double w = std::pow(lambda, static_cast<double>(t - i));
          n += w;
          sum += w * x[i];
        }
        const Vec3 mu = (k * prior.mu + sum) / (k + n);
        Mat3 psi = k * prior.sigma + k * (prior.mu - mu) * (prior.mu - mu).transpose();
        for (std::size_t i = 0; i <= t; ++i)
          psi += std::pow(lambda, static_cast<double>(t - i)) * (x[i] - mu) * (x[i] - mu).transpose();
        const HumanBelief b = e.belief();
        CHECK(e.weight() == Approx(n).epsilon(1e-12));
        CHECK((b.mu - mu).cwiseAbs().maxCoeff() <= 1e-12 * mu.cwiseAbs().maxCoeff());
        if (k + n > 1.0) {
          CHECK((b.sigma - psi / (k + n - 1.0)).cwiseAbs().maxCoeff() <= 1e-11 * psi.cwiseAbs().maxCoeff() / (k + n - 1.0));
        } else {
          CHECK(b.sigma == prior.sigma);  // no posterior mean of Sigma yet
        }
      }
      e.reset();
      CHECK(e.belief().mu == prior.mu);  // reset: the prior again
      CHECK(e.belief().sigma == prior.sigma);
    }
  }
  CHECK_THROWS_AS(OnlineHumanEstimate(prior, -1.0, 1.0), std::invalid_argument);
  CHECK_THROWS_AS(OnlineHumanEstimate(prior, 1.0, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(OnlineHumanEstimate(prior, 1.0, 1.5), std::invalid_argument);
}

TEST_CASE("on a long stationary run the online mu converges to the truth within its sampling error", "[online]") {
  // 40000 increments: the standard error of each axis is sqrt(Sigma_ii / n), 4 of them
  // allowed (a weak prior of strength 1 at zero moves the estimate by |mu| / n, far less).
  const Vec3 mu(0.0052, 0.0047, 0.0021);
  const int T = 40000;
  ControllerContext c;
  const std::vector<Vec3> h = sample_human(HumanProcess::random_walk, mu, paper_sigma(), T, 77).h;
  BeliefTracker tracker(BeliefSpec{BeliefSpec::Source::online, {}}, c);  // the defaults: prior none, k = 1
  const auto beliefs = track(tracker, h);
  for (int i = 0; i < 3; ++i) {
    const double se = std::sqrt(paper_sigma()(i, i) / T);
    INFO("axis " << i << ": " << beliefs.back().mu(i) << " vs " << mu(i) << " (se " << se << ")");
    CHECK(std::abs(beliefs.back().mu(i) - mu(i)) <= 4.0 * se);
    CHECK(std::abs(beliefs.back().sigma(i, i) - paper_sigma()(i, i)) <= 4.0 * std::sqrt(2.0 / T) * paper_sigma()(i, i));
  }
  // Its error shrinks: after 400 steps it is within 4 standard errors of 400 samples.
  for (int i = 0; i < 3; ++i) CHECK(std::abs(beliefs[400].mu(i) - mu(i)) <= 4.0 * std::sqrt(paper_sigma()(i, i) / 400));

  // A human who changes his mean: with lambda = 0.98 (about 99 effective samples at rest)
  // the estimate follows, with lambda = 1 it stays between the two means.
  const Vec3 after(-0.004, 0.006, -0.003);
  const int half = 2000;
  const std::vector<Vec3> changed =
      sample_human(HumanProcess::random_walk, {HumanSegment{0, mu, paper_sigma()}, HumanSegment{half + 1, after, paper_sigma()}},
                   2 * half, 78)
          .h;
  BeliefTracker forgetting(online(OnlineBeliefSpec::Prior::none, 1.0, 0.98), c);
  BeliefTracker keeping(online(OnlineBeliefSpec::Prior::none, 1.0, 1.0), c);
  const HumanBelief f = track(forgetting, changed).back(), k = track(keeping, changed).back();
  for (int i = 0; i < 3; ++i) {
    // Steady-state spread of an exponentially weighted mean: Sigma_ii (1 - l) / (1 + l).
    const double se = std::sqrt(paper_sigma()(i, i) * 0.02 / 1.98);
    CHECK(std::abs(f.mu(i) - after(i)) <= 4.0 * se);
    CHECK(std::abs(k.mu(i) - 0.5 * (mu(i) + after(i))) <= 4.0 * std::sqrt(paper_sigma()(i, i) / (2 * half)));
  }
}

TEST_CASE("an online controller plans with the prior first, learns within a trial and forgets between trials", "[online]") {
  const World w = world(60);
  ControllerContext c;
  c.weights = w.loop.score;
  c.model.mu = Vec3(0.0052, 0.0047, 0.0021);
  c.model.sigma = paper_sigma();
  for (const auto& kind : controller_kinds()) {
    INFO("kind " << kind.kind);
    ControllerSpec spec = spec_with_defaults(kind, "learner");
    ControllerSpec fixed = spec_with_defaults(kind, "fixed");
    for (auto& [key, value] : spec.params)
      if (key == "belief") value = online(OnlineBeliefSpec::Prior::model, 1e300, 1.0);
    // An overwhelming prior at the model is the model belief (to rounding in mu).
    const auto learner = make_controller(spec, c);
    const auto bhu = make_controller(fixed, c);
    const double a = simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop, *learner);
    const double b = simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop, *bhu);
    CHECK(a == Approx(b).epsilon(1e-9));
    // A flat prior learns: another total, and the same again after reset().
    for (auto& [key, value] : spec.params)
      if (key == "belief") value = online(OnlineBeliefSpec::Prior::model, 0.0, 0.9);
    const auto flat = make_controller(spec, c);
    const double first = simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop, *flat);
    const double again = simulate(w.robot, *kinematic(w.robot), default_initial_state(), w.nominal, w.human, w.loop, *flat);
    CHECK(first != b);
    CHECK(first == again);
  }
  // A belief that changes every step cannot be resolved once.
  CHECK_THROWS_WITH(resolve_belief(online(OnlineBeliefSpec::Prior::none, 1.0, 1.0), c.model),
                    Contains("belief: online is not supported"));
  CHECK(online_prior(online(OnlineBeliefSpec::Prior::model, 1, 1).online, c.model).mu == c.model.mu);
  CHECK(online_prior(online(OnlineBeliefSpec::Prior::none, 1, 1).online, c.model).mu == Vec3::Zero());
}

TEST_CASE("an experiment with online beliefs and a changing human is the same on 1 and 2 threads", "[online][runner]") {
  const auto dir = fresh_dir("online_runner");
  const Experiment e = load_experiment(
      small_config(dir, 20, R"(controllers:
  nbhu: {kind: ua_dare, belief: none}
  learner: {kind: ua_dare, belief: online}
  forgets: {kind: ua_mpc_box, belief: {online: {prior: model, strength: 5, forgetting: 0.9}}}
baseline: nbhu
)"),
      {{"trials", "70"}, {"human.segments", "[{from_step: 10, mu: [-0.005, 0.0, -0.002]}]"}});
  REQUIRE(e.grid[0].settings.human.segments.size() == 1);
  const OneAndTwoThreads runs = run_on_one_and_two_threads(e);
  const Results &r1 = runs.one, &r2 = runs.two;
  const TrialRows &rows1 = runs.rows1, &rows2 = runs.rows2;
  CHECK(format_table_csv(r1.table) == format_table_csv(r2.table));
  REQUIRE(rows1.rows.size() == 70);
  for (std::size_t i = 0; i < rows1.rows.size(); ++i) CHECK(rows1.rows[i].cost == rows2.rows[i].cost);
  // The trial's human is the segmented one.
  const auto points = prepare_points(e);
  const HumanSettings& hs = e.grid[0].settings.human;
  CHECK(human_for_trial(e, points[0], 3).h ==
        sample_human(hs.process, hs.schedule(), 20, derive_seed(e.seed, 3)).h);
  CHECK(human_for_trial(e, points[0], 3).h != sample_human(hs.process, hs.mu, hs.sigma(), 20, derive_seed(e.seed, 3)).h);
}

TEST_CASE("human.draws: common draws rescale one trial's normals across grid points, independent ones do not",
          "[runner]") {
  const auto dir = fresh_dir("draws");
  const auto cfg = small_config(dir, 20, "sweep: {human.scale: [1, 4]}");
  // The steps w(t) = h(t) - h(t-1) less mu: at q = 4 they are twice those at q = 1 when
  // the normals are shared.
  const auto steps = [](const HumanPath& p, const Vec3& mu) {
    std::vector<Vec3> w;
    for (std::size_t t = 1; t < p.h.size(); ++t) w.push_back(p.h[t] - p.h[t - 1] - mu);
    return w;
  };
  const auto paths = [&](const Experiment& e, int trial) {
    const auto points = prepare_points(e);
    REQUIRE(points.size() == 2);
    return std::pair{human_for_trial(e, points[0], trial), human_for_trial(e, points[1], trial)};
  };
  const Experiment common = load_experiment(cfg);
  CHECK(common.draws == HumanDraws::common);
  const Vec3 mu = common.grid[0].settings.human.mu;
  const auto [c1, c4] = paths(common, 3);
  const auto w1 = steps(c1, mu), w4 = steps(c4, mu);
  REQUIRE(w1.size() == 20);
  for (std::size_t t = 0; t < w1.size(); ++t) CHECK((w4[t] - 2 * w1[t]).norm() < 1e-12);
  // Common draws are today's: derive_seed(seed, k) at every point.
  const HumanSettings& hs = common.grid[0].settings.human;
  CHECK(c1.h == sample_human(hs.process, hs.schedule(), 20, derive_seed(common.seed, 3)).h);
  CHECK(load_experiment(cfg, {{"human.draws", "common"}}).identity.fingerprint == common.identity.fingerprint);

  const Experiment indep = load_experiment(cfg, {{"human.draws", "independent"}});
  CHECK(indep.draws == HumanDraws::independent);
  CHECK(indep.identity.differences(common.identity) == std::vector<std::string>{"human.draws"});
  const auto [i1, i4] = paths(indep, 3);
  const auto v1 = steps(i1, mu), v4 = steps(i4, mu);
  CHECK((v4[0] - 2 * v1[0]).norm() > 1e-6);  // q = 4 draws its own normals
  CHECK((v1[0] - w1[0]).norm() > 1e-6);      // and q = 1 not the common ones
  CHECK(paths(indep, 4).first.h != i1.h);    // another trial, another path
  // A one-point run with --set draws as its row of the grid.
  const Experiment one = load_experiment(small_config(dir, 20), {{"human.draws", "independent"}, {"human.scale", "4"}});
  const auto one_points = prepare_points(one);
  CHECK(human_for_trial(one, one_points[0], 3).h == i4.h);
  // The manifest says which rule drew the humans.
  RunInfo info;
  info.resolved = indep.resolved;
  CHECK_THAT(format_manifest(make_table(indep), info), Contains("its own at every grid point"));
  info.resolved = common.resolved;
  CHECK_THAT(format_manifest(make_table(common), info), Contains("the same for every grid point"));
  // Another value is refused, naming the key and what it accepts.
  CHECK_THROWS_WITH(load_experiment(cfg, {{"human.draws", "shared"}}),
                    Contains("human.draws must be one of common | independent, got shared"));
}

TEST_CASE("independent draws depend on every label of a point, each axis by its typed value", "[runner]") {
  const auto dir = fresh_dir("draws_labels");
  {
    std::ifstream in(kSrc + "/data/trajectories/B.csv");
    std::ofstream out(dir / "B.csv");
    std::string line;
    for (int i = 0; i < 22 && std::getline(in, line); ++i) out << line << "\n";
  }
  // Two values of each label: trajectory, Q, q and another axis (controller.R).
  const auto cfg = small_config(dir, 20,
                                "sweep: {trajectory: [A, B], controller.Q: [10000, 5000], human.scale: [1, 2], "
                                "controller.R: [1, 2]}");
  const std::vector<Override> both = {
      {"trajectories", fmt::format("{{A: {}, B: {}}}", (dir / "A.csv").string(), (dir / "B.csv").string())}};
  std::vector<Override> indep = both;
  indep.push_back({"human.draws", "independent"});
  const Experiment e = load_experiment(cfg, indep);
  REQUIRE(e.grid.size() == 16);
  // Every point its own stream: points that differ in one label only (the first, the
  // last or one between) draw differently.
  std::set<std::uint64_t> streams;
  for (const auto& gp : e.grid) streams.insert(draw_stream(e, gp));
  CHECK(streams.size() == 16);
  const auto points = prepare_points(e);
  // Points 0 and 8 differ in the trajectory alone, 0 and 1 in R alone.
  REQUIRE(point_labels(e.grid[0]) == std::vector<std::string>{"A", "10000", "1", "1"});
  REQUIRE(point_labels(e.grid[8]) == std::vector<std::string>{"B", "10000", "1", "1"});
  REQUIRE(point_labels(e.grid[1]) == std::vector<std::string>{"A", "10000", "1", "2"});
  CHECK(human_for_trial(e, points[0], 2).h != human_for_trial(e, points[8], 2).h);
  CHECK(human_for_trial(e, points[0], 2).h != human_for_trial(e, points[1], 2).h);
  // Common draws: one stream for all.
  const Experiment common = load_experiment(cfg, both);
  for (const auto& gp : common.grid) CHECK(draw_stream(common, gp) == 0);
}

TEST_CASE("independent draws: a one-point run reproduces its grid row however the swept value is spelt",
          "[runner]") {
  const auto dir = fresh_dir("draws_spelling");
  // controller.R, a real, and simulation.unreachable_steps, an integer: axes other than Q and q.
  const auto cfg = small_config(dir, 20, "sweep: {controller.R: [1, 0.20], simulation.unreachable_steps: [05, 7]}");
  const Override indep{"human.draws", "independent"};
  const Experiment grid = load_experiment(cfg, {indep});
  REQUIRE(grid.grid.size() == 4);
  REQUIRE(grid.grid[2].coordinates[0].value == "0.20");
  REQUIRE(grid.grid[2].coordinates[1].value == "05");
  const HumanPath row = human_for_trial(grid, prepare_points(grid)[2], 3);
  for (const char* R : {"0.2", "0.20", "2e-1", "0.200"})
    for (const char* steps : {"5", "05", "005"}) {
      INFO("controller.R=" << R << ", simulation.unreachable_steps=" << steps);
      const Experiment one =
          load_experiment(cfg, {indep, {"controller.R", R}, {"simulation.unreachable_steps", steps}});
      REQUIRE(one.grid.size() == 1);
      CHECK(draw_stream(one, one.grid[0]) == draw_stream(grid, grid.grid[2]));
      CHECK(human_for_trial(one, prepare_points(one)[0], 3).h == row.h);
    }
  // Another value draws otherwise.
  const Experiment other = load_experiment(cfg, {indep, {"controller.R", "0.3"}, {"simulation.unreachable_steps", "5"}});
  CHECK(human_for_trial(other, prepare_points(other)[0], 3).h != row.h);
}

TEST_CASE("a controller refused before the run names the grid point it is refused at", "[runner][errors]") {
  const auto dir = fresh_dir("prerun_point");
  // theta = 0.1 is below the last stage's breakdown at q = 1 (0.16) and above it at q = 4 (0.04).
  const Experiment e = load_experiment(
      small_config(dir, 5,
                   "controllers: {r: {kind: leqg, theta: 0.1}, nbhu: {kind: ua_dare, belief: none}}\n"
                   "baseline: nbhu\nsweep: {human.scale: [1, 4]}\n"));
  try {
    run_experiment(e, RunOptions{});
    FAIL("no error");
  } catch (const Error& ex) {
    CHECK(ex.exit_status() == 2);
    CHECK_THAT(std::string(ex.what()),
               Catch::StartsWith("grid point 1, human.scale = 4: controllers.r.theta: 0.1 is past the breakdown value 0.04"));
  }
  // One point: the message as the kind words it.
  const Experiment one = load_experiment(small_config(dir, 5,
                                                      "controllers: {r: {kind: leqg, theta: 0.1}, nbhu: {kind: "
                                                      "ua_dare, belief: none}}\nbaseline: nbhu\n"),
                                         {{"human.scale", "4"}});
  CHECK_THROWS_WITH(run_experiment(one, RunOptions{}), Catch::StartsWith("controllers.r.theta: 0.1 is past"));
}

TEST_CASE("a run is flagged unreachable after more than unreachable_steps far steps in a row, not at exactly that many",
          "[loop][unreachable]") {
  const World w = world(30);
  Idle idle;
  // The robot stays where it starts; the nominal jumps 0.2 m away (beyond the 0.1 m
  // threshold) for `far` consecutive steps from t = 4, and back. The human holds still.
  const Vec6 s0 = w.robot.pose(default_initial_state());
  const HumanPath still{std::vector<Vec3>(31, Vec3::Zero())};
  LoopSettings loop = w.loop;
  loop.unreachable_error = 0.1;
  loop.unreachable_steps = 5;
  auto outcome = [&](int far, double jump) {
    Trajectory r{"jump", std::vector<Vec6>(31, s0)};
    for (int t = 4; t < 4 + far; ++t) r.poses[static_cast<std::size_t>(t)](0) += jump;
    TrialOutcome o;
    simulate(w.robot, *kinematic(w.robot), default_initial_state(), r, still, loop, idle, nullptr, &o);
    return o;
  };
  CHECK_FALSE(outcome(5, 0.2).unreachable);  // exactly unreachable_steps far steps
  CHECK(outcome(6, 0.2).unreachable);        // one more
  CHECK(outcome(6, 0.2).max_position_error == Approx(0.2).epsilon(1e-12));
  CHECK_FALSE(outcome(20, 0.1).unreachable);  // at the threshold is not above it
  CHECK(outcome(20, 0.1 + 1e-9).unreachable);
  // Two runs of 5 with a near step between them are two runs, not one of 10.
  Trajectory split{"split", std::vector<Vec6>(31, s0)};
  for (int t : {4, 5, 6, 7, 8, 10, 11, 12, 13, 14}) split.poses[static_cast<std::size_t>(t)](0) += 0.2;
  TrialOutcome o;
  simulate(w.robot, *kinematic(w.robot), default_initial_state(), split, still, loop, idle, nullptr, &o);
  CHECK_FALSE(o.unreachable);
}

// ---------------------------------------------------------------------------------------
// Any robot: the example fixed-base arms of configs/robots/ through the whole loop

namespace {
// The kinematic plant of a point, recording that the base never moves.
class BaseWatch final : public Plant {
 public:
  explicit BaseWatch(std::unique_ptr<Plant> inner) : inner_(std::move(inner)) {}
  void reset(const RobotState& initial) override {
    inner_->reset(initial);
    start_ = initial;
  }
  bool step(const VecU& u, double tau, VecU& executed, std::span<double> d) override {
    inputs_ = static_cast<int>(u.size());
    const bool limited = inner_->step(u, tau, executed, d);
    moved_ = moved_ || state().theta[0] != start_.theta[0] || state().base != start_.base;
    joints_moved_ = joints_moved_ || state().theta.tail(state().theta.size() - 1) != start_.theta.tail(start_.theta.size() - 1);
    return limited;
  }
  const RobotState& state() const override { return inner_->state(); }
  bool moved_ = false, joints_moved_ = false;
  int inputs_ = 0;

 private:
  std::unique_ptr<Plant> inner_;
  RobotState start_;
};
}  // namespace

TEST_CASE("a 7-joint and a 6-joint fixed-base arm run the BHU/N-BHU comparison and never move their base",
          "[loop][shapes]") {
  struct Arm {
    const char* config;
    int joints;
  };
  for (const Arm arm : {Arm{"panda", 7}, Arm{"ur5", 6}}) {
    CAPTURE(arm.config);
    const Experiment e = load_experiment(kSrc + "/configs/robots/" + arm.config + ".yaml",
                                         {{"trials", "4"}});
    const auto points = prepare_points(e);
    REQUIRE(points.size() == 6);  // Q x q; point 0: Q = 10000, q = 1
    REQUIRE(points[0].robot.dims() == (RobotDims{0, arm.joints}));
    REQUIRE(e.grid[0].settings.controller.weights.R.rows() == arm.joints);
    const auto controllers = make_controllers(points[0]);
    REQUIRE(controllers.size() == 2);  // bhu, nbhu
    double bhu = 0.0, nbhu = 0.0;
    for (int t = 0; t < 4; ++t) {
      const HumanPath h = human_for_trial(e, points[0], t);
      for (std::size_t c = 0; c < 2; ++c) {
        BaseWatch plant(make_plant(points[0]));
        Trace trace;
        TrialOutcome o;
        const double cost = simulate(points[0].robot, plant, e.grid[0].settings.initial, points[0].nominal, h,
                                     points[0].loop, *controllers[c], &trace, &o);
        CHECK(std::isfinite(cost));
        CHECK_FALSE(o.unreachable);
        CHECK(o.max_position_error < 0.05);  // the transport stays within reach
        CHECK(plant.inputs_ == arm.joints);
        CHECK_FALSE(plant.moved_);
        CHECK(plant.joints_moved_);
        CHECK(trace.inputs == arm.joints);
        REQUIRE(trace.steps.size() == static_cast<std::size_t>(points[0].loop.steps));
        CHECK(trace.steps.back().u.size() == arm.joints);
        (c == 0 ? bhu : nbhu) += cost;
      }
    }
    CHECK(bhu < nbhu);  // the paper's claim holds on the arm too
    // The per-step file has u1..un and no more.
    const std::string csv = format_steps_csv([&] {
      Trace trace;
      BaseWatch plant(make_plant(points[0]));
      simulate(points[0].robot, plant, e.grid[0].settings.initial, points[0].nominal, human_for_trial(e, points[0], 0),
               points[0].loop, *controllers[0], &trace);
      return trace;
    }());
    const std::string header = csv.substr(0, csv.find('\n'));
    CHECK_THAT(header, Catch::Contains(fmt::format(",u{},stage_cost", arm.joints)));
    CHECK_THAT(header, !Catch::Contains(fmt::format(",u{},", arm.joints + 1)));
  }
}

TEST_CASE("the Fetch's per-step header keeps u1..u9", "[report][shapes]") {
  Trace trace;
  trace.inputs = 9;
  const std::string csv = format_steps_csv(trace);
  CHECK_THAT(csv, Catch::Contains(",e_yaw,u1,u2,u3,u4,u5,u6,u7,u8,u9,stage_cost,"));
}
