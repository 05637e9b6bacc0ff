// One test, every variant: a factory of every registered controller kind, each built with
// representative parameters, and the properties every kind must have, run over all of
// them. A kind added to the registry without a case here fails the first test.
#include <algorithm>
#include <bit>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "controllers/registry.hpp"
#include "experiment/simulate.hpp"
#include "output/report.hpp"
#include "plants/mujoco.hpp"
#include "plants/plant.hpp"
#include "specs.hpp"
#include "world/human.hpp"
#include "world/trajectory.hpp"

#include "alloc_counter.hpp"  // heap allocations counted (this executable's one copy)

using namespace uampc;

namespace {

const std::string kSrc = UAMPC_SOURCE_DIR;

struct World {
  Robot robot;
  Trajectory nominal;
  HumanPath human, other;  // two draws of the paper's human
  LoopSettings loop;
  ControllerContext context;
};

World world(int steps) {
  RobotSpec spec;
  spec.urdf = kSrc + "/data/fetch.urdf";
  World w{Robot::load(spec), read_trajectory(kSrc + "/data/trajectories/A.csv", "A"), {}, {}, {}, {}};
  w.loop.steps = steps;
  w.loop.score.Q = 10000.0 * Mat6::Identity();
  const Vec3 mu(0.0052, 0.0047, 0.0021);
  const Mat3 sigma = Vec3(0.014 * 0.014, 0.025 * 0.025, 0.01 * 0.01).asDiagonal();
  w.human = sample_human(HumanProcess::random_walk, mu, sigma, steps, 5);
  w.other = sample_human(HumanProcess::random_walk, mu, sigma, steps, 6);
  w.context.weights = w.loop.score;
  w.context.model = HumanBelief{mu, sigma};
  w.context.limits = w.robot.limits();
  return w;
}

ControllerSpec with(std::string_view kind, const std::vector<std::pair<std::string, ParamValue>>& values) {
  return testing::with_params(spec_with_defaults(*find_controller_kind(kind), "c"), values);
}

const BeliefSpec kNone{BeliefSpec::Source::none, {}};
const BeliefSpec kOnline{BeliefSpec::Source::online, {}};

struct Case {
  std::string label;
  ControllerSpec spec;
  // The kind's documented equivalence, where it has one: a spec that must give the same
  // trace bit for bit, and the context it runs in.
  std::optional<ControllerSpec> same_as;
  std::function<ControllerContext(const ControllerContext&)> same_context;
};

// Every registered kind, with representative parameters.
std::vector<Case> cases() {
  auto unlimited = [](const ControllerContext& c) {
    ControllerContext free = c;
    free.limits = PlantLimits{};
    return free;
  };
  std::vector<Case> out;
  out.push_back({"ua_dare, model", with("ua_dare", {}), {}, {}});
  out.push_back({"ua_dare, none", with("ua_dare", {{"belief", kNone}}), {}, {}});
  out.push_back({"ua_dare, online", with("ua_dare", {{"belief", kOnline}}), {}, {}});
  out.push_back({"ua_dare, predicted-cost poses", with("ua_dare", {{"pose.score", std::string("predicted_cost")}}), {}, {}});
  // pose.score none: no pose choice, whatever the other pose parameters say.
  out.push_back({"ua_dare, score none with other pose settings",
                 with("ua_dare", {{"pose.every", 3LL}, {"pose.reach", 0.5}, {"pose.gain", 4.0}}), with("ua_dare", {}),
                 {}});
  out.push_back({"ua_mpc_box, model", with("ua_mpc_box", {}), {}, {}});
  out.push_back({"ua_mpc_box, manipulability poses, online",
                 with("ua_mpc_box", {{"pose.score", std::string("manipulability")}, {"belief", kOnline}}), {}, {}});
  // Without limits the constrained MPC is the ua-DARE.
  out.push_back({"ua_mpc_box without limits", with("ua_mpc_box", {{"margin", 0.1}}), with("ua_dare", {}), unlimited});
  // theta = 0 is the ua-DARE (its diagnostics aside: compared on the trace's records).
  out.push_back({"leqg, theta 0", with("leqg", {}), with("ua_dare", {}), {}});
  out.push_back({"leqg, theta 1e-5", with("leqg", {{"theta", 1e-5}}), {}, {}});
  out.push_back({"leqg, auto_fraction 0.5, online", with("leqg", {{"auto_fraction", 0.5}, {"belief", kOnline}}), {}, {}});
  return out;
}

const std::vector<std::string> kBaseColumns = {
    "t",       "x",       "y",       "z",       "roll",      "pitch",       "yaw",          "nominal_x",
    "nominal_y", "nominal_z", "nominal_roll", "nominal_pitch", "nominal_yaw", "ref_x", "ref_y", "ref_z",
    "ref_roll", "ref_pitch", "ref_yaw", "e_x", "e_y", "e_z", "e_roll", "e_pitch", "e_yaw", "u1", "u2", "u3",
    "u4", "u5", "u6", "u7", "u8", "u9", "stage_cost", "cumulative_cost", "stage_tracking", "stage_effort"};

// The kinematic plant with the limits ignored, as in Table I.
std::unique_ptr<Plant> plant(const Robot& robot) {
  RobotSpec settings = robot.spec();
  settings.enforce_limits = false;
  return make_plant(robot, settings);
}

// One run of `ctrl` on a fresh plant.
double run(const World& w, const HumanPath& human, Controller& ctrl, Trace* trace = nullptr) {
  const auto p = plant(w.robot);
  return simulate(w.robot, *p, default_initial_state(), w.nominal, human, w.loop, ctrl, trace);
}

bool same_records(const Trace& a, const Trace& b) {
  if (a.steps.size() != b.steps.size()) return false;
  for (std::size_t i = 0; i < a.steps.size(); ++i) {
    const StepRecord &x = a.steps[i], &y = b.steps[i];
    if (x.u != y.u || x.pose != y.pose || x.cumulative_cost != y.cumulative_cost) return false;
  }
  return true;
}

// The trace's bits, diagnostics included (NaN compared as a value).
bool same_bits(const Trace& a, const Trace& b) {
  if (!same_records(a, b) || a.values.size() != b.values.size()) return false;
  for (std::size_t i = 0; i < a.values.size(); ++i)
    if (std::memcmp(&a.values[i], &b.values[i], sizeof(double)) != 0) return false;
  return true;
}

}  // namespace

TEST_CASE("the kind factory covers every registered kind", "[kinds]") {
  std::set<std::string> covered;
  for (const auto& c : cases()) covered.insert(c.spec.kind);
  for (const auto& k : controller_kinds()) {
    INFO("kind " << k.kind << " has no case in tests/test_kinds.cpp");
    CHECK(covered.count(k.kind) == 1);
  }
}

TEST_CASE("every kind reads each declared parameter into its own setting and back", "[kinds][params]") {
  for (const auto& kind : controller_kinds()) {
    INFO("kind " << kind.kind);
    REQUIRE(kind.make);
    REQUIRE(kind.reread);
    const ControllerSpec defaults = spec_with_defaults(kind, "c");
    CHECK(kind.reread(defaults) == defaults.params);
    std::set<std::string> names;
    for (std::size_t i = 0; i < kind.params.size(); ++i) {
      const ParamSpec& p = kind.params[i];
      INFO("parameter " << p.name);
      CHECK(names.insert(p.name).second);
      CHECK_FALSE(p.doc.empty());
      // A value other than the default, within the declared range.
      ParamValue v = p.fallback;
      switch (p.type) {
        case ParamType::real:
          v = std::get<double>(p.fallback) == p.min ? std::min(p.max, p.min + 0.5) : p.min;
          break;
        case ParamType::integer:
          v = std::get<long long>(p.fallback) == static_cast<long long>(p.min) ? static_cast<long long>(p.min) + 1
                                                                                 : static_cast<long long>(p.min);
          break;
        case ParamType::boolean: v = !std::get<bool>(p.fallback); break;
        case ParamType::choice: v = p.choices.back() == std::get<std::string>(p.fallback) ? p.choices.front() : p.choices.back(); break;
        case ParamType::belief: v = kOnline; break;
      }
      REQUIRE_FALSE(v == p.fallback);
      ControllerSpec changed = defaults;
      changed.params[i].second = v;
      // Bound to the wrong member, or two keys to one member, the change lands elsewhere
      // or is lost.
      CHECK(kind.reread(changed) == changed.params);
    }
  }
}

TEST_CASE("every kind: deterministic, reset per trial, no allocation per step, diagnostics declared and filled",
          "[kinds]") {
  const World w = world(40);
  for (const auto& c : cases()) {
    INFO("case " << c.label);
    const auto ctrl = make_controller(c.spec, w.context);
    const DiagnosticList& declared = ctrl->diagnostics();
    REQUIRE(declared.size() <= kMaxDiagnostics);
    std::set<std::string> names(kBaseColumns.begin(), kBaseColumns.end());
    for (const auto& d : declared) {
      INFO("diagnostic " << d.name);
      CHECK(names.insert(d.name).second);  // unique, and no clash with the base columns
      CHECK_FALSE(d.unit.empty());
      CHECK_FALSE(d.doc.empty());
    }

    // Reset per trial: a trial on another human in between changes nothing.
    Trace first, between, again;
    const double cost = run(w, w.human, *ctrl, &first);
    run(w, w.other, *ctrl, &between);
    const double cost_again = run(w, w.human, *ctrl, &again);
    CHECK(std::isfinite(cost));
    CHECK(cost == cost_again);
    CHECK(same_bits(first, again));
    CHECK_FALSE(same_records(first, between));

    // Declared diagnostics present in the trace and the file, and filled at every step (the
    // loop sets NaN before each plan): finite, or infinite where the declaration says so.
    REQUIRE(first.columns.size() == declared.size());
    REQUIRE(first.values.size() == first.steps.size() * declared.size());
    for (std::size_t i = 0; i < first.values.size(); ++i) {
      const double v = first.values[i];
      const DiagnosticSpec& d = declared[i % declared.size()];
      INFO("diagnostic " << d.name << " at step " << i / declared.size() << ": " << v);
      CHECK_FALSE(std::isnan(v));
      if (std::isinf(v)) CHECK(d.doc.find("inf") != std::string::npos);
    }
    const std::string csv = format_steps_csv(first);
    std::string header = "stage_effort";
    for (const auto& d : declared) header += "," + d.name;
    CHECK(csv.substr(0, csv.find('\n')).ends_with(header));

    // No allocation in a trial once the controller has run one (the loop and the plant
    // included).
    const auto counted_plant = plant(w.robot);
    uampc::testing::AllocationCounter counter;
    const double counted = simulate(w.robot, *counted_plant, default_initial_state(), w.nominal, w.human, w.loop, *ctrl);
    CHECK(counter.stop() == 0);
    CHECK(counted == cost);

    // Determinism across threads: controllers of the same spec on two threads at once.
    Trace t1, t2;
    double c1 = 0, c2 = 0;
    {
      const auto a = make_controller(c.spec, w.context), b = make_controller(c.spec, w.context);
      std::thread x([&] { c1 = run(w, w.human, *a, &t1); });
      std::thread y([&] { c2 = run(w, w.human, *b, &t2); });
      x.join();
      y.join();
    }
    CHECK(c1 == cost);
    CHECK(c2 == cost);
    CHECK(same_bits(t1, first));
    CHECK(same_bits(t2, first));

    // The documented equivalence.
    if (c.same_as) {
      const ControllerContext context = c.same_context ? c.same_context(w.context) : w.context;
      Trace x, y;
      const double cx = run(w, w.human, *make_controller(c.spec, context), &x);
      const double cy = run(w, w.human, *make_controller(*c.same_as, context), &y);
      CHECK(cx == cy);
      CHECK(same_records(x, y));
    }
  }
}

TEST_CASE("leqg records the theta it planned with, and under auto_fraction the breakdown value it is a share of",
          "[kinds][leqg]") {
  const World w = world(20);
  Trace fixed, share;
  run(w, w.human, *make_controller(with("leqg", {{"theta", 1e-5}}), w.context), &fixed);
  REQUIRE(fixed.column("theta") == 0);
  CHECK(fixed.column("theta_breakdown") == -1);
  for (std::size_t i = 0; i < fixed.steps.size(); ++i) CHECK(fixed.value(i, "theta") == 1e-5);

  run(w, w.human, *make_controller(with("leqg", {{"auto_fraction", 0.25}}), w.context), &share);
  REQUIRE(share.column("theta") == 0);
  REQUIRE(share.column("theta_breakdown") == 1);
  std::set<double> seen;
  for (std::size_t i = 0; i < share.steps.size(); ++i) {
    const double theta = share.value(i, "theta"), b = share.value(i, "theta_breakdown");
    CHECK(b > 0.0);
    CHECK(theta == 0.25 * b);
    seen.insert(b);
  }
  CHECK(seen.size() > 1);  // recomputed at every plan, as the pose moves B
}

TEST_CASE("leqg with a singular Sigma (a human who moves only in a plane) is the limit of a thin third axis",
          "[kinds][leqg]") {
  const World w = world(30);
  auto belief = [](double sd_z) {
    BeliefSpec b{BeliefSpec::Source::given, {}};
    b.given.mu = Vec3(0.0052, 0.0047, 0.0);
    b.given.sigma = Vec3(0.014 * 0.014, 0.025 * 0.025, sd_z * sd_z).asDiagonal();
    return b;
  };
  for (const auto& extra : std::vector<std::pair<std::string, ParamValue>>{{"auto_fraction", 0.5}, {"theta", 1e-3}}) {
    INFO(extra.first);
    Trace flat, thin;
    const double cf = run(w, w.human, *make_controller(with("leqg", {{"belief", belief(0.0)}, extra}), w.context), &flat);
    const double ct = run(w, w.human, *make_controller(with("leqg", {{"belief", belief(1e-7)}, extra}), w.context), &thin);
    REQUIRE(std::isfinite(cf));
    CHECK(cf == Approx(ct).epsilon(1e-9));
    for (std::size_t i = 0; i < flat.steps.size(); ++i) {
      const Vec9 &a = flat.steps[i].u, &b = thin.steps[i].u;
      CHECK((a - b).norm() <= 1e-9 * (1.0 + b.norm()));
    }
    // The risk term acts: theta > 0 moves the control off the ua-DARE's.
    Trace dare;
    run(w, w.human, *make_controller(with("ua_dare", {{"belief", belief(0.0)}}), w.context), &dare);
    CHECK(flat.steps[5].u != dare.steps[5].u);
  }
}

TEST_CASE("a run's trace holds the controller's diagnostics, then the plant's, each in its own column", "[kinds][plant]") {
  const World w = world(12);
  // A plant that reports the step count and the norm of the input it executed, around the
  // kinematic plant; a clash of names with the controller's is refused.
  class Counting final : public Plant {
   public:
    Counting(std::unique_ptr<Plant> inner, std::string name) : inner_(std::move(inner)) {
      list_ = {{std::move(name), "1", "steps since reset"}, {"executed_norm", "rad/s", "|u| as executed"}};
    }
    void reset(const RobotState& x) override {
      inner_->reset(x);
      steps_ = 0;
    }
    bool step(const VecU& u, double tau, VecU& executed, std::span<double> d) override {
      const bool limited = inner_->step(u, tau, executed, {});
      d[0] = ++steps_;
      d[1] = executed.norm();
      return limited;
    }
    const RobotState& state() const override { return inner_->state(); }
    const DiagnosticList& diagnostics() const override { return list_; }

   private:
    std::unique_ptr<Plant> inner_;
    DiagnosticList list_;
    int steps_ = 0;
  };
  const auto ctrl = make_controller(with("leqg", {{"auto_fraction", 0.25}}), w.context);
  Counting counting(plant(w.robot), "plant_steps");
  Trace t;
  simulate(w.robot, counting, default_initial_state(), w.nominal, w.human, w.loop, *ctrl, &t);
  REQUIRE(t.columns.size() == 4);
  CHECK(t.columns[0].name == "theta");
  CHECK(t.columns[1].name == "theta_breakdown");
  CHECK(t.columns[2].name == "plant_steps");
  CHECK(t.columns[3].name == "executed_norm");
  for (std::size_t i = 0; i < t.steps.size(); ++i) {
    CHECK(t.value(i, "plant_steps") == static_cast<double>(i + 1));
    CHECK(t.value(i, "executed_norm") == t.steps[i].u.norm());
    CHECK(t.value(i, "theta") == 0.25 * t.value(i, "theta_breakdown"));
  }
  const std::string csv = format_steps_csv(t);
  CHECK(csv.substr(0, csv.find('\n')).ends_with(",stage_effort,theta,theta_breakdown,plant_steps,executed_norm"));

  Counting clash(plant(w.robot), "theta");
  CHECK_THROWS_WITH(simulate(w.robot, clash, default_initial_state(), w.nominal, w.human, w.loop, *ctrl, &t),
                    Catch::Contains("both declare a diagnostic 'theta'"));
}

namespace {

// Every plant kind with representative settings: as in Table I (robot.limits ignore), the
// kinematic plant, and the MuJoCo plant with its defaults (gravity on).
struct PlantCase {
  std::string label;
  RobotSpec settings;
};
std::vector<PlantCase> plant_cases(const Robot& robot) {
  std::vector<PlantCase> out;
  RobotSpec kinematic = robot.spec();
  kinematic.enforce_limits = false;
  out.push_back({"kinematic", kinematic});
  RobotSpec physics = kinematic;
  physics.plant = "mujoco";
  physics.mujoco.model = kSrc + "/data/fetch_mujoco.xml";
  out.push_back({"mujoco", physics});
  RobotSpec coupled = physics;
  coupled.mujoco.coupling = "spring";
  out.push_back({"mujoco, human coupled by a spring", coupled});
  return out;
}

// A plant around another that records, after every step, the end-effector position its
// own physics gives (for the MuJoCo plant: MuJoCo's site, not uampc's kinematics).
class SitePoses final : public Plant {
 public:
  SitePoses(std::unique_ptr<Plant> inner, std::shared_ptr<const MujocoModel> model)
      : inner_(std::move(inner)), model_(std::move(model)) {}
  void reset(const RobotState& x) override {
    inner_->reset(x);
    sites.clear();
    hands.clear();
    states.clear();
  }
  bool step(const VecU& u, double tau, VecU& executed, std::span<double> d) override {
    const bool limited = inner_->step(u, tau, executed, d);
    sites.push_back(mujoco_site_transform(*model_, inner_->state()).translation());
    return limited;
  }
  void human_moves(const Vec6& now, const Vec6& next) override {
    inner_->human_moves(now, next);
    hands.push_back(now.head<3>());
    states.push_back(inner_->state());
  }
  const RobotState& state() const override { return inner_->state(); }
  const DiagnosticList& diagnostics() const override { return inner_->diagnostics(); }
  const DiagnosticList& measures() const override { return inner_->measures(); }
  void trial_measures(std::span<double> out) const override { inner_->trial_measures(out); }
  std::vector<Vec3> sites;
  std::vector<Vec3> hands;         // where the hand was at the start of each step
  std::vector<RobotState> states;  // the state at the start of each step

 private:
  std::unique_ptr<Plant> inner_;
  std::shared_ptr<const MujocoModel> model_;
};

// The tip's path of one run: s(1..T).
std::vector<Vec3> tip_path(const Trace& t) {
  std::vector<Vec3> p;
  for (const auto& s : t.steps) p.push_back(s.pose.head<3>());
  return p;
}

}  // namespace

TEST_CASE("every plant kind: deterministic across threads, reset per trial, no allocation per step, diagnostics filled",
          "[kinds][plant]") {
  const World w = world(60);
  const auto cs = plant_cases(w.robot);
  std::set<std::string> covered;
  for (const auto& c : cs) covered.insert(c.settings.plant);
  for (const auto& k : plant_kinds()) {
    INFO("plant kind " << k.kind << " needs a line in plant_cases()");
    CHECK(covered.count(k.kind) == 1);
  }
  for (const auto& c : cs) {
    INFO("plant " << c.label);
    const auto ctrl = make_controller(with("ua_dare", {}), w.context);
    auto run_on = [&](Plant& p, const HumanPath& human, Controller& k, Trace* t, TrialOutcome* o = nullptr) {
      return simulate(w.robot, p, default_initial_state(), w.nominal, human, w.loop, k, t, o);
    };
    const auto plant = make_plant(w.robot, c.settings);
    Trace first, between, again;
    TrialOutcome o_first, o_between, o_again;
    const double cost = run_on(*plant, w.human, *ctrl, &first, &o_first);
    run_on(*plant, w.other, *ctrl, &between, &o_between);
    const double cost_again = run_on(*plant, w.human, *ctrl, &again, &o_again);
    CHECK(std::isfinite(cost));
    CHECK(cost == cost_again);
    CHECK(same_bits(first, again));
    CHECK_FALSE(same_records(first, between));

    // The per-trial measures: the kind's list for these settings, each filled with a finite
    // value, NaN past them, and every sum started afresh at reset (the same trial again
    // gives the same bits, another trial other values).
    const DiagnosticList& measures = plant->measures();
    const DiagnosticList listed = plant_measures(c.settings);
    REQUIRE(measures.size() == listed.size());
    for (std::size_t k = 0; k < measures.size(); ++k) CHECK(measures[k].name == listed[k].name);
    for (std::size_t k = 0; k < kMaxMeasures; ++k) {
      INFO("measure " << (k < measures.size() ? measures[k].name : std::to_string(k)));
      if (k >= measures.size()) {
        CHECK(std::isnan(o_first.measures[k]));
        continue;
      }
      CHECK(std::isfinite(o_first.measures[k]));
      CHECK(o_first.measures[k] > 0.0);
      CHECK(std::bit_cast<std::uint64_t>(o_first.measures[k]) == std::bit_cast<std::uint64_t>(o_again.measures[k]));
      CHECK(o_between.measures[k] != o_first.measures[k]);
    }

    const DiagnosticList& declared = plant->diagnostics();
    REQUIRE(first.columns.size() == declared.size());
    for (std::size_t i = 0; i < first.values.size(); ++i) {
      INFO("diagnostic " << declared[i % declared.size()].name << " at step " << i / declared.size());
      CHECK(std::isfinite(first.values[i]));
    }

    // No allocation in a trial on a plant that has run one.
    uampc::testing::AllocationCounter counter;
    const double counted = run_on(*plant, w.human, *ctrl, nullptr);
    CHECK(counter.stop() == 0);
    CHECK(counted == cost);

    // Two plants of the same settings on two threads at once.
    Trace t1, t2;
    {
      const auto a = make_controller(with("ua_dare", {}), w.context), b = make_controller(with("ua_dare", {}), w.context);
      const auto pa = make_plant(w.robot, c.settings), pb = make_plant(w.robot, c.settings);
      std::thread x([&] { run_on(*pa, w.human, *a, &t1); });
      std::thread y([&] { run_on(*pb, w.human, *b, &t2); });
      x.join();
      y.join();
    }
    CHECK(same_bits(t1, first));
    CHECK(same_bits(t2, first));
  }
}

TEST_CASE("the MuJoCo plant over a Table I trial: no servo force past its limit, and the limits reached",
          "[kinds][plant][mujoco]") {
  const World w = world(400);
  RobotSpec settings = plant_cases(w.robot)[1].settings;
  REQUIRE(settings.plant == "mujoco");
  const auto plant = make_plant(w.robot, settings);
  const auto ctrl = make_controller(with("ua_dare", {}), w.context);
  Trace t;
  TrialOutcome o;
  simulate(w.robot, *plant, default_initial_state(), w.nominal, w.human, w.loop, *ctrl, &t, &o);
  double peak = 0.0;
  for (std::size_t i = 0; i < t.steps.size(); ++i) {
    const double ratio = t.value(i, "force_ratio");
    INFO("step " << i);
    CHECK(ratio <= 1.0);
    peak = std::max(peak, ratio);
  }
  // The trial drives some servo to its limit (the check above is not vacuous), and the
  // steps with a servo at its limit are counted as limited.
  CHECK(peak == 1.0);
  CHECK(o.limited_steps > 0);
}

TEST_CASE("the MuJoCo plant's per-trial measures are its physics, and the cost is scored on MuJoCo's own tip",
          "[kinds][plant][mujoco]") {
  const World w = world(120);
  const auto cs = plant_cases(w.robot);
  RobotSpec settings = cs[2].settings;
  REQUIRE(settings.mujoco.coupling == "spring");
  auto index = [](const DiagnosticList& l, std::string_view name) {
    for (std::size_t k = 0; k < l.size(); ++k)
      if (l[k].name == name) return k;
    FAIL("no measure " << name);
    return std::size_t{0};
  };
  auto run_at = [&](double timestep, Trace& t, TrialOutcome& o, std::vector<Vec3>* sites = nullptr,
                    std::vector<Vec3>* hands = nullptr, std::vector<RobotState>* states = nullptr) {
    RobotSpec r = settings;
    r.mujoco.timestep = timestep;
    SitePoses plant(make_plant(w.robot, r), load_mujoco_model(w.robot, r));
    const auto ctrl = make_controller(with("ua_dare", {}), w.context);
    simulate(w.robot, plant, default_initial_state(), w.nominal, w.human, w.loop, *ctrl, &t, &o);
    if (sites) *sites = plant.sites;
    if (hands) *hands = plant.hands;
    if (states) *states = plant.states;
    return plant.measures();
  };

  // At the default timestep (50 physics steps per control step): the trial's RMS values
  // are the RMS of the steps' RMS values, every step having the same physics steps.
  Trace t;
  TrialOutcome o;
  std::vector<Vec3> sites;
  const DiagnosticList m = run_at(0.002, t, o, &sites);
  auto rms_of = [&](const Trace& tr, std::string_view column) {
    double sq = 0.0;
    for (std::size_t i = 0; i < tr.steps.size(); ++i) sq += std::pow(tr.value(i, column), 2);
    return std::sqrt(sq / static_cast<double>(tr.steps.size()));
  };
  CHECK(o.measures[index(m, "torque_rms")] == Approx(rms_of(t, "servo_torque")).epsilon(1e-12));
  CHECK(o.measures[index(m, "interaction_rms")] == Approx(rms_of(t, "interaction_force")).epsilon(1e-12));
  double step_peak = 0.0;
  for (std::size_t i = 0; i < t.steps.size(); ++i) step_peak = std::max(step_peak, t.value(i, "interaction_force"));
  CHECK(o.measures[index(m, "interaction_peak")] >= step_peak);  // a step's largest force is at least its RMS
  CHECK(o.measures[index(m, "interaction_peak")] < 3.0 * step_peak);
  // The cost is scored on the pose MuJoCo's own kinematics gives the measured state.
  REQUIRE(sites.size() == t.steps.size());
  double apart = 0.0;
  for (std::size_t i = 0; i < sites.size(); ++i) apart = std::max(apart, (sites[i] - t.steps[i].pose.head<3>()).norm());
  CHECK(apart <= 1e-12);

  // One physics step per control step: the step's values are the physics step's, so the
  // peak is the largest step value, and the human's work is sum max(0, F . v_hand) tau,
  // with F the step's force and v_hand the hand's velocity from the trace's references.
  Trace t1;
  TrialOutcome o1;
  std::vector<Vec3> hands;
  std::vector<RobotState> starts;
  run_at(w.loop.tau, t1, o1, nullptr, &hands, &starts);
  // The force of each (single) physics step rebuilt from the states: the spring at the
  // step's start, K (hand - tip), and the damper at its end, B (v_hand - v_tip), with
  // v_tip the tip's velocity at the step's end velocities (the joints move by dt times
  // them), by central differences of uampc's kinematics.
  REQUIRE(hands.size() == t1.steps.size());
  REQUIRE(starts.size() == t1.steps.size());
  double worst = 0.0;
  for (std::size_t i = 0; i + 1 < starts.size(); ++i) {
    const RobotState &a = starts[i], &b = starts[i + 1];
    const double tau = w.loop.tau, h = 1e-6;
    RobotState up = a, down = a;
    up.theta += h * (b.theta - a.theta) / tau;
    up.base += h * (b.base - a.base) / tau;
    down.theta -= h * (b.theta - a.theta) / tau;
    down.base -= h * (b.base - a.base) / tau;
    const Vec3 v_tip = (w.robot.tip_transform(up).translation() - w.robot.tip_transform(down).translation()) / (2 * h);
    const Vec3 tip = w.robot.tip_transform(a).translation();
    const Vec3 v_hand = (hands[i + 1] - hands[i]) / tau;
    const Vec3 want = settings.mujoco.stiffness * (hands[i] - tip) + settings.mujoco.damping * (v_hand - v_tip);
    const Vec3 got(t1.value(i, "interaction_x"), t1.value(i, "interaction_y"), t1.value(i, "interaction_z"));
    worst = std::max(worst, (got - want).norm());
  }
  CHECK(worst < 1e-5);
  double peak = 0.0, work = 0.0;
  Vec3 hand = w.nominal.at(0).head<3>() + w.human.h[0];
  for (std::size_t i = 0; i < t1.steps.size(); ++i) {
    peak = std::max(peak, t1.value(i, "interaction_force"));
    const Vec3 f(t1.value(i, "interaction_x"), t1.value(i, "interaction_y"), t1.value(i, "interaction_z"));
    const Vec3 next = t1.steps[i].reference.head<3>();
    work += std::max(0.0, f.dot(next - hand));  // (F . v_hand) tau, v_hand = (next - hand) / tau
    hand = next;
  }
  CHECK(o1.measures[index(m, "interaction_peak")] == Approx(peak).epsilon(1e-12));
  // ... and the norm of the joints' torques is the step's servo_torque.
  for (std::size_t i = 0; i < t1.steps.size(); ++i) {
    double sq = 0.0;
    for (const auto& joint : w.robot.joints()) sq += std::pow(t1.value(i, "torque_" + joint.name), 2);
    CHECK(std::sqrt(sq) == Approx(t1.value(i, "servo_torque")).epsilon(1e-12));
  }
  CHECK(o1.measures[index(m, "human_work")] == Approx(work).epsilon(1e-9));
  CHECK(work > 0.0);

  // Work is energy: halving the timestep leaves it (and the RMS values) nearly unchanged, so
  // a sum that forgot the timestep, or counted a step twice, is caught.
  Trace th;
  TrialOutcome oh;
  run_at(0.001, th, oh);
  for (const char* name : {"torque_rms", "actuator_work", "interaction_rms", "human_work"}) {
    INFO(name << ": " << o.measures[index(m, name)] << " at 2 ms, " << oh.measures[index(m, name)] << " at 1 ms");
    CHECK(oh.measures[index(m, name)] == Approx(o.measures[index(m, name)]).epsilon(0.05));
  }
}

TEST_CASE("the MuJoCo plant approaches the kinematic plant as its servos become ideal (gravity off, no coupling)",
          "[kinds][plant][mujoco]") {
  // The first 300 steps of a Table I trial: no joint reaches its position range there
  // (checked below), where the idealised plant (limits ignored) runs on and MuJoCo's
  // joint limits stop the arm.
  const World w = world(300);
  const auto cs = plant_cases(w.robot);
  // Ideal servos are stiff and unbounded: the shipped model with every force limit 1000
  // times the Fetch's (with the Fetch's limits the base and arm cannot follow the steps of
  // Table I's commands: docs/physics.md).
  const auto dir = std::filesystem::temp_directory_path() / ("uampc_convergence_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto unbounded = dir / "unbounded.xml";
  {
    std::ifstream in(kSrc + "/data/fetch_mujoco.xml");
    std::stringstream text;
    text << in.rdbuf();
    std::string model = text.str(), out;
    const std::regex range("forcerange=\"(\\S+) (\\S+)\"");
    std::size_t last = 0, ranges = 0;
    for (auto it = std::sregex_iterator(model.begin(), model.end(), range); it != std::sregex_iterator(); ++it) {
      out += model.substr(last, static_cast<std::size_t>(it->position()) - last);
      out += fmt::format("forcerange=\"{} {}\"", 1000 * std::stod((*it)[1]), 1000 * std::stod((*it)[2]));
      last = static_cast<std::size_t>(it->position() + it->length());
      ++ranges;
    }
    out += model.substr(last);
    REQUIRE(ranges == 10);
    std::ofstream(unbounded) << out;
  }
  const auto ideal = make_plant(w.robot, cs.front().settings);
  Trace reference;
  {
    const auto ctrl = make_controller(with("ua_dare", {}), w.context);
    simulate(w.robot, *ideal, default_initial_state(), w.nominal, w.human, w.loop, *ctrl, &reference);
  }
  const auto want = tip_path(reference);
  // servo_gain 1, 4, ..., 1024: each servo's time constant shrinks fourfold per stage.
  const std::vector<double> sequence = {1.0, 4.0, 16.0, 64.0, 256.0, 1024.0};
  std::vector<double> gaps;
  for (const double gain : sequence) {
    RobotSpec settings = cs[1].settings;
    REQUIRE(settings.mujoco.coupling == "none");
    settings.mujoco.gravity = false;
    settings.mujoco.servo_gain = gain;
    settings.mujoco.model = unbounded;
    const auto plant = make_plant(w.robot, settings);
    const auto ctrl = make_controller(with("ua_dare", {}), w.context);
    Trace t;
    TrialOutcome o;
    simulate(w.robot, *plant, default_initial_state(), w.nominal, w.human, w.loop, *ctrl, &t, &o);
    const auto got = tip_path(t);
    REQUIRE(got.size() == want.size());
    double gap = 0.0;
    for (std::size_t i = 0; i < got.size(); ++i) gap = std::max(gap, (got[i] - want[i]).norm());
    CHECK(o.limited_steps == 0);  // no servo at its force limit, no joint at its range
    gaps.push_back(gap);
  }
  std::string shown;
  for (std::size_t i = 0; i < gaps.size(); ++i) shown += fmt::format(" {}: {:.3g} m", sequence[i], gaps[i]);
  INFO("largest tip distance per servo_gain" << shown);
  for (std::size_t i = 1; i < gaps.size(); ++i) CHECK(gaps[i] < gaps[i - 1]);
  CHECK(gaps.back() <= 1e-3);
  CHECK(gaps.front() > 10 * gaps.back());  // the default servo is visibly not the ideal plant
  std::filesystem::remove_all(dir);
}
