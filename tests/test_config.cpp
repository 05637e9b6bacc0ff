// Experiment files: parsed values, defaults, relative paths, sweep expansion, --set, the
// resolved dump, and the text of every error (file, line:col, key, suggestion).
#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <numbers>
#include <optional>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <type_traits>
#include <variant>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include "angles.hpp"
#include "config/config.hpp"
#include "config/config_schema.hpp"
#include "config/expand.hpp"
#include "controllers/registry.hpp"
#include "plants/mujoco_files.hpp"
#include "plants/plant.hpp"
#include "error.hpp"
#include "experiment/results.hpp"
#include "output/names.hpp"
#include "numbers.hpp"
#include "suggest.hpp"
#include "world/data_dir.hpp"
#include "world/trajectory.hpp"
#include "robot/robot.hpp"

namespace fs = std::filesystem;
using namespace uampc;
using Catch::Matchers::Contains;
using Catch::Matchers::EndsWith;
using Catch::Matchers::StartsWith;

namespace {

// A fresh directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    path_ = fs::temp_directory_path() /
            fmt::format("uampc_test_config_{}_{}", ::getpid(), counter++);
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& rel) const { return path_ / rel; }

 private:
  fs::path path_;
};

void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << text;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A straight-line trajectory of T steps, r(0..T), offset by `x0` so files differ.
void write_trajectory(const fs::path& p, int T, double x0 = 0.95) {
  std::string s = "t,x,y,z,roll,pitch,yaw\n";
  for (int t = 0; t <= T; ++t) s += fmt::format("{},{},0,0.84,0,0,0\n", t, x0 + 0.001 * t);
  write_file(p, s);
}

void write_replay(const fs::path& p, int T) {
  std::string s = "t,hx,hy,hz\n";
  for (int t = 0; t <= T; ++t) s += fmt::format("{},{},0,0\n", t, 0.001 * t);
  write_file(p, s);
}

// "line:col" (1-based) of the first occurrence of `needle` in `text`, so that expected
// locations follow from the config text itself.
std::string pos(const std::string& text, const std::string& needle, std::size_t from = 0) {
  const auto at = text.find(needle, from);
  REQUIRE(at != std::string::npos);
  const auto line = std::count(text.begin(), text.begin() + static_cast<long>(at), '\n') + 1;
  const auto bol = text.rfind('\n', at);
  const auto col = bol == std::string::npos ? at + 1 : at - bol;
  return fmt::format("{}:{}", line, col);
}

// The message of the usage Error that loading throws; fails the test when none is thrown.
std::string error_of(const fs::path& file, const std::vector<Override>& overrides = {}) {
  try {
    load_experiment(file, overrides);
  } catch (const Error& e) {
    CHECK(e.kind() == Error::Kind::usage);
    CHECK(e.exit_status() == 2);
    return e.what();
  }
  FAIL("no error was thrown for " << file);
  return {};
}

// A directory with trajectories A, B (T = 20) and a config writer.
struct Fixture {
  TempDir dir;
  static constexpr int T = 20;
  Fixture() {
    write_trajectory(dir / "traj/A.csv", T, 0.95);
    write_trajectory(dir / "traj/B.csv", T, 0.90);
    write_trajectory(dir / "traj/short.csv", T - 1);
  }
  // The config text with a simulation of T steps and the two trajectories prepended.
  std::string base() const {
    return fmt::format("simulation:\n  steps: {}\ntrajectories:\n  A: traj/A.csv\n  B: traj/B.csv\n", T);
  }
  fs::path config(const std::string& text, const std::string& name = "exp.yaml") const {
    const auto p = dir / name;
    write_file(p, text);
    return p;
  }
  std::string file(const std::string& name = "exp.yaml") const { return (dir / name).string(); }
};

Override set(const std::string& text) { return parse_override(text); }

}  // namespace

TEST_CASE("a minimal config takes every documented default", "[config]") {
  Fixture f;
  const auto p = f.config("trajectories: {only: traj/A.csv}\nsimulation: {steps: 20}\n");
  const Experiment e = load_experiment(p);
  REQUIRE(e.grid.size() == 1);
  CHECK(e.axes.empty());
  CHECK(e.grid[0].coordinates.empty());
  const RunSettings& s = e.grid[0].settings;
  CHECK(s.robot.urdf == data_file("fetch.urdf"));
  CHECK(s.robot.root == "base_link");
  CHECK(s.robot.tip == "gripper_link");
  REQUIRE(s.robot.locked.size() == 1);
  CHECK(s.robot.locked[0].name == "torso_lift_joint");
  CHECK(s.robot.locked[0].value == 0.0);
  CHECK(s.robot.base_model == BaseModel::differential_drive);
  CHECK(s.robot.track_width == 0.37476);
  CHECK(s.initial.theta == default_initial_state().theta);
  CHECK(s.initial.base == default_initial_state().base);
  CHECK(s.simulation.tau == 0.1);
  CHECK(s.controller.horizon == 5);
  CHECK(s.controller.weights.Q == Mat6::Identity());
  CHECK(s.controller.weights.R == Mat9::Identity());
  CHECK(s.human.process == HumanProcess::random_walk);
  CHECK(s.human.mu == Vec3::Zero());
  CHECK(s.human.covariance == Mat3::Zero());
  CHECK(s.human.scale == 1.0);
  CHECK_FALSE(s.human.replay);
  CHECK(s.trajectory == "only");  // the only one
  CHECK(s.trajectory_file == (f.dir / "traj/A.csv").lexically_normal());
  CHECK(e.seed == 1);
  CHECK(e.trials == 1);
  CHECK(e.output.directory == (fs::current_path() / "out" / "exp").lexically_normal());
  CHECK_FALSE(e.output.per_step);
  CHECK_FALSE(e.output.trials);
  CHECK_FALSE(e.output.reference);
  // Every default is marked in the dump, and a given key is not.
  CHECK_THAT(e.resolved, Contains("tau: 0.1  # default"));
  CHECK_THAT(e.resolved, Contains("horizon: 5  # default"));
  CHECK_THAT(e.resolved, Contains("steps: 20\n"));
  CHECK_THAT(e.resolved, Contains("trajectory: only  # default"));
}

TEST_CASE("every key is read into the typed settings", "[config]") {
  Fixture f;
  write_replay(f.dir / "human/h.csv", Fixture::T);
  write_file(f.dir / "paper.csv", "trajectory,Q,q,bhu,nbhu\n");
  const std::string text = R"(robot:
  root: base_link
  tip: gripper_link
  locked: {torso_lift_joint: 0.2}
  base_model: unicycle
  track_width: 0.4
  initial:
    heading: 0.25
    base: [1.5, -2]
    joints: [0.1, 0.5, 0, -1.2, 0, 0.7, 0.3]
simulation:
  steps: 20
  tau: 0.05
controller:
  horizon: 7
  Q: [1, 2, 3, 4, 5, 6]
  R: 2
human:
  process: offset
  mu: [0.0052, 0.0047, 0.0021]
  stddev: [0.014, 0.025, 0.010]
  scale: 2
  replay: human/h.csv
trajectories: {A: traj/A.csv, B: traj/B.csv}
trajectory: B
seed: 18446744073709551615
trials: 1000
output:
  directory: results/here
  per_step: true
  trials: TRUE
  reference: paper.csv
)";
  const Experiment e = load_experiment(f.config(text));
  const RunSettings& s = e.grid.at(0).settings;
  CHECK(s.robot.locked.at(0).value == 0.2);
  CHECK(s.robot.base_model == BaseModel::unicycle);
  CHECK(s.robot.track_width == 0.4);
  CHECK(s.initial.theta(0) == 0.25);
  CHECK(s.initial.base == Vec2(1.5, -2.0));
  Vec7 q;
  q << 0.1, 0.5, 0, -1.2, 0, 0.7, 0.3;
  CHECK(s.initial.theta.tail<7>() == q);
  CHECK(s.simulation.steps == Fixture::T);
  CHECK(s.simulation.tau == 0.05);
  CHECK(s.controller.horizon == 7);
  Vec6 qd;
  qd << 1, 2, 3, 4, 5, 6;
  CHECK(s.controller.weights.Q == Mat6(qd.asDiagonal()));
  CHECK(s.controller.weights.R == 2.0 * Mat9::Identity());
  CHECK(s.human.process == HumanProcess::offset);
  CHECK(s.human.mu == Vec3(0.0052, 0.0047, 0.0021));
  const Vec3 sd(0.014, 0.025, 0.010);
  CHECK(s.human.covariance == Mat3(sd.array().square().matrix().asDiagonal()));
  CHECK(s.human.scale == 2.0);
  CHECK(s.human.sigma() == 2.0 * s.human.covariance);
  REQUIRE(s.human.replay);
  CHECK(*s.human.replay == (f.dir / "human/h.csv").lexically_normal());
  CHECK(s.trajectory == "B");
  CHECK(s.trajectory_file == (f.dir / "traj/B.csv").lexically_normal());
  CHECK(e.seed == 18446744073709551615ull);
  CHECK(e.trials == 1000);
  CHECK(e.output.directory == (f.dir / "results/here").lexically_normal());
  CHECK(e.output.per_step);
  CHECK(e.output.trials);
  REQUIRE(e.output.reference);
  CHECK(*e.output.reference == (f.dir / "paper.csv").lexically_normal());
}

TEST_CASE("Q, R and Sigma accept a scalar, a diagonal or a full matrix", "[config]") {
  Fixture f;
  SECTION("full Q and covariance") {
    std::string rows, crow;
    Mat6 want = Mat6::Identity();
    want(0, 1) = want(1, 0) = 0.5;
    for (int i = 0; i < 6; ++i) {
      rows += i ? ", [" : "[";
      for (int j = 0; j < 6; ++j) rows += fmt::format("{}{}", j ? ", " : "", want(i, j));
      rows += "]";
    }
    const auto p = f.config(f.base() + "trajectory: A\ncontroller: {Q: [" + rows + "]}\n" +
                            "human: {covariance: [[0.04, 0.01, 0], [0.01, 0.09, 0], [0, 0, 0.01]]}\n");
    const auto s = load_experiment(p).grid.at(0).settings;
    CHECK(s.controller.weights.Q == want);
    Mat3 c;
    c << 0.04, 0.01, 0, 0.01, 0.09, 0, 0, 0, 0.01;
    CHECK(s.human.covariance == c);
  }
  SECTION("scalar Q, diagonal R") {
    const auto p = f.config(f.base() + "trajectory: A\ncontroller: {Q: 10000, R: [1, 1, 2, 2, 2, 2, 2, 2, 3]}\n");
    const auto s = load_experiment(p).grid.at(0).settings;
    CHECK(s.controller.weights.Q == 10000.0 * Mat6::Identity());
    CHECK(s.controller.weights.R(2, 2) == 2.0);
    CHECK(s.controller.weights.R(8, 8) == 3.0);
    CHECK(s.controller.weights.R(0, 1) == 0.0);
  }
}

TEST_CASE("initial joints by name keep the default for joints not named", "[config]") {
  Fixture f;
  const auto p = f.config(f.base() + "trajectory: A\nrobot:\n  initial:\n    joints: {elbow_flex_joint: -1.0, "
                                     "shoulder_pan_joint: 0.3}\n");
  const auto s = load_experiment(p).grid.at(0).settings;
  Vec8 want = default_initial_state().theta;
  want(1) = 0.3;   // shoulder_pan is q1
  want(4) = -1.0;  // elbow_flex is q4
  CHECK(s.initial.theta == want);
}

TEST_CASE("relative paths are relative to the config file's directory", "[config]") {
  Fixture f;
  // The config lives two directories down; its paths climb back up.
  const std::string text = fmt::format(
      "simulation: {{steps: {}}}\nrobot: {{urdf: {}}}\ntrajectories: {{A: ../../traj/A.csv}}\n"
      "output: {{directory: ../out}}\n",
      Fixture::T, fs::relative(fs::path(UAMPC_SOURCE_DIR "/data/fetch.urdf"), f.dir / "conf/deep").string());
  const auto p = f.config(text, "conf/deep/exp.yaml");
  const auto e = load_experiment(p);
  CHECK(e.grid.at(0).settings.trajectory_file == (f.dir / "traj/A.csv").lexically_normal());
  CHECK(fs::equivalent(e.grid.at(0).settings.robot.urdf, fs::path(UAMPC_SOURCE_DIR "/data/fetch.urdf")));
  CHECK(e.output.directory == (f.dir / "conf/out").lexically_normal());
  // The same file loaded from another working directory resolves to the same paths.
  const auto here = fs::current_path();
  fs::current_path(f.dir / "traj");
  const auto again = load_experiment(fs::relative(p));
  fs::current_path(here);
  CHECK(again.grid.at(0).settings.trajectory_file == e.grid.at(0).settings.trajectory_file);
  CHECK(again.output.directory == e.output.directory);
}

TEST_CASE("the sweep is the product of its axes, first axis outermost", "[config][sweep]") {
  Fixture f;
  write_trajectory(f.dir / "traj/C.csv", Fixture::T, 0.85);
  const std::string text = f.base() + "  C: traj/C.csv\n" +
                           "sweep:\n  trajectory: [A, B, C]\n  controller.Q: [10000, 5000]\n"
                           "  human.scale: [1, 2, 4]\n";
  const auto e = load_experiment(f.config(text));
  REQUIRE(e.axes.size() == 3);
  CHECK(e.axes[0].key == "trajectory");
  CHECK(e.axes[1].key == "controller.Q");
  CHECK(e.axes[2].key == "human.scale");
  CHECK(e.axes[0].values == std::vector<std::string>{"A", "B", "C"});
  REQUIRE(e.grid.size() == 18);
  const std::vector<std::string> traj = {"A", "B", "C"};
  const std::vector<double> Q = {10000, 5000}, q = {1, 2, 4};
  for (std::size_t i = 0; i < 18; ++i) {
    const auto& gp = e.grid[i];
    const std::size_t a = i / 6, b = (i / 3) % 2, c = i % 3;
    INFO("grid point " << i);
    CHECK(gp.index == static_cast<int>(i));
    REQUIRE(gp.coordinates.size() == 3);
    CHECK(gp.coordinates[0].key == "trajectory");
    CHECK(gp.coordinates[0].value == traj[a]);
    CHECK(gp.coordinates[1].value == fmt::format("{}", Q[b]));
    CHECK(gp.coordinates[2].value == fmt::format("{}", q[c]));
    CHECK(gp.settings.trajectory == traj[a]);
    CHECK(gp.settings.trajectory_file == (f.dir / ("traj/" + traj[a] + ".csv")).lexically_normal());
    CHECK(gp.settings.controller.weights.Q == Q[b] * Mat6::Identity());
    CHECK(gp.settings.human.scale == q[c]);
  }
  const auto text_out = describe_experiment(e);
  CHECK_THAT(text_out, Contains("# grid: 18 points = trajectory (3) x controller.Q (2) x human.scale (3)"));
  CHECK_THAT(text_out, Contains("#    17  C           5000          4\n"));
  CHECK_THAT(e.resolved, Contains("Q: 10000  # swept"));
}

TEST_CASE("a sweep may set keys the file does not give, and list values", "[config][sweep]") {
  Fixture f;
  const std::string text = f.base() + "trajectory: A\nsweep:\n  robot.initial.heading: [0, 0.5]\n"
                                      "  human.mu: [[0, 0, 0], [0.01, 0, 0]]\n";
  const auto e = load_experiment(f.config(text));
  REQUIRE(e.grid.size() == 4);
  CHECK(e.grid[1].settings.initial.theta(0) == 0.0);
  CHECK(e.grid[1].settings.human.mu == Vec3(0.01, 0, 0));
  CHECK(e.grid[2].settings.initial.theta(0) == 0.5);
  CHECK(e.grid[2].settings.human.mu == Vec3::Zero());
  CHECK(e.grid[1].coordinates[1].value == "[0.01, 0, 0]");
}

TEST_CASE("overrides from the command line apply before validation", "[config][set]") {
  Fixture f;
  const auto p = f.config(f.base() + "trajectory: A\ncontroller: {horizon: 5}\n");
  SECTION("a scalar, a list, a key the file does not give") {
    const auto e = load_experiment(p, {set("controller.horizon=9"), set("human.mu=[0.1, 0.2, 0.3]"),
                                       set("robot.locked.torso_lift_joint=0.1"), set("seed=77")});
    const auto& s = e.grid.at(0).settings;
    CHECK(s.controller.horizon == 9);
    CHECK(s.human.mu == Vec3(0.1, 0.2, 0.3));
    CHECK(s.robot.locked.at(0).value == 0.1);
    CHECK(e.seed == 77);
    CHECK_THAT(e.resolved, Contains("horizon: 9  # --set"));
  }
  SECTION("the last --set of a key wins") {
    const auto e = load_experiment(p, {set("controller.horizon=9"), set("controller.horizon=3")});
    CHECK(e.grid.at(0).settings.controller.horizon == 3);
  }
  SECTION("paths given on the command line are relative to the current directory") {
    const auto here = fs::current_path();
    fs::current_path(f.dir / "traj");
    const auto e = load_experiment(p, {set("trajectories.A=B.csv")});
    fs::current_path(here);
    CHECK(e.grid.at(0).settings.trajectory_file == (f.dir / "traj/B.csv").lexically_normal());
  }
  SECTION("an unknown key names the key and the nearest valid one") {
    const auto msg = error_of(p, {set("controller.horizn=3")});
    CHECK(msg == "--set controller.horizn=3: unknown key 'controller.horizn'; did you mean 'controller.horizon'?");
    CHECK_THAT(error_of(p, {set("contoller.Q=3")}), Contains("did you mean 'controller.Q'?"));
    CHECK_THAT(error_of(p, {set("human.sigma=1")}), Contains("unknown key 'human.sigma'"));
  }
  SECTION("a bad value is located at the --set argument") {
    CHECK(error_of(p, {set("controller.horizon=0")}) ==
          "--set controller.horizon=0: controller.horizon must be an integer between 1 and 64 (steps of the "
          "MPC horizon H), got 0");
    CHECK_THAT(error_of(p, {set("controller={horzon: 3}")}),
               StartsWith("--set controller={horzon: 3}: unknown key 'controller.horzon'; did you mean "
                          "'controller.horizon'?"));
    CHECK_THAT(error_of(p, {set("controller.Q=[1, 2")}),
               StartsWith("--set controller.Q=[1, 2: the value is not valid YAML"));
  }
}

TEST_CASE("an override of a swept key leaves an axis of one value", "[config][set][sweep]") {
  Fixture f;
  const auto p = f.config(f.base() + "sweep:\n  trajectory: [A, B]\n  human.scale: [1, 2, 4]\n");
  const auto e = load_experiment(p, {set("human.scale=8")});
  REQUIRE(e.axes.size() == 2);
  CHECK(e.axes[1].key == "human.scale");
  CHECK(e.axes[1].values == std::vector<std::string>{"8"});
  REQUIRE(e.grid.size() == 2);
  for (const auto& gp : e.grid) {
    CHECK(gp.settings.human.scale == 8.0);
    CHECK(gp.coordinates.at(1).value == "8");
  }
  CHECK(e.grid[1].settings.trajectory == "B");
  // An axis may be replaced by a list as well.
  const auto e2 = load_experiment(p, {set("sweep.human.scale=[3, 5]")});
  REQUIRE(e2.grid.size() == 4);
  CHECK(e2.grid[3].settings.human.scale == 5.0);
  // A bad value for a swept key is located at the --set argument.
  CHECK_THAT(error_of(p, {set("human.scale=-1")}),
             StartsWith("--set human.scale=-1: human.scale must be a number >= 0"));
  CHECK_THAT(error_of(p, {set("sweep.human.scale=[1, -2]")}),
             StartsWith("--set sweep.human.scale=[1, -2]: human.scale must be a number >= 0"));
  CHECK_THAT(error_of(p, {set("sweep.human.scal=[1]")}), Contains("did you mean 'human.scale'?"));
}

TEST_CASE("parse_override splits at the first '='", "[config][set]") {
  const auto o = parse_override("controller.Q=[1, 2, 3, 4, 5, 6]");
  CHECK(o.key == "controller.Q");
  CHECK(o.value == "[1, 2, 3, 4, 5, 6]");
  CHECK(parse_override("output.directory=a=b").value == "a=b");
  CHECK_THROWS_WITH(parse_override("controller.horizon"), StartsWith("--set controller.horizon: expected key.path=value"));
  CHECK_THROWS_WITH(parse_override("=5"), Contains("the key before '=' is empty"));
}

TEST_CASE("unknown keys name file, line, column and the nearest key", "[config][errors]") {
  Fixture f;
  struct Case {
    std::string yaml, needle, message;
  };
  const std::vector<Case> cases = {
      {"controller:\n  horizn: 3\n", "horizn", "unknown key 'controller.horizn'; did you mean 'controller.horizon'?"},
      {"simulaton:\n  steps: 20\n", "simulaton", "unknown key 'simulaton'; did you mean 'simulation'?"},
      {"human:\n  Sigma: 1\n", "Sigma", "unknown key 'human.Sigma'; did you mean 'human.covariance'?"},
      {"horizon: 5\n", "horizon", "unknown key 'horizon'; did you mean 'controller.horizon'?"},
      {"controller:\n  q: 5\n", "q: 5", "unknown key 'controller.q'; did you mean 'controller.Q'?"},
      {"robot:\n  initial:\n    headng: 0\n", "headng", "unknown key 'robot.initial.headng'; did you mean "
                                                       "'robot.initial.heading'?"},
      {"output:\n  zzzzzzzz: 1\n", "zzzzzzzz",
       "unknown key 'output.zzzzzzzz' (valid keys of output: directory, per_step, trials, reference)"},
  };
  for (const auto& c : cases) {
    const std::string text = f.base() + "trajectory: A\n" + c.yaml;
    const auto p = f.config(text);
    INFO(c.yaml);
    const std::string at = f.file() + ":" + pos(text, c.needle, f.base().size());
    CHECK(error_of(p) == at + ": " + c.message);
  }
  const std::string dup = f.base() + "trajectory: A\ncontroller:\n  horizon: 3\n  horizon: 4\n";
  CHECK(error_of(f.config(dup)) == f.file() + ":" + pos(dup, "horizon: 4") +
                                       ": duplicate key 'controller.horizon' (first given at line " +
                                       pos(dup, "horizon: 3").substr(0, pos(dup, "horizon: 3").find(':')) + ")");
}

TEST_CASE("wrong types and out-of-range values name the place, the key and the value", "[config][errors]") {
  Fixture f;
  struct Case {
    std::string yaml, needle, message;
  };
  const std::vector<Case> cases = {
      {"controller: {horizon: 0}", "0}", "controller.horizon must be an integer between 1 and 64 (steps of the MPC horizon H), got 0"},
      {"controller: {horizon: 65}", "65", "controller.horizon must be an integer between 1 and 64 (steps of the MPC horizon H), got 65"},
      {"controller: {horizon: 2.5}", "2.5", "controller.horizon must be an integer between 1 and 64 (steps of the MPC horizon H), got 2.5"},
      {"simulation2: {}", "simulation2", "unknown key 'simulation2'; did you mean 'simulation'?"},
      {"trials: 0", "0", "trials must be an integer >= 1 (Monte Carlo trials per grid point), got 0"},
      {"seed: -1", "-1", "seed must be an unsigned 64-bit integer (0 to 18446744073709551615), got -1"},
      {"human: {mu: [0, .nan, 0]}", ".nan", "human.mu[1] must be a number, got .nan (NaN and infinity are not accepted)"},
      {"human: {scale: .inf}", ".inf", "human.scale must be a number >= 0 (q, multiplies the covariance), got .inf (NaN and infinity are not accepted)"},
      {"controller: {Q: [1, 1, 1, 1, 1, -.inf]}", "-.inf", "controller.Q[5] must be a number, got -.inf (NaN and infinity are not accepted)"},
      {"controller: {Q: [1, 2]}", "[1, 2]", "controller.Q must be a number (times the 6x6 identity), a list of 6 numbers (the diagonal) or a 6x6 list of lists, got [1, 2]"},
      {"controller: {R: abc}", "abc", "controller.R must be a number (times the 9x9 identity), a list of 9 numbers (the diagonal) or a 9x9 list of lists, got abc"},
      {"human: {stddev: [0.1, -0.1, 0]}", "-0.1", "human.stddev[1] must be a number >= 0, got -0.1"},
      {"human: {covariance: [1, 1, 1]}", "[1, 1, 1]", "human.covariance must be a 3x3 list of lists, got [1, 1, 1]"},
      {"human: {process: brownian}", "brownian", "human.process must be one of random_walk | offset, got brownian"},
      {"robot: {base_model: unicycl}", "unicycl", "robot.base_model must be one of differential_drive | unicycle | heading_only | fixed | holonomic, got unicycl; did you mean 'unicycle'?"},
      {"robot: {track_width: 0}", "0}", "robot.track_width must be a number > 0 (metres between the wheels), got 0"},
      {"robot: {initial: {base: [1]}}", "[1]", "robot.initial.base must be a list of 2 numbers (x_b, y_b in metres), got [1]"},
      {"output: {per_step: yes}", "yes", "output.per_step must be true or false, got yes"},
      {"controller: [1]", "[1]", "controller must be a map of keys, got [1]"},
      {"human: {stddev: [1, 1, 1], covariance: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}", "[[", "give either human.stddev or human.covariance, not both"},
  };
  for (const auto& c : cases) {
    const std::string text = f.base() + "trajectory: A\n" + c.yaml + "\n";
    INFO(c.yaml);
    const std::string at = f.file() + ":" + pos(text, c.needle, text.find(c.yaml));
    CHECK_THAT(error_of(f.config(text)), StartsWith(at + ": " + c.message));
  }
  SECTION("steps and tau") {
    const std::string t0 = "simulation:\n  steps: 0\ntrajectories: {A: traj/A.csv}\n";
    CHECK(error_of(f.config(t0)) == f.file() + ":" + pos(t0, "0\n") +
                                        ": simulation.steps must be an integer >= 1 (control steps T), got 0");
    for (const std::string tau : {"0", "-0.1", ".nan"}) {
      const std::string t2 = fmt::format("simulation:\n  steps: 20\n  tau: {}\ntrajectories: {{A: traj/A.csv}}\n", tau);
      INFO(tau);
      CHECK_THAT(error_of(f.config(t2)),
                 StartsWith(f.file() + ":" + pos(t2, tau + "\n", t2.find("tau:")) +
                            ": simulation.tau must be a number > 0 (seconds per step), got " + tau));
    }
  }
}

TEST_CASE("weights and covariance are checked for definiteness", "[config][errors]") {
  Fixture f;
  const auto check = [&](const std::string& yaml, const std::string& needle, const std::string& start) {
    const std::string text = f.base() + "trajectory: A\n" + yaml + "\n";
    INFO(yaml);
    const std::string msg = error_of(f.config(text));
    CHECK_THAT(msg, StartsWith(f.file() + ":" + pos(text, needle, f.base().size()) + ": " + start));
    return msg;
  };
  check("controller: {Q: -1}", "-1", "controller.Q must be symmetric positive semidefinite");
  check("controller: {R: [1, 1, 1, 1, 1, 1, 1, 1, 0]}", "[1, 1", "controller.R must be symmetric positive definite");
  const auto msg = check("human: {covariance: [[1, 2, 0], [2, 1, 0], [0, 0, 1]]}", "[[",
                         "human.covariance: human.Sigma must be symmetric positive semidefinite");
  CHECK_THAT(msg, Contains("-1"));  // the offending eigenvalue
  check("human: {covariance: [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]}", "[[", "human.covariance: human.Sigma must be symmetric");
  // A PSD Q with a zero weight is accepted: Q need only be semidefinite.
  const auto p = f.config(f.base() + "trajectory: A\ncontroller: {Q: [1, 1, 1, 0, 0, 0]}\n");
  CHECK(load_experiment(p).grid.at(0).settings.controller.weights.Q(3, 3) == 0.0);
}

TEST_CASE("files, trajectories, joints and replays are checked", "[config][errors]") {
  Fixture f;
  const std::string base = f.base();
  const auto at = [&](const std::string& text, const std::string& needle) {
    return f.file() + ":" + pos(text, needle, 0) + ": ";
  };
  SECTION("a trajectory whose length is not steps + 1") {
    const std::string text = base + "  S: traj/short.csv\ntrajectory: S\n";
    CHECK(error_of(f.config(text)) ==
          at(text, "traj/short.csv") +
              fmt::format("trajectory 'S' ({}) holds r(0..19), 20 rows, but simulation.steps is 20: it must hold "
                          "r(0..T), 21 rows",
                          (f.dir / "traj/short.csv").string()));
    // One row too many is refused as well: the rows past T would be silently unused.
    write_trajectory(f.dir / "traj/long.csv", Fixture::T + 1);
    const std::string longer = base + "  L: traj/long.csv\ntrajectory: L\n";
    CHECK(error_of(f.config(longer)) ==
          at(longer, "traj/long.csv") +
              fmt::format("trajectory 'L' ({}) holds r(0..21), 22 rows, but simulation.steps is 20: it must hold "
                          "r(0..T), 21 rows",
                          (f.dir / "traj/long.csv").string()));
  }
  SECTION("a missing trajectory file") {
    const std::string text = base + "  C: traj/none.csv\ntrajectory: A\n";
    CHECK_THAT(error_of(f.config(text)),
               StartsWith(at(text, "traj/none.csv") + "trajectories.C: file not found: " + (f.dir / "traj/none.csv").string()));
  }
  SECTION("an unknown trajectory name") {
    const std::string text = base + "trajectory: Bb\n";
    CHECK(error_of(f.config(text)) ==
          at(text, "Bb") + "unknown trajectory 'Bb'; did you mean 'B'? (defined in trajectories: A, B)");
  }
  SECTION("several trajectories and none chosen") {
    CHECK_THAT(error_of(f.config(base)), Contains("trajectory is required when several trajectories are defined (A, B)"));
  }
  SECTION("no trajectories at all") {
    CHECK(error_of(f.config("seed: 3\n")) ==
          f.file() + ": trajectories must name at least one trajectory CSV file (e.g. trajectories: {A: A.csv}) or "
                     "placed shape (e.g. trajectories: {A: {shape: A, scale: 0.1}})");
  }
  SECTION("a missing URDF") {
    const std::string text = base + "trajectory: A\nrobot: {urdf: nowhere/robot.urdf}\n";
    CHECK_THAT(error_of(f.config(text)),
               StartsWith(at(text, "nowhere") + "robot.urdf: file not found: " + (f.dir / "nowhere/robot.urdf").string()));
  }
  SECTION("a joint name not on the chain") {
    const std::string text = base + "trajectory: A\nrobot:\n  initial:\n    joints: {elbow_flx_joint: 0.1}\n";
    CHECK_THAT(error_of(f.config(text)),
               StartsWith(at(text, "elbow_flx_joint") +
                          "'elbow_flx_joint' is not a joint of the chain base_link -> gripper_link; did you mean "
                          "'elbow_flex_joint'?"));
  }
  SECTION("an initial joint outside its limits") {
    const std::string text = base + "trajectory: A\nrobot: {initial: {joints: [0, 2.0, 0, -1.5, 0, 0.9, 0]}}\n";
    CHECK_THAT(error_of(f.config(text)),
               StartsWith(at(text, "2.0") + "robot.initial.joints: shoulder_lift_joint = 2 is outside the joint's limits"));
  }
  SECTION("a locked joint that is not in the URDF") {
    const std::string text = base + "trajectory: A\nrobot:\n  locked: {foo_joint: 0}\n";
    const auto msg = error_of(f.config(text));
    CHECK_THAT(msg, StartsWith(at(text, "{foo_joint") + "robot: "));
    CHECK_THAT(msg, Contains("foo_joint"));
  }
  SECTION("the robot loader's complaint points at the key it is about") {
    const std::string urdf = data_file("fetch.urdf").lexically_normal().string();
    const std::string root = base + "trajectory: A\nrobot: {root: bse_link}\n";
    CHECK(error_of(f.config(root)) == at(root, "bse_link") + "robot: " + urdf +
                                          ": robot.root 'bse_link' is not a link of the URDF (did you mean 'base_link'?)");
    const std::string tip = base + "trajectory: A\nrobot: {tip: hand}\n";
    CHECK(error_of(f.config(tip)) == at(tip, "hand") + "robot: " + urdf +
                                         ": robot.tip 'hand' is not a link of the URDF; robot.tip must be a link below "
                                         "robot.root 'base_link' (links that end a chain below it: gripper_link)");
    const std::string chain = base + "trajectory: A\nrobot: {tip: torso_lift_link}\n";
    CHECK_THAT(error_of(f.config(chain)),
               Contains("robot: " + urdf + ": the chain base_link -> torso_lift_link has no actuated joint"));
    CHECK_THAT(error_of(f.config(chain)), EndsWith("choose another robot.root or robot.tip, or unlock a joint"));
    const std::string twice = base + "trajectory: A\nrobot: {locked: {torso_lift_joint: 0.5}}\n";
    CHECK_THAT(error_of(f.config(twice)),
               StartsWith(at(twice, "{torso") + "robot: " + urdf + ": locked joint 'torso_lift_joint' value 0.5 is outside"));
  }
  SECTION("a replay of the wrong length, and a missing one") {
    write_replay(f.dir / "h.csv", Fixture::T + 5);
    const std::string text = base + "trajectory: A\nhuman: {replay: h.csv}\n";
    CHECK(error_of(f.config(text)) ==
          at(text, "h.csv") + fmt::format("human.replay {} holds h(0..25), 26 rows, but simulation.steps is 20: it "
                                          "must hold h(0..T), 21 rows",
                                          (f.dir / "h.csv").string()));
    const std::string missing = base + "trajectory: A\nhuman: {replay: nope.csv}\n";
    CHECK_THAT(error_of(f.config(missing)), StartsWith(at(missing, "nope.csv") + "human.replay: file not found"));
  }
  SECTION("a missing reference table") {
    const std::string text = base + "trajectory: A\noutput: {reference: paper/none.csv}\n";
    CHECK_THAT(error_of(f.config(text)), StartsWith(at(text, "paper/none.csv") + "output.reference: file not found"));
  }
  SECTION("a missing or malformed config file") {
    CHECK(error_of(f.dir / "absent.yaml") == (f.dir / "absent.yaml").string() +
                                                 ": cannot read the experiment file: No such file or directory");
    CHECK_THAT(error_of(f.dir / "traj"), EndsWith(": cannot read the experiment file: it is a directory"));
    const std::string bad = "controller: {horizon: [1, 2}\n";
    CHECK_THAT(error_of(f.config(bad)), StartsWith(f.file() + ":1:"));
    CHECK_THAT(error_of(f.config(bad)), Contains("not valid YAML"));
    CHECK_THAT(error_of(f.config("- 1\n- 2\n")), StartsWith(f.file() + ":1:1: an experiment file must be a map"));
  }
}

TEST_CASE("sweep axes are checked", "[config][errors][sweep]") {
  Fixture f;
  const auto check = [&](const std::string& yaml, const std::string& needle, const std::string& message) {
    const std::string text = f.base() + "trajectory: A\nsweep:\n" + yaml;
    INFO(yaml);
    CHECK(error_of(f.config(text)) == f.file() + ":" + pos(text, needle, f.base().size()) + ": " + message);
  };
  check("  controller.horizn: [1, 2]\n", "controller.horizn",
        "unknown sweep axis 'controller.horizn'; did you mean 'controller.horizon'?");
  check("  human.scale: []\n", "[]", "sweep axis human.scale must be a non-empty list of values, got []");
  check("  human.scale: 2\n", "2\n", "sweep axis human.scale must be a non-empty list of values, got 2");
  check("  seed: [1, 2]\n", "seed", "seed is not a setting of one run and cannot be swept");
  check("  trajectory: [A, D]\n", "D]", "unknown trajectory 'D' (defined in trajectories: A, B)");
  check("  controller.horizon: [5, 0]\n", "0]",
        "controller.horizon must be an integer between 1 and 64 (steps of the MPC horizon H), got 0");
  check("  robot.initial.joints: [[0, 0, 0, 0, 0, 0, 0]]\n  robot.initial.joints.elbow_flex_joint: [0]\n",
        "robot.initial.joints.elbow", "sweep axes robot.initial.joints and robot.initial.joints.elbow_flex_joint "
                                      "overlap; sweep one of them");
  // The same pair the other way round: the key inside the other comes first.
  check("  robot.initial.joints.elbow_flex_joint: [0]\n  robot.initial.joints: [[0, 0, 0, 0, 0, 0, 0]]\n",
        "robot.initial.joints: [[", "sweep axes robot.initial.joints.elbow_flex_joint and robot.initial.joints "
                                    "overlap; sweep one of them");
}

// A hand-written 7R arm on a base link, with a hand and a finger below its last link (fixed
// joints), and joint 4 limited to [-3, -0.1] (zero is outside) and joint 6 to [0.2, 3.7].
std::string arm7_urdf() {
  const char* axes[] = {"0 0 1", "0 1 0", "0 0 1", "0 -1 0", "0 0 1", "0 -1 0", "0 0 1"};
  const double lower[] = {-2.9, -1.8, -2.9, -3.0, -2.9, 0.2, -2.9};
  const double upper[] = {2.9, 1.8, 2.9, -0.1, 2.9, 3.7, 2.9};
  std::string s = "<robot name=\"arm7\">\n  <link name=\"base\"/>\n";
  for (int i = 1; i <= 7; ++i) s += fmt::format("  <link name=\"l{}\"/>\n", i);
  s += "  <link name=\"hand\"/>\n  <link name=\"finger\"/>\n";
  for (int i = 0; i < 7; ++i)
    s += fmt::format("  <joint name=\"j{}\" type=\"revolute\"><parent link=\"{}\"/><child link=\"l{}\"/>"
                     "<origin xyz=\"0 0 0.15\"/><axis xyz=\"{}\"/><limit lower=\"{}\" upper=\"{}\" velocity=\"2\" "
                     "effort=\"10\"/></joint>\n",
                     i + 1, i == 0 ? std::string("base") : fmt::format("l{}", i), i + 1, axes[i], lower[i], upper[i]);
  s += "  <joint name=\"hand_joint\" type=\"fixed\"><parent link=\"l7\"/><child link=\"hand\"/>"
       "<origin xyz=\"0 0 0.1\"/></joint>\n"
       "  <joint name=\"finger_joint\" type=\"fixed\"><parent link=\"hand\"/><child link=\"finger\"/>"
       "<origin xyz=\"0 0 0.05\"/></joint>\n</robot>\n";
  return s;
}

TEST_CASE("the Fetch is the default preset, marked in the dump", "[config][robot]") {
  Fixture f;
  const Experiment e = load_experiment(f.config(f.base() + "trajectory: A\n"));
  const RunSettings& s = e.grid.at(0).settings;
  CHECK(s.robot_origins.preset == "fetch");
  CHECK(s.initial.theta == default_initial_state().theta);
  CHECK(s.robot.mujoco.model == data_file("fetch_mujoco.xml").lexically_normal());
  for (const char* line : {"  preset: fetch  # default\n", "  urdf: ", "  root: base_link  # preset fetch\n",
                           "  tip: gripper_link  # preset fetch\n", "  locked: {torso_lift_joint: 0}  # preset fetch\n",
                           "  base_model: differential_drive  # preset fetch\n", "  track_width: 0.37476  # preset fetch\n",
                           "  max_wheel_speed: 1  # preset fetch\n", "  limits: enforce  # default\n",
                           "    heading: 0  # default\n", "    joints: [0, 0.3, 0, 0.7, 0, -1, 0]  # preset fetch\n"})
    CHECK_THAT(e.resolved, Contains(line));
  CHECK_THAT(e.resolved, Contains(fmt::format("  urdf: {}  # preset fetch\n", data_file("fetch.urdf").lexically_normal().string())));
  // A given value has no mark; a partial map of joints still takes the rest from the preset.
  const Experiment g = load_experiment(f.config(f.base() + "trajectory: A\nrobot: {track_width: 0.4, initial: {joints: "
                                                           "{elbow_flex_joint: 0.5}}}\n"));
  CHECK_THAT(g.resolved, Contains("  track_width: 0.4\n"));
  CHECK(g.grid.at(0).settings.initial.theta(4) == 0.5);
  CHECK(g.grid.at(0).settings.initial.theta(2) == 0.3);
  // The preset named, and the Fetch's URDF by its bytes in another place: the same robot.
  const Experiment named = load_experiment(f.config(f.base() + "trajectory: A\nrobot: {preset: fetch}\n"));
  CHECK_THAT(named.resolved, Contains("  preset: fetch\n"));
  write_file(f.dir / "copy/fetch.urdf", read_file(data_file("fetch.urdf")));
  const Experiment copy = load_experiment(f.config(f.base() + "trajectory: A\nrobot: {urdf: copy/fetch.urdf}\n"));
  CHECK_THAT(copy.resolved, Contains("  preset: fetch  # from the URDF\n"));
  CHECK_THAT(copy.resolved, Contains("  tip: gripper_link  # preset fetch\n"));
  CHECK(copy.grid.at(0).settings.robot.locked.size() == 1);
  CHECK(copy.identity.fingerprint == named.identity.fingerprint);
}

TEST_CASE("another URDF takes no Fetch value: its own, or given", "[config][robot]") {
  Fixture f;
  write_file(f.dir / "arm7.urdf", arm7_urdf());
  const std::string robot = "trajectory: A\nrobot:\n  urdf: arm7.urdf\n  tip: finger\n  track_width: 0.5\n"
                            "  max_wheel_speed: 0.8\n";
  const Experiment e = load_experiment(f.config(f.base() + robot));
  const RunSettings& s = e.grid.at(0).settings;
  CHECK(s.robot_origins.preset == "none");
  CHECK(s.robot.root == "base");
  CHECK(s.robot.locked.empty());
  CHECK(s.robot.track_width == 0.5);
  CHECK(s.robot.mujoco.model.empty());
  Vec7 q;
  q << 0, 0, 0, -0.1, 0, 0.2, 0;  // zero clipped into each joint's limits
  CHECK(s.initial.theta.tail<7>() == q);
  for (const char* line : {"  preset: none  # default\n", "  root: base  # from the URDF\n", "  tip: finger\n",
                           "  locked: {}  # default\n", "    joints: [0, 0, 0, -0.1, 0, 0.2, 0]  # from the URDF\n",
                           "    model: null  # default\n"})
    CHECK_THAT(e.resolved, Contains(line));

  const auto at = [&](const std::string& text, const std::string& needle) {
    return f.file() + ":" + pos(text, needle) + ": ";
  };
  SECTION("no tip") {
    const std::string text = f.base() + "trajectory: A\nrobot: {urdf: arm7.urdf, track_width: 0.5}\n";
    CHECK(error_of(f.config(text)) ==
          at(text, "{urdf: arm7") + "robot.tip must be given, the link that ends the arm chain below robot.root 'base' "
                                   "(links that end a chain below it: finger): no robot preset names one for " +
              (f.dir / "arm7.urdf").string());
  }
  SECTION("a tip not below the root") {
    const std::string text = f.base() + "trajectory: A\nrobot: {urdf: arm7.urdf, track_width: 0.5, max_wheel_speed: 1, "
                                        "root: hand, tip: l3}\n";
    CHECK(error_of(f.config(text)) ==
          at(text, "l3}") + "robot: " + (f.dir / "arm7.urdf").string() +
              ": robot.tip 'l3' is not below the root 'hand' in the URDF tree; robot.tip must be a link below "
              "robot.root 'hand' (links that end a chain below it: finger)");
  }
  SECTION("no track width, no wheel speed") {
    const std::string text = f.base() + "trajectory: A\nrobot: {urdf: arm7.urdf, tip: finger}\n";
    CHECK(error_of(f.config(text)) == at(text, "{urdf: arm7") +
                                          "robot.track_width must be given for the base model differential_drive, a "
                                          "number > 0, the metres between the wheels: no robot preset gives one for " +
                                          (f.dir / "arm7.urdf").string());
    CHECK_THAT(error_of(f.config(text), {set("robot.track_width=0.3")}),
               Contains("robot.max_wheel_speed must be given for the base model differential_drive"));
  }
  SECTION("no MuJoCo model for the mujoco plant") {
    CHECK_THAT(error_of(f.config(f.base() + robot + "  plant: mujoco\n")),
               Contains("robot.mujoco.model must be given for robot.plant: mujoco, an MJCF file of the robot of "
                        "robot.urdf (docs/physics.md): no robot preset gives one for "));
  }
  SECTION("a joint given outside its limits names where it was given") {
    const std::string text = f.base() + robot + "  initial: {joints: {j4: 0}}\n";
    CHECK(error_of(f.config(text)) ==
          at(text, "0}}") + "robot.initial.joints: j4 = 0 is outside the joint's limits [-3, -0.1]");
  }
}

TEST_CASE("a bad preset is refused naming robot.preset and what is accepted", "[config][robot]") {
  Fixture f;
  const std::string text = f.base() + "trajectory: A\nrobot: {preset: fetsh}\n";
  CHECK(error_of(f.config(text)) ==
        f.file() + ":" + pos(text, "fetsh") + ": robot.preset 'fetsh' is not a robot preset; did you mean 'fetch'? "
                                               "(presets found in " + (data_dir() / "presets").string() +
            ": fetch; or none, for a robot described by robot.urdf and the robot keys alone)");
  CHECK_THAT(error_of(f.config(f.base() + "trajectory: A\nrobot: {preset: none}\n")),
             Contains("robot.urdf must be given with robot.preset: none (the URDF file of the robot; or name a "
                      "preset: fetch)"));
  // The Fetch's values on a URDF of the Fetch whose shoulder lift cannot reach the preset's
  // start: the error says the position is the preset's, where the preset says it, and what
  // to give; not the 0:0 of a value nobody wrote.
  std::string urdf = read_file(data_file("fetch.urdf"));
  const auto joint = urdf.find("name=\"shoulder_lift_joint\"");
  REQUIRE(joint != std::string::npos);
  const auto limit = urdf.find("lower=\"", joint);
  const auto end = urdf.find('"', limit + 7);
  urdf.replace(limit, end + 1 - limit, "lower=\"0.5\"");
  write_file(f.dir / "narrow.urdf", urdf);
  const auto preset_file = (data_dir() / "presets/fetch.yaml").lexically_normal();
  const std::string preset_text = read_file(preset_file);
  const std::string narrow = f.base() + "trajectory: A\nrobot: {preset: fetch, urdf: narrow.urdf}\n";
  const std::string msg = error_of(f.config(narrow));
  CHECK_THAT(msg, StartsWith(f.file() + ": robot.initial.joints: shoulder_lift_joint = 0.3 is outside the joint's "
                                        "limits [0.5, "));
  CHECK_THAT(msg, Contains("not given, the position is the preset fetch's (" + preset_file.string() + ":" +
                           pos(preset_text, "shoulder_pan_joint: 0") + "); give robot.initial.joints"));
  CHECK_THAT(msg, !Contains(":0:0"));
}

TEST_CASE("a placed shape starts at the robot's tip and holds its orientation", "[config][trajectory]") {
  Fixture f;
  const std::string robot = "robot: {initial: {heading: 0.5, joints: {wrist_flex_joint: -0.5}}}\n";
  const std::string text = "simulation: {steps: 40}\ntrajectories: {reach: {shape: B, scale: 0.1}}\n" + robot;
  const Experiment e = load_experiment(f.config(text));
  const RunSettings& s = e.grid.at(0).settings;
  REQUIRE(s.trajectory_shape);
  CHECK(s.trajectory_file.empty());
  const Vec6 start = Robot::load(s.robot).pose(s.initial);
  CHECK(s.trajectory_shape->start == start);
  CHECK(s.trajectory_shape->heading == 0.5);
  CHECK(s.trajectory_shape->scale == 0.1);
  CHECK(s.trajectory_shape->hold_orientation);
  CHECK(start(4) != 0.0);  // the wrist bent: a pitch the level shape would lose
  CHECK_THAT(e.resolved, Contains("  reach: {shape: B, scale: 0.1, orientation: start}\n"));
  // level: the shipped files' orientation; the file of the shape made from the same start.
  const Experiment level = load_experiment(f.config(text), {set("trajectories.reach.orientation=level")});
  CHECK_FALSE(level.grid.at(0).settings.trajectory_shape->hold_orientation);
  CHECK(level.identity.fingerprint != e.identity.fingerprint);
  CHECK(load_experiment(f.config(text), {set("trajectories.reach.scale=0.2")}).identity.fingerprint !=
        e.identity.fingerprint);
  const auto at = [&](const std::string& t, const std::string& needle) { return f.file() + ":" + pos(t, needle) + ": "; };
  const std::string bad_shape = "simulation: {steps: 40}\ntrajectories: {reach: {shape: D}}\n";
  CHECK(error_of(f.config(bad_shape)) == at(bad_shape, "D}") + "trajectories.reach.shape must be one of A | B | C, got D");
  const std::string bad_scale = "simulation: {steps: 40}\ntrajectories: {reach: {shape: A, scale: 0}}\n";
  CHECK(error_of(f.config(bad_scale)) ==
        at(bad_scale, "0}}") + "trajectories.reach.scale must be a number > 0 (the factor on the shape's displacement), got 0");
  const std::string no_shape = "simulation: {steps: 40}\ntrajectories: {reach: {scale: 0.1}}\n";
  CHECK_THAT(error_of(f.config(no_shape)), Contains("trajectories.reach must name its shape: trajectories.reach.shape"));
  const std::string typo = "simulation: {steps: 40}\ntrajectories: {reach: {shape: A, scal: 0.1}}\n";
  CHECK(error_of(f.config(typo)) == at(typo, "scal:") + "unknown key 'scal' in trajectories.reach; did you mean 'scale'? "
                                                         "(a placed shape has shape, scale and orientation)");
}

TEST_CASE("the resolved dump loads back to the same experiment", "[config]") {
  Fixture f;
  const std::string text = f.base() + R"(robot: {initial: {joints: {elbow_flex_joint: -1.4}}}
controller: {Q: [1, 2, 3, 4, 5, 6]}
human: {mu: [0.0052, 0.0047, 0.0021], stddev: [0.014, 0.025, 0.010]}
seed: 12345
sweep:
  trajectory: [A, B]
  human.scale: [1, 2]
output: {directory: out}
)";
  const auto e = load_experiment(f.config(text), {set("controller.horizon=4")});
  // Load the dump from another directory: every path in it is absolute.
  const auto again_file = f.dir / "elsewhere/resolved.yaml";
  write_file(again_file, describe_experiment(e));
  const auto again = load_experiment(again_file);
  REQUIRE(again.grid.size() == e.grid.size());
  CHECK(again.seed == e.seed);
  CHECK(again.output.directory == e.output.directory);
  for (std::size_t i = 0; i < e.grid.size(); ++i) {
    const auto& a = e.grid[i].settings;
    const auto& b = again.grid[i].settings;
    INFO("grid point " << i);
    CHECK(a.robot.urdf == b.robot.urdf);
    CHECK(a.initial.theta == b.initial.theta);
    CHECK(a.controller.horizon == b.controller.horizon);
    CHECK(a.controller.weights.Q == b.controller.weights.Q);
    CHECK(a.human.covariance == b.human.covariance);
    CHECK(a.human.scale == b.human.scale);
    CHECK(a.trajectory_file == b.trajectory_file);
    CHECK(e.grid[i].coordinates.at(0).value == again.grid[i].coordinates.at(0).value);
  }
  CHECK(e.grid.at(0).settings.controller.horizon == 4);
  CHECK_THAT(e.resolved, Contains("  horizon: 4  # --set\n"));
  CHECK_THAT(e.resolved, Contains("  root: base_link  # preset fetch\n"));
  CHECK_THAT(e.resolved, Contains("seed: 12345\n"));
}

TEST_CASE("uampc validate prints the experiment or the error", "[config][cli]") {
  Fixture f;
  const auto p = f.config(f.base() + "sweep: {trajectory: [A, B]}\n");
  const auto out = f.dir / "stdout.txt";
  const auto err = f.dir / "stderr.txt";
  const auto run = [&](const std::string& args) {
    const std::string cmd = fmt::format("'{}' validate {} > '{}' 2> '{}'", UAMPC_BINARY, args, out.string(), err.string());
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  CHECK(run("'" + p.string() + "'") == 0);
  CHECK_THAT(read_file(out), Contains("# grid: 2 points = trajectory (2)"));
  CHECK(run("'" + p.string() + "' --set simulation.steps=0") == 2);
  CHECK_THAT(read_file(err), Contains("--set simulation.steps=0: simulation.steps must be an integer >= 1"));
  CHECK(read_file(out).empty());
  CHECK(run("'" + p.string() + "' --set simulation.stepz=3") == 2);
  CHECK_THAT(read_file(err), Contains("did you mean 'simulation.steps'?"));
}

TEST_CASE("the shipped example config validates", "[config]") {
  const fs::path example = fs::path(UAMPC_SOURCE_DIR) / "configs/example.yaml";
  const auto e = load_experiment(example);
  CHECK(!e.grid.empty());
  CHECK(e.grid.size() == [&] {
    std::size_t n = 1;
    for (const auto& a : e.axes) n *= a.values.size();
    return n;
  }());
}

// ---------------------------------------------------------------------------------------
// The shared helpers the readers use: numbers, angles, suggestions, the data directory.

TEST_CASE("parse_real reads a whole string strictly", "[numbers]") {
  const double inf = std::numeric_limits<double>::infinity();
  CHECK(parse_real("1.5") == 1.5);
  CHECK(parse_real("+2") == 2.0);
  CHECK(parse_real("-2.5e-3") == -2.5e-3);
  CHECK(parse_real(".inf") == inf);
  CHECK(parse_real("+.Inf") == inf);
  CHECK(parse_real("-.INF") == -inf);
  CHECK(std::isnan(parse_real(".nan").value()));
  CHECK(std::isnan(parse_real(".NaN").value()));
  CHECK(parse_real("inf") == inf);
  // Not numbers: empty, a sign alone, two signs, spaces, trailing text, YAML nan with a sign.
  for (const char* bad : {"", "+", "-", "+-1", "-+1", "++1", " 1", "1 ", "1x", "1,5", "-.nan", "0x10", "."}) {
    CAPTURE(bad);
    CHECK_FALSE(parse_real(bad).has_value());
  }
  // Out of range: overflow is infinity (callers reject it as not finite), underflow 0 or a subnormal.
  CHECK(parse_real("1e999") == inf);
  CHECK(parse_real("-1e999") == -inf);
  CHECK(parse_real("1e-999") == 0.0);
  CHECK(std::signbit(parse_real("-1e-999").value()));
  CHECK(parse_real("4.9e-324") == std::numeric_limits<double>::denorm_min());
}

TEST_CASE("parse_real reads hexadecimal floats only when asked", "[numbers]") {
  constexpr auto hex = RealSyntax::decimal_or_hex;
  for (const double x : {1.5, -3.0, 0.1, -0.0, std::numeric_limits<double>::denorm_min(),
                         std::numeric_limits<double>::max(), -std::numeric_limits<double>::infinity()}) {
    const std::string text = fmt::format("{:a}", x);
    CAPTURE(text);
    const auto v = parse_real(text, hex);
    REQUIRE(v.has_value());
    CHECK(std::memcmp(&*v, &x, sizeof x) == 0);  // bit for bit, the sign of zero included
  }
  CHECK(std::isnan(parse_real("nan", hex).value()));
  CHECK(parse_real("2.5", hex) == 2.5);
  CHECK_FALSE(parse_real("0x1.8p+0").has_value());
  for (const char* bad : {"0x", "0x-1p0", "0x+1p0", "-0x", "0xg", "0x1p", "x1p0", "+-0x1p0"}) {
    CAPTURE(bad);
    CHECK_FALSE(parse_real(bad, hex).has_value());
  }
}

TEST_CASE("parse_integer reads a whole decimal integer within range", "[numbers]") {
  CHECK(parse_integer<int>("42") == 42);
  CHECK(parse_integer<int>("+7") == 7);
  CHECK(parse_integer<int>("-7") == -7);
  CHECK(parse_integer<long long>("9223372036854775807") == std::numeric_limits<long long>::max());
  CHECK(parse_integer<std::uint64_t>("18446744073709551615") == std::numeric_limits<std::uint64_t>::max());
  CHECK_FALSE(parse_integer<std::uint64_t>("18446744073709551616").has_value());
  CHECK_FALSE(parse_integer<std::uint64_t>("-1").has_value());
  CHECK_FALSE(parse_integer<int>("2147483648").has_value());
  for (const char* bad : {"", "+", "-", "+-1", "1.0", "1e3", " 1", "1 ", "0x10", "1/2"}) {
    CAPTURE(bad);
    CHECK_FALSE(parse_integer<int>(bad).has_value());
  }
}

TEST_CASE("a bound named in a message is rounded toward zero, never past the bound", "[numbers]") {
  CHECK(bound_text(0.14928659) == "0.149286");  // to nearest: 0.149287, above the bound
  CHECK(bound_text(0.1492861) == "0.149286");
  CHECK(bound_text(1.999999999) == "1.99999");  // to nearest: 2
  CHECK(bound_text(0.5) == "0.5");
  CHECK(bound_text(123456.7) == "123456");
  CHECK(bound_text(9.9999996e-7) == "9.99999e-07");
  // Property: the text read back is <= b and within one unit of the sixth digit.
  for (double b = 1e-9; b < 1e9; b *= 1.0137) {
    const double v = std::strtod(bound_text(b).c_str(), nullptr);
    INFO(b);
    CHECK(v <= b);
    CHECK(b - v <= 1.000001e-5 * b);
  }
}

TEST_CASE("underflows tells a literal that lost its magnitude from a written zero", "[numbers]") {
  for (const char* zero : {"0", "-0", "+0.0", "0e-400", "0.000e+5", ".0", "-0.", "0x0p-2000"}) {
    CAPTURE(zero);
    CHECK_FALSE(underflows(zero, 0.0));
  }
  CHECK(underflows("1e-400", 0.0));
  CHECK(underflows("-1e-400", -0.0));
  CHECK(underflows("0.00001e-320", 0.0));
  CHECK(underflows("4.9e-324", std::numeric_limits<double>::denorm_min()));
  CHECK(underflows("1e-310", parse_real("1e-310").value()));
  CHECK_FALSE(underflows("2.2250738585072014e-308", std::numeric_limits<double>::min()));
  CHECK_FALSE(underflows("1e-300", 1e-300));
  CHECK_FALSE(underflows("5", 5.0));
}

TEST_CASE("a config number that underflows to 0 or a subnormal is an error naming the key", "[config][errors]") {
  Fixture f;
  const std::string range =
      "a nonzero number must have a magnitude between 2.2250738585072014e-308 and 1.7976931348623157e308";
  struct Case {
    std::string yaml, needle, message;
  };
  const std::vector<Case> cases = {
      {"human: {scale: 1e-400}", "1e-400", "human.scale must be a number >= 0 (q, multiplies the covariance), got 1e-400: " + range + " (it would be read as 0)"},
      {"human: {mu: [0, 4.9e-324, 0]}", "4.9e-324", "human.mu[1] must be a number, got 4.9e-324: " + range + " (it would be read as 5e-324)"},
      {"controllers: {a: {kind: leqg, theta: 1e-400}}\nbaseline: a", "1e-400", "controllers.a.theta must be"},
  };
  for (const auto& c : cases) {
    const std::string text = f.base() + "trajectory: A\n" + c.yaml + "\n";
    INFO(c.yaml);
    const std::string at = f.file() + ":" + pos(text, c.needle, f.base().size());
    const std::string error = error_of(f.config(text));
    CHECK(error.rfind(at + ": " + c.message, 0) == 0);
    CHECK(error.find(range) != std::string::npos);
  }
  // Zero written as zero, in any spelling, is still zero.
  for (const char* zero : {"0", "0.0", "-0e-400", "0e-999"}) {
    CAPTURE(zero);
    const auto p = f.config(f.base() + "trajectory: A\nhuman: {scale: " + std::string(zero) + "}\n");
    CHECK(load_experiment(p).grid[0].settings.human.scale == 0.0);
  }
}

TEST_CASE("wrap_angle gives the same bits as the exact remainder", "[angles]") {
  constexpr double pi = std::numbers::pi;
  const auto reference = [](double a) {
    double r = std::remainder(a, 2.0 * pi);
    if (r <= -pi) r += 2.0 * pi;
    return r;
  };
  CHECK(wrap_angle(pi) == pi);
  CHECK(wrap_angle(-pi) == pi);
  CHECK(wrap_angle(std::nextafter(-pi, 0.0)) == std::nextafter(-pi, 0.0));
  CHECK(wrap_angle(3 * pi) == reference(3 * pi));
  CHECK(wrap_angle(-0.0) == 0.0);
  CHECK(std::signbit(wrap_angle(-0.0)));
  CHECK(wrap_angle(2 * pi) == 0.0);
  CHECK(std::isnan(wrap_angle(std::numeric_limits<double>::quiet_NaN())));
  for (int i = -20000; i <= 20000; ++i) {
    const double a = i * 0.00271828 * pi;  // about +-170 rad, both sides of every multiple of pi
    for (const double x : {a, std::nextafter(a, -1e9), std::nextafter(a, 1e9)}) {
      const double w = wrap_angle(x), r = reference(x);
      if (std::memcmp(&w, &r, sizeof w) != 0) FAIL(fmt::format("wrap_angle({:a}) = {:a}, want {:a}", x, w, r));
      if (!(w > -pi && w <= pi)) FAIL(fmt::format("wrap_angle({:a}) = {:a} is outside (-pi, pi]", x, w));
    }
  }
}

TEST_CASE("edit_distance counts edits case-insensitively, swaps as one", "[suggest]") {
  CHECK(edit_distance("horizon", "horizon") == 0);
  CHECK(edit_distance("Q", "q") == 0);
  CHECK(edit_distance("horizn", "horizon") == 1);   // insertion
  CHECK(edit_distance("horizonn", "horizon") == 1); // deletion
  CHECK(edit_distance("horixon", "horizon") == 1);  // substitution
  CHECK(edit_distance("hoirzon", "horizon") == 1);  // adjacent swap
  CHECK(edit_distance("", "abc") == 3);
  CHECK(edit_distance("abc", "") == 3);
  CHECK(edit_distance("kitten", "sitting") == 3);
}

TEST_CASE("nearest suggests only a plausible typo", "[suggest]") {
  const std::vector<std::string> keys{"horizon", "Q", "R", "steps", "tau"};
  CHECK(nearest("horizn", keys) == std::optional<std::string>("horizon"));
  CHECK(nearest("q", keys) == std::optional<std::string>("Q"));
  CHECK(nearest("stpes", keys) == std::optional<std::string>("steps"));
  CHECK_FALSE(nearest("D", keys).has_value());        // a one-letter change rewrites the word
  CHECK_FALSE(nearest("seed", keys).has_value());     // too far from any key
  CHECK_FALSE(nearest("horizon", {}).has_value());
  // The first of equally close candidates.
  CHECK(nearest("ab", {"ax", "xb"}, 1) == std::optional<std::string>("ax"));
  // An explicit bound admits a missing word in a compound name.
  const std::vector<std::string> joints{"torso_lift_joint", "shoulder_pan_joint"};
  CHECK_FALSE(nearest("torso_joint", joints).has_value());
  CHECK(nearest("torso_joint", joints, 5) == std::optional<std::string>("torso_lift_joint"));
  CHECK_FALSE(nearest("torso_joint", joints, 4).has_value());
}

TEST_CASE("did_you_mean ends a message with the nearest candidate or nothing", "[suggest]") {
  CHECK(did_you_mean("controller.horizon") == "; did you mean 'controller.horizon'?");
  CHECK(did_you_mean("unicycl", {"differential_drive", "unicycle", "heading_only"}) ==
        "; did you mean 'unicycle'?");
  CHECK(did_you_mean("zzz", {"differential_drive", "unicycle", "heading_only"}).empty());
}

namespace {

// Sets an environment variable for one scope, restoring the previous state afterwards.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) ::setenv(name, value, 1);
    else ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_) ::setenv(name_, old_->c_str(), 1);
    else ::unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

std::string data_dir_error() {
  try {
    (void)data_dir();
  } catch (const Error& e) {
    CHECK(e.exit_status() == 2);
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("the data directory is found next to the executable or in UAMPC_DATA_DIR", "[data_dir]") {
  const fs::path exe_dir = fs::read_symlink("/proc/self/exe").parent_path();
  SECTION("by default, the build tree's share/uampc beside the test program") {
    ScopedEnv env("UAMPC_DATA_DIR", nullptr);
    CHECK(data_dir() == exe_dir / "share/uampc");
    CHECK(data_file("fetch.urdf") == exe_dir / "share/uampc/fetch.urdf");
    // The staged copy is the shipped file.
    CHECK(read_file(data_file("fetch.urdf")) == read_file(fs::path(UAMPC_SOURCE_DIR) / "data/fetch.urdf"));
  }
  SECTION("UAMPC_DATA_DIR, when set, is the only place searched") {
    TempDir t;
    write_file(t / "fetch.urdf", "<robot/>");
    {
      ScopedEnv env("UAMPC_DATA_DIR", t.path().c_str());
      CHECK(data_dir() == t.path());
    }
    const std::string missing = (t / "none").string();
    ScopedEnv env("UAMPC_DATA_DIR", missing.c_str());
    const std::string msg = data_dir_error();
    CHECK_THAT(msg, Contains("cannot find the uampc data (fetch.urdf)"));
    CHECK_THAT(msg, Contains("searched $UAMPC_DATA_DIR=" + missing));
    CHECK_THAT(msg, !Contains((exe_dir / "share/uampc").string()));
  }
  SECTION("an empty UAMPC_DATA_DIR counts as unset") {
    ScopedEnv env("UAMPC_DATA_DIR", "");
    CHECK(data_dir() == exe_dir / "share/uampc");
  }
}

// ---------------------------------------------------------------------------------------
// controllers and baseline

namespace {

const BeliefSpec& belief_of(const ControllerSpec& c) { return c.get<BeliefSpec>("belief"); }
const std::string& preview_of(const ControllerSpec& c) { return c.get<std::string>("preview"); }

}  // namespace

TEST_CASE("without a controllers section the default pair is BHU and N-BHU with baseline nbhu", "[config][controllers]") {
  Fixture f;
  const auto e = load_experiment(f.config(f.base() + "trajectory: A\n"));
  REQUIRE(e.controller_names == std::vector<std::string>{"bhu", "nbhu"});
  CHECK(e.baseline == 1);
  const auto& cs = e.grid.at(0).settings.controllers;
  REQUIRE(cs.size() == 2);
  CHECK(cs[0].name == "bhu");
  CHECK(cs[0].kind == "ua_dare");
  CHECK(belief_of(cs[0]).source == BeliefSpec::Source::model);
  CHECK(preview_of(cs[0]) == "nominal");
  CHECK(cs[1].name == "nbhu");
  CHECK(cs[1].kind == "ua_dare");
  CHECK(belief_of(cs[1]).source == BeliefSpec::Source::none);
  CHECK(preview_of(cs[1]) == "nominal");
  // Every parameter is dumped, the pose group under its own head.
  CHECK_THAT(e.resolved, Contains("controllers:\n  bhu:\n    kind: ua_dare  # default\n    belief: model  # default\n"
                                  "    preview: nominal  # default\n    pose:\n      score: none  # default\n      every: 5  # default\n      candidates: 16  # default\n"
                                  "      reach: 0.2  # default\n      transition: 1  # default\n      gain: 1  # default\n"
                                  "  nbhu:\n    kind: ua_dare  # default\n"
                                  "    belief: none  # default\n    preview: nominal  # default\n    pose:\n      score: none  # default\n      every: 5  # default\n      candidates: 16  # default\n"
                                  "      reach: 0.2  # default\n      transition: 1  # default\n      gain: 1  # default\n"
                                  "baseline: nbhu  # default\n"));
  // The file may name the baseline of the default pair.
  CHECK(load_experiment(f.config(f.base() + "trajectory: A\nbaseline: bhu\n")).baseline == 0);
}

TEST_CASE("an explicit controllers section is read in file order with its parameters", "[config][controllers]") {
  Fixture f;
  const std::string text = f.base() + R"(trajectory: A
controllers:
  given_sd: {kind: ua_dare, belief: {mu: [0.001, 0, -0.002], stddev: [0.01, 0.02, 0.03]}}
  regulator: {kind: ua_dare, belief: none, preview: none}
  given_cov: {kind: ua_dare, belief: {covariance: [[4e-4, 1e-4, 0], [1e-4, 4e-4, 0], [0, 0, 1e-4]]}}
baseline: regulator
)";
  const auto e = load_experiment(f.config(text));
  REQUIRE(e.controller_names == std::vector<std::string>{"given_sd", "regulator", "given_cov"});
  CHECK(e.baseline == 1);
  const auto& cs = e.grid.at(0).settings.controllers;
  REQUIRE(cs.size() == 3);
  const auto& a = belief_of(cs[0]);
  CHECK(a.source == BeliefSpec::Source::given);
  CHECK(a.given.mu == Vec3(0.001, 0, -0.002));
  CHECK(a.given.sigma == Vec3(0.01 * 0.01, 0.02 * 0.02, 0.03 * 0.03).asDiagonal().toDenseMatrix());
  CHECK(preview_of(cs[0]) == "nominal");
  CHECK(belief_of(cs[1]).source == BeliefSpec::Source::none);
  CHECK(preview_of(cs[1]) == "none");
  const auto& c = belief_of(cs[2]);
  CHECK(c.source == BeliefSpec::Source::given);
  CHECK(c.given.mu == Vec3::Zero());
  CHECK(c.given.sigma(0, 1) == 1e-4);
  // Parameters come in the order of the kind's table, whatever the file's order.
  REQUIRE(cs[1].params.size() == 8);
  CHECK(cs[1].params[0].first == "belief");
  CHECK(cs[1].params[1].first == "preview");
  CHECK(cs[1].params[2].first == "pose.score");

  // One controller needs no baseline.
  const auto one = load_experiment(f.config(f.base() + "trajectory: A\ncontrollers: {solo: {kind: ua_dare}}\n"));
  CHECK(one.controller_names == std::vector<std::string>{"solo"});
  CHECK(one.baseline == 0);
  CHECK_THAT(one.resolved, Contains("  solo:\n    kind: ua_dare\n    belief: model  # default\n"));
  CHECK_THAT(one.resolved, Contains("baseline: solo  # default\n"));
}

namespace {
// The registry's kinds as messages list them: a kind added there needs no line here.
std::string kind_list() {
  std::string out;
  for (const auto& k : controller_kinds()) out += (out.empty() ? "" : ", ") + k.kind;
  return out;
}
}  // namespace

TEST_CASE("controllers errors name the place, the key and what is accepted", "[config][controllers][errors]") {
  Fixture f;
  const std::string base = f.base();
  const auto check = [&](const std::string& yaml, const std::string& needle, const std::string& message) {
    const std::string text = f.base() + "trajectory: A\n" + yaml;
    INFO(yaml);
    CHECK(error_of(f.config(text)) == f.file() + ":" + pos(text, needle, f.base().size()) + ": " + message);
  };
  // A dotted key inside a controller's map: refused with its nested spelling, alone and
  // beside the nested group it would otherwise race with.
  check("controllers: {x: {kind: ua_dare, pose.every: 3}}\n", "pose.every",
        "key 'controllers.x.pose.every' is written with a '.' in one key; a file nests keys: write pose: {every: 3}");
  check("controllers: {x: {kind: ua_dare, pose: {every: 7}, pose.every: 3}}\n", "pose.every",
        "key 'controllers.x.pose.every' is written with a '.' in one key; a file nests keys: write pose: {every: 3}");
  check("controllers: {x: {kind: ua_dare, pose: {score.x: 3}}}\n", "score.x",
        "key 'controllers.x.pose.score.x' is written with a '.' in one key; a file nests keys: write score: {x: 3}");
  check("controllers: {x-y: {kind: ua_dare}}\n", "x-y",
        "controller name 'x-y' is not accepted: a name is a letter followed by letters, digits or _ "
        "([A-Za-z][A-Za-z0-9_]*), as it becomes a CSV column and part of file names");
  check("controllers: {2nd: {kind: ua_dare}}\n", "2nd", "controller name '2nd' is not accepted: a name is a letter "
        "followed by letters, digits or _ ([A-Za-z][A-Za-z0-9_]*), as it becomes a CSV column and part of file names");
  check("controllers: {a: {belief: none}}\n", "a:", "controllers.a.kind is required: the kind of controller (kinds: " + kind_list() + ")");
  check("controllers: {a: {kind: ua_dar}}\n", "ua_dar}",
        "unknown controller kind 'ua_dar'; did you mean 'ua_dare'? (kinds: " + kind_list() + ")");
  check("controllers: {a: {kind: ua_dare, previw: none}}\n", "previw",
        "unknown key 'controllers.a.previw'; did you mean 'controllers.a.preview'? (keys of a ua_dare controller: "
        "kind, belief, preview, pose)");
  check("controllers: {a: {kind: ua_dare, Kind: ua_dare}}\n", "Kind",
        "unknown key 'controllers.a.Kind'; did you mean 'controllers.a.kind'? (keys of a ua_dare controller: "
        "kind, belief, preview, pose)");
  check("controllers: {a: {kind: ua_dare, preview: nomnal}}\n", "nomnal",
        "controllers.a.preview must be one of nominal | none, got nomnal; did you mean 'nominal'?");
  check("controllers: {a: {kind: ua_dare, belief: mdel}}\n", "mdel",
        "controllers.a.belief must be model, none, online, {mu: [3 numbers], stddev: [3 numbers >= 0]}, {mu: [3 "
        "numbers], covariance: a 3x3 list of lists} (mu defaults to zero) or {online: {prior: model | none | {mu, "
        "stddev | covariance}, strength: a number >= 0, forgetting: a number in (0, 1]}}, got mdel; did you mean "
        "'model'?");
  check("controllers: {a: {kind: ua_dare, belief: {stdev: [1, 1, 1]}}}\n", "stdev",
        "unknown key 'controllers.a.belief.stdev'; did you mean 'controllers.a.belief.stddev'? (keys of a belief: mu, "
        "stddev, covariance)");
  check("controllers: {a: {kind: ua_dare, belief: {stddev: [1, 1, 1], covariance: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}}\n",
        "[[", "give either controllers.a.belief.stddev or controllers.a.belief.covariance, not both");
  check("controllers: {a: {kind: ua_dare, belief: {stddev: [1, -1, 1]}}}\n", "-1",
        "controllers.a.belief.stddev[1] must be a number >= 0, got -1");
  check("controllers: {a: {kind: ua_dare, belief: {mu: [0, 0], stddev: [1, 1, 1]}}}\n", "[0, 0]",
        "controllers.a.belief.mu must be a list of 3 numbers (metres per step), got [0, 0]");
  const std::string bad_cov = "controllers: {a: {kind: ua_dare, belief: {covariance: [[1, 2, 0], [2, 1, 0], [0, 0, 1]]}}}\n";
  check(bad_cov, "[[",
        "controllers.a.belief.covariance: Sigma must be symmetric positive semidefinite, but its smallest eigenvalue "
        "is -1 (largest 3)");
  check("controllers: {a: 3}\n", "3}", "controllers.a must be a map {kind: K, parameters of K} (kinds: " + kind_list() + "), got 3");
  check("controllers: {}\n", "{}", "controllers must define at least one controller, name -> {kind: K, ...} (kinds: " + kind_list() + ")");
  check("baseline: nbh\n", "nbh", "unknown controller 'nbh' in baseline; did you mean 'nbhu'? (controllers: bhu, nbhu)");
  check("controllers: {a: {kind: ua_dare}, b: {kind: ua_dare}}\n", "{a:",
        "baseline is required when several controllers are defined (a, b): name the one the others are compared with");
  check("controllers: {a: {kind: ua_dare, preview: none, preview: none}}\n", "preview: none}",
        "duplicate key 'controllers.a.preview' (first given at line " +
            std::to_string(std::count(base.begin(), base.end(), '\n') + 2) + ")");
}

// Issue 21: every name the outputs contain (output_names, the one place that builds them)
// taken as a controller's name is refused, naming the controller and what it collides
// with; so a name the outputs gain later is covered here without a line of this test.
TEST_CASE("a controller name that is or builds a name the outputs hold is refused", "[config][controllers][names]") {
  Fixture f;
  const std::string head = f.base() +
                           "trajectory: A\n"
                           "sweep: {trajectory: [A, B], controller.horizon: [3, 4], controllers.c.preview: [nominal, none]}\n"
                           "baseline: b\n"
                           "controllers:\n"
                           "  a: {kind: ua_dare}\n"
                           "  b: {kind: ua_dare, belief: none}\n"
                           "  c: {kind: ua_dare}\n";
  const Experiment e = load_experiment(f.config(head));
  const auto names = output_names(make_layout(e));
  const std::set<std::string> controllers = {"a", "b", "c"};
  const std::string stem = std::string(kStepsStemPattern) + "_";
  auto valid = [](const std::string& s) {
    if (s.empty() || !std::isalpha(static_cast<unsigned char>(s[0]))) return false;
    return std::all_of(s.begin(), s.end(), [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_'; });
  };
  std::map<NameSpace, int> tried;
  std::set<std::string> candidates;
  for (const auto& n : names) {
    // The output directory's own files are fixed names: no controller's name builds them.
    if (n.where == NameSpace::out_dir) continue;
    std::string candidate = n.name;
    if (n.where == NameSpace::steps_dir) {
      REQUIRE(candidate.compare(0, stem.size(), stem) == 0);
      REQUIRE(candidate.size() > stem.size() + 4);
      candidate = candidate.substr(stem.size(), candidate.size() - stem.size() - 4);
    }
    // A label of a dotted axis is no controller name; a controller's own name is a duplicate key.
    // Each candidate once: the first file that holds the name is the one its message names.
    if (!valid(candidate) || controllers.count(candidate) || !candidates.insert(candidate).second) continue;
    INFO(name_space_text(n.where) << ": " << n.name << " (" << n.what << ")");
    const std::string text = head + "  " + candidate + ": {kind: ua_dare, preview: none}\n";
    const std::string message = error_of(f.config(text));
    CHECK_THAT(message, StartsWith(f.file() + ":" + pos(text, candidate + ": {kind", head.size()) + ": controllers." +
                                   candidate + ": the name gives the "));
    // Table.csv is checked first: a trials.csv name such as a_tracking may already clash
    // there (a_tracking_ci95_lo is also a's tracking interval).
    if (n.where == NameSpace::trials_csv && message.find(" in table.csv (") != std::string::npos)
      CHECK_THAT(message, Contains("which is also the "));
    else
      CHECK_THAT(message, Contains("which is also " + n.what));
    CHECK_THAT(message, EndsWith("; choose another name (the names a controller cannot take: "
                                 "docs/config.md#controller-names)"));
    ++tried[n.where];
  }
  // Every kind of name was tried: the labels, statistics and paired columns of table.csv,
  // trials.csv's, and the human's file.
  CHECK(tried[NameSpace::table_csv] > 100);
  CHECK(tried[NameSpace::trials_csv] > 15);
  CHECK(tried[NameSpace::steps_dir] == 1);

  // The ones the issue names, with the whole message.
  auto refused = [&](const std::string& yaml, const std::string& needle, const std::string& message) {
    const std::string text = f.base() + "trajectory: A\n" + yaml;
    INFO(yaml);
    CHECK(error_of(f.config(text)) == f.file() + ":" + pos(text, needle, f.base().size()) + ": " + message);
  };
  const std::string tail = "; choose another name (the names a controller cannot take: docs/config.md#controller-names)";
  refused("controllers: {human: {kind: ua_dare}, nbhu: {kind: ua_dare, belief: none}}\nbaseline: nbhu\n", "human",
          "controllers.human: the name gives the file steps/pointPPP_trialTTTTT_human.csv (the per-step trace of "
          "controller human), which is also the human's offsets file" + tail);
  // A file system that ignores case (macOS, Windows) would write one file for both.
  refused("controllers: {nbhu: {kind: ua_dare, belief: none}, HUMAN: {kind: ua_dare}}\nbaseline: nbhu\n", "HUMAN",
          "controllers.HUMAN: the name gives the file steps/pointPPP_trialTTTTT_HUMAN.csv (the per-step trace of "
          "controller HUMAN), which is also the human's offsets file (steps/pointPPP_trialTTTTT_human.csv) on a file "
          "system that ignores case" + tail);
  refused("controllers: {Bhu: {kind: ua_dare}, bhu: {kind: ua_dare, belief: none}}\nbaseline: bhu\n", "bhu:",
          "controllers.bhu: the name gives the file steps/pointPPP_trialTTTTT_bhu.csv (the per-step trace of controller "
          "bhu), which is also the per-step trace of controller Bhu (steps/pointPPP_trialTTTTT_Bhu.csv) on a file system "
          "that ignores case" + tail);
  refused("controllers: {trials: {kind: ua_dare}, nbhu: {kind: ua_dare, belief: none}}\nbaseline: nbhu\n", "trials",
          "controllers.trials: the name gives the column trials in table.csv (the mean cost of controller trials), "
          "which is also the number of trials" + tail);
  refused("controllers: {x: {kind: ua_dare}, x_sd: {kind: ua_dare, belief: none}}\nbaseline: x\n", "x_sd",
          "controllers.x_sd: the name gives the column x_sd in table.csv (the mean cost of controller x_sd), which is "
          "also the standard deviation of the cost of controller x" + tail);
  refused("controllers: {diff: {kind: ua_dare}, nbhu: {kind: ua_dare, belief: none}}\nbaseline: nbhu\n", "diff",
          "controllers.diff: the name gives the column diff in table.csv (the mean cost of controller diff), which is "
          "also the mean of the paired difference nbhu - diff" + tail);
  refused("controllers: {x_tracking: {kind: ua_dare}, x: {kind: ua_dare, belief: none}}\nbaseline: x\n", "x_tracking",
          "controllers.x_tracking: the name gives the column x_tracking_ci95_lo in table.csv (the 95% CI low end of the "
          "cost of controller x_tracking), which is also the ci95_lo of the tracking of controller x" + tail);
  refused("controllers: {x_unreachable: {kind: ua_dare}, x: {kind: ua_dare, belief: none}}\nbaseline: x\n",
          "x_unreachable",
          "controllers.x_unreachable: the name gives the column x_unreachable in trials.csv (the cost of controller "
          "x_unreachable), which is also the unreachable flag of controller x" + tail);
  refused("controllers: {point: {kind: ua_dare}, nbhu: {kind: ua_dare, belief: none}}\nbaseline: nbhu\n", "point",
          "controllers.point: the name gives the column point in trials.csv (the cost of controller point), which is "
          "also the grid point index" + tail);
  refused("controllers: {Q: {kind: ua_dare}}\n", "Q:",
          "controllers.Q: the name gives the column Q in table.csv (the mean cost of controller Q), which is also the "
          "label column Q" + tail);
  // From the command line, and whether or not output.per_step asks for the files: a name is
  // accepted or not for every output the experiment may write.
  const auto p = f.config(f.base() + "trajectory: A\noutput: {per_step: false, trials: false}\n");
  CHECK_THAT(error_of(p, {set("controllers.human.kind=ua_dare"), set("baseline=bhu")}),
             Contains("controllers.human: the name gives the file steps/pointPPP_trialTTTTT_human.csv"));
  // Names next to these are accepted.
  for (const std::string ok : {"humans", "trials2", "diffs", "x_sdev", "pointer", "q2", "bhu_trials"}) {
    INFO(ok);
    CHECK_NOTHROW(load_experiment(f.config(f.base() + "trajectory: A\nbaseline: nbhu\ncontrollers: {nbhu: {kind: "
                                           "ua_dare, belief: none}, " + ok + ": {kind: ua_dare}}\n")));
  }
}

TEST_CASE("the command line modifies or replaces the default pair", "[config][controllers][set]") {
  Fixture f;
  const auto p = f.config(f.base() + "trajectory: A\n");
  {
    const auto e = load_experiment(p, {set("controllers.nbhu.preview=none")});
    const auto& cs = e.grid.at(0).settings.controllers;
    REQUIRE(cs.size() == 2);
    CHECK(preview_of(cs[1]) == "none");
    CHECK(belief_of(cs[1]).source == BeliefSpec::Source::none);
    CHECK(preview_of(cs[0]) == "nominal");
    CHECK(e.baseline == 1);
    CHECK_THAT(e.resolved, Contains("  nbhu:\n    kind: ua_dare  # default\n    belief: none  # default\n"
                                    "    preview: none  # --set\n"));
  }
  {
    const auto e = load_experiment(p, {set("controllers.bhu.belief=none")});
    CHECK(belief_of(e.grid.at(0).settings.controllers.at(0)).source == BeliefSpec::Source::none);
  }
  {
    const auto e = load_experiment(
        p, {set("controllers={a: {kind: ua_dare}, b: {kind: ua_dare, belief: none}}"), set("baseline=b")});
    CHECK(e.controller_names == std::vector<std::string>{"a", "b"});
    CHECK(e.baseline == 1);
    CHECK_THAT(e.resolved, Contains("baseline: b  # --set\n"));
  }
  {
    const auto e = load_experiment(p, {set("controllers={solo: {kind: ua_dare}}")});
    CHECK(e.controller_names == std::vector<std::string>{"solo"});
    CHECK(e.baseline == 0);
  }
  {
    const auto e = load_experiment(p, {set("controllers.third.kind=ua_dare"), set("controllers.third.preview=none")});
    CHECK(e.controller_names == std::vector<std::string>{"bhu", "nbhu", "third"});
    CHECK(e.baseline == 1);
  }
  // Errors in the default entries are located at the --set argument that caused them.
  CHECK(error_of(p, {set("controllers.nbhu.preview=x")}) ==
        "--set controllers.nbhu.preview=x: controllers.nbhu.preview must be one of nominal | none, got x");
  CHECK(error_of(p, {set("controllers.nbhu.previw=none")}) ==
        "--set controllers.nbhu.previw=none: unknown key 'controllers.nbhu.previw'; did you mean "
        "'controllers.nbhu.preview'? (keys of a ua_dare controller: kind, belief, preview, pose)");
  CHECK(error_of(p, {set("controllers.c.belief=none")}) ==
        "--set controllers.c.belief=none: controllers.c.kind is required: the kind of controller (kinds: " + kind_list() + ")");
  CHECK(error_of(p, {set("baseline=nbh")}) ==
        "--set baseline=nbh: unknown controller 'nbh' in baseline; did you mean 'nbhu'? (controllers: bhu, nbhu)");
  CHECK(error_of(p, {set("controllers={a: {kind: ua_dare}, b: {kind: ua_dare}}")}) ==
        "--set controllers={a: {kind: ua_dare}, b: {kind: ua_dare}}: baseline is required when several controllers "
        "are defined (a, b): name the one the others are compared with");
}

TEST_CASE("a parameter of a controller may be swept", "[config][controllers][sweep]") {
  Fixture f;
  const auto p = f.config(f.base() + "trajectory: A\nsweep: {controllers.nbhu.preview: [nominal, none]}\n");
  const auto e = load_experiment(p);
  REQUIRE(e.grid.size() == 2);
  CHECK(preview_of(e.grid[0].settings.controllers.at(1)) == "nominal");
  CHECK(preview_of(e.grid[1].settings.controllers.at(1)) == "none");
  CHECK(preview_of(e.grid[1].settings.controllers.at(0)) == "nominal");
  CHECK(e.grid[1].coordinates.at(0).key == "controllers.nbhu.preview");
  CHECK(e.grid[1].coordinates.at(0).value == "none");
  CHECK(e.controller_names == std::vector<std::string>{"bhu", "nbhu"});
  CHECK_THAT(e.resolved, Contains("    preview: nominal  # swept\n"));

  const auto s = load_experiment(f.config(f.base() + "trajectory: A\n"),
                                 {set("sweep={controllers.bhu.belief: [model, {stddev: [0.01, 0.01, 0.01]}]}")});
  REQUIRE(s.grid.size() == 2);
  CHECK(belief_of(s.grid[0].settings.controllers.at(0)).source == BeliefSpec::Source::model);
  CHECK(belief_of(s.grid[1].settings.controllers.at(0)).source == BeliefSpec::Source::given);
  CHECK(belief_of(s.grid[1].settings.controllers.at(0)).given.sigma(2, 2) == 0.01 * 0.01);

  const auto check = [&](const std::string& axis, const std::string& message) {
    const std::string text = f.base() + "trajectory: A\nsweep:\n  " + axis + ": [x]\n";
    INFO(axis);
    CHECK(error_of(f.config(text)) == f.file() + ":" + pos(text, axis, f.base().size()) + ": " + message);
  };
  const std::string why = " cannot be swept: the controllers, their names, order and kinds are the same at every "
                          "grid point (a parameter of one may be swept: controllers.NAME.KEY)";
  check("controllers.nbhu.kind", "controllers.nbhu.kind" + why);
  check("controllers.nbhu", "controllers.nbhu" + why);
  check("controllers", "controllers" + why);
  check("baseline", "baseline is not a setting of one run and cannot be swept");
  // A swept value is checked against the kind's table at its place in the sweep.
  const std::string text = f.base() + "trajectory: A\nsweep: {controllers.nbhu.preview: [nominal, nomnal]}\n";
  CHECK(error_of(f.config(text)) == f.file() + ":" + pos(text, "nomnal") +
                                        ": controllers.nbhu.preview must be one of nominal | none, got nomnal; did "
                                        "you mean 'nominal'?");
}

TEST_CASE("a swept key's own value is checked like any other", "[config][sweep][errors]") {
  Fixture f;
  const std::string text = f.base() + "trajectory: A\ncontroller: {Q: abc}\nsweep: {controller.Q: [1, 2]}\n";
  CHECK_THAT(error_of(f.config(text)),
             StartsWith(f.file() + ":" + pos(text, "abc") + ": controller.Q must be a number (times the 6x6 identity)"));
  const std::string text2 =
      f.base() + "trajectory: A\ncontrollers: {a: {kind: ua_dare, preview: nomnal}}\nsweep: {controllers.a.preview: [none]}\n";
  CHECK_THAT(error_of(f.config(text2)),
             StartsWith(f.file() + ":" + pos(text2, "nomnal") + ": controllers.a.preview must be one of nominal | none"));
  // A --set of the swept key replaces the file's value, as for any key.
  CHECK(load_experiment(f.config(text), {set("controller.Q=3")}).grid.size() == 1);
}

TEST_CASE("every grid point reads its own values, under named entries and groups too", "[config][sweep]") {
  // Points past the first are read over the tree of point 0 with their axis values laid
  // over it: the maps above an axis key (robot.initial.joints, robot.locked, a controller,
  // its pose group) are point 0's, the values at the keys each point's own.
  Fixture f;
  const std::string text = f.base() + "trajectory: A\nsweep:\n"
                                      "  robot.initial.joints.elbow_flex_joint: [-1.0, -0.5]\n"
                                      "  robot.locked.torso_lift_joint: [0, 0.1]\n"
                                      "  controllers.bhu.pose.every: [1, 5]\n"
                                      "  controllers.nbhu.belief: [none, {stddev: [0.01, 0.02, 0.03]}]\n";
  const auto e = load_experiment(f.config(text));
  REQUIRE(e.grid.size() == 16);
  for (std::size_t i = 0; i < 16; ++i) {
    INFO("grid point " << i);
    const RunSettings& s = e.grid[i].settings;
    const std::size_t a = i / 8, b = (i / 4) % 2, c = (i / 2) % 2, d = i % 2;
    CHECK(s.initial.theta(4) == (a ? -0.5 : -1.0));  // elbow_flex is q4
    REQUIRE(s.robot.locked.size() == 1);
    CHECK(s.robot.locked[0].value == (b ? 0.1 : 0.0));
    CHECK(s.controllers.at(0).get<long long>("pose.every") == (c ? 5 : 1));
    CHECK(belief_of(s.controllers.at(1)).source == (d ? BeliefSpec::Source::given : BeliefSpec::Source::none));
    if (d) CHECK(belief_of(s.controllers.at(1)).given.sigma(1, 1) == 0.02 * 0.02);
    CHECK(belief_of(s.controllers.at(0)).source == BeliefSpec::Source::model);
  }
  // A whole group as the axis, and an error in the last value of each kind of axis: at the
  // place of that value (or, for a joint's limits, of the axis that wrote the joint).
  const auto group = load_experiment(f.config(f.base() + "trajectory: A\nsweep: {controllers.bhu.pose: [{every: 1}, {every: 7}]}\n"));
  CHECK(group.grid.at(1).settings.controllers.at(0).get<long long>("pose.every") == 7);
  const auto error = [&](const std::string& sweep) {
    const std::string t = f.base() + "trajectory: A\nsweep: " + sweep + "\n";
    return std::pair{t, error_of(f.config(t))};
  };
  {
    const auto [t, message] = error("{human.scale: [1, 2], controllers.bhu.pose: [{every: 1}, {evry: 2}]}");
    CHECK_THAT(message, StartsWith(f.file() + ":" + pos(t, "evry") +
                                   ": unknown key 'controllers.bhu.pose.evry'; did you mean 'controllers.bhu.pose.every'?"));
  }
  {
    const auto [t, message] = error("{controllers.bhu.pose.every: [1, 0]}");
    CHECK_THAT(message, StartsWith(f.file() + ":" + pos(t, "0]") + ": controllers.bhu.pose.every must be"));
  }
  {
    const auto [t, message] = error("{robot.initial.joints.elbow_flex_joint: [-1.0, 9]}");
    CHECK_THAT(message, StartsWith(f.file() + ":" + pos(t, "robot.initial") +
                                   ": robot.initial.joints: elbow_flex_joint = 9 is outside the joint's limits"));
  }
  {
    const auto [t, message] = error("{robot.initial.joints.elbow_flex_joint: [-1.0, abc]}");
    CHECK_THAT(message, StartsWith(f.file() + ":" + pos(t, "abc") + ": robot.initial.joints.elbow_flex_joint must be"));
  }
  {
    const auto [t, message] = error("{controllers.nbhu.belief: [none, {stddev: [1, 2]}]}");
    CHECK_THAT(message, StartsWith(f.file() + ":" + pos(t, "[1, 2]") + ": controllers.nbhu.belief.stddev must be"));
  }
  {
    const auto [t, message] = error("{controller.Q: [1, 2], simulation.steps: [20, 19]}");
    CHECK_THAT(message, StartsWith(f.file() + ":" + pos(t, "traj/A.csv") + ": trajectory 'A' ("));
    CHECK_THAT(message, EndsWith("but simulation.steps is 19: it must hold r(0..T), 20 rows"));
  }
}

TEST_CASE("the work per grid point does not grow with the grid", "[config][sweep]") {
  // Expansion copies maps for grid point 0 (and for the swept keys' own values) only; every
  // other point is read over point 0's tree. Were each point to build its own tree from the
  // base, yaml-cpp would merge the base's node set into every copy and the copies into the
  // base's: work and memory per point growing with the number of points, quadratic in all.
  Fixture f;
  const auto copies = [&](int n) {
    std::string scale, Q;
    for (int i = 1; i <= n; ++i) {
      scale += fmt::format("{}{}", i > 1 ? ", " : "", i);
      Q += fmt::format("{}{}", i > 1 ? ", " : "", 1000 * i);
    }
    const std::string text = f.base() + "trajectory: A\ncontroller: {Q: 5}\nsweep:\n  human.scale: [" + scale +
                             "]\n  controller.Q: [" + Q + "]\n  robot.initial.joints.elbow_flex_joint: [-1.0, -0.5]\n"
                             "  controllers.nbhu.belief: [none, model]\n";
    const std::size_t before = config::copied_maps();
    const auto e = load_experiment(f.config(text), {set("controllers.bhu.pose.every=3")});
    CHECK(e.grid.size() == static_cast<std::size_t>(4 * n * n));
    CHECK(e.grid.back().settings.human.scale == n);
    return config::copied_maps() - before;
  };
  const std::size_t small = copies(2), large = copies(20);  // 16 and 1600 grid points
  CHECK(small > 0);
  CHECK(large == small);
}

TEST_CASE("the resolved dump with controllers loads back to the same experiment", "[config][controllers]") {
  Fixture f;
  const std::string text = f.base() + R"(trajectory: A
controllers:
  mine: {kind: ua_dare, belief: {mu: [0.001, 0.002, 0.003], stddev: [0.014, 0.025, 0.010]}}
  plain: {kind: ua_dare, belief: none}
  other: {kind: ua_dare, belief: {covariance: [[4e-4, 1e-4, 0], [1e-4, 4e-4, 0], [0, 0, 1e-4]]}}
baseline: plain
sweep: {controllers.other.preview: [none, nominal]}
)";
  const auto e = load_experiment(f.config(text), {set("controllers.plain.preview=none")});
  const auto again_file = f.dir / "elsewhere/resolved.yaml";
  write_file(again_file, describe_experiment(e));
  const auto again = load_experiment(again_file);
  CHECK(again.controller_names == e.controller_names);
  CHECK(again.baseline == e.baseline);
  REQUIRE(again.grid.size() == e.grid.size());
  for (std::size_t i = 0; i < e.grid.size(); ++i) {
    INFO("grid point " << i);
    const auto& a = e.grid[i].settings.controllers;
    const auto& b = again.grid[i].settings.controllers;
    REQUIRE(a.size() == b.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
      INFO(a[k].name);
      CHECK(a[k].name == b[k].name);
      CHECK(a[k].kind == b[k].kind);
      CHECK(preview_of(a[k]) == preview_of(b[k]));
      CHECK(belief_of(a[k]).source == belief_of(b[k]).source);
      CHECK(belief_of(a[k]).given.mu == belief_of(b[k]).given.mu);
      CHECK(belief_of(a[k]).given.sigma == belief_of(b[k]).given.sigma);
    }
  }
  CHECK(preview_of(e.grid[0].settings.controllers[1]) == "none");
  CHECK(preview_of(e.grid[1].settings.controllers[2]) == "nominal");
  CHECK_THAT(e.resolved, Contains("    preview: none  # --set\n"));
  CHECK_THAT(e.resolved, Contains("    preview: none  # swept\n"));
  CHECK_THAT(e.resolved, Contains("baseline: plain\n"));
}

TEST_CASE("a dotted key in a file is an error naming the nested spelling", "[config][errors]") {
  Fixture f;
  struct Case {
    std::string yaml, needle, message;
  };
  const std::vector<Case> cases = {
      {"controller.horizon: 3", "controller.horizon",
       "key 'controller.horizon' is written with a '.' in one key; a file nests keys: write controller: {horizon: 3}"},
      {"human.scale: 7", "human.scale",
       "key 'human.scale' is written with a '.' in one key; a file nests keys: write human: {scale: 7}"},
      {"robot:\n  initial.heading: 1", "initial.heading",
       "key 'robot.initial.heading' is written with a '.' in one key; a file nests keys: write robot: {initial: "
       "{heading: 1}}"},
      {"simulation.stepz: 3", "simulation.stepz",
       "key 'simulation.stepz' is written with a '.' in one key; a file nests keys: write simulation: {stepz: 3}"},
  };
  for (const auto& c : cases) {
    const std::string text = f.base() + "trajectory: A\n" + c.yaml + "\n";
    INFO(c.yaml);
    CHECK(error_of(f.config(text)) == f.file() + ":" + pos(text, c.needle, text.find(c.yaml)) + ": " + c.message);
  }
  // A sweep axis is a key path and keeps its dots.
  CHECK_NOTHROW(load_experiment(f.config(f.base() + "trajectory: A\nsweep: {human.scale: [1, 2]}\n")));
}

TEST_CASE("a second YAML document in a file is an error at its line", "[config][errors]") {
  Fixture f;
  const std::string text = f.base() + "trajectory: A\n---\nseed: 3\n";
  CHECK(error_of(f.config(text)) ==
        f.file() + ":" + pos(text, "---") +
            ": a second YAML document begins here; an experiment file holds one document (remove the '---' line "
            "and what follows, or merge it into the first)");
  const std::string empty_second = f.base() + "trajectory: A\n---\n";
  CHECK_THAT(error_of(f.config(empty_second)), StartsWith(f.file() + ":" + pos(empty_second, "---") + ": a second YAML document"));
  // A '---' that opens the only document is fine.
  CHECK_NOTHROW(load_experiment(f.config("---\n" + f.base() + "trajectory: A\n")));
}

TEST_CASE("quoted numbers and tags are rejected with what is accepted", "[config][errors]") {
  Fixture f;
  struct Case {
    std::string yaml, needle, message;
  };
  const std::vector<Case> cases = {
      {"controller: {horizon: \"3\"}", "\"3\"",
       "controller.horizon must be an integer between 1 and 64 (steps of the MPC horizon H), got '3' (a quoted "
       "string; write the number without quotes)"},
      {"human: {scale: '2'}", "'2'",
       "human.scale must be a number >= 0 (q, multiplies the covariance), got '2' (a quoted string; write the "
       "number without quotes)"},
      {"seed: \"5\"", "\"5\"",
       "seed must be an unsigned 64-bit integer (0 to 18446744073709551615), got '5' (a quoted string; write "
       "the number without quotes)"},
      {"output: {per_step: \"true\"}", "\"true\"",
       "output.per_step must be true or false, got 'true' (a quoted string; write true or false without quotes)"},
      {"controller: {horizon: !foo 3}", "!foo",
       "controller.horizon: the tag '!foo' is not accepted; write the value without a tag"},
      {"human: {mu: !!str [0, 0, 0]}", "!!str",
       "human.mu: the tag '!!str' is not accepted; write the value without a tag"},
      {"controller: {Q: [1, 1, 1, 1, 1, '1']}", "'1'",
       "controller.Q[5] must be a number, got '1' (a quoted string; write the number without quotes)"},
      {"controllers: {a: {kind: ua_mpc_box, margin: \"0.1\"}}", "\"0.1\"",
       "controllers.a.margin must be"},
  };
  for (const auto& c : cases) {
    const std::string text = f.base() + "trajectory: A\n" + c.yaml + "\n";
    INFO(c.yaml);
    CHECK_THAT(error_of(f.config(text)), StartsWith(f.file() + ":" + pos(text, c.needle, text.find(c.yaml)) + ": " + c.message));
  }
  const auto p = f.config(f.base() + "trajectory: A\n");
  CHECK_THAT(error_of(p, {set("simulation.steps=\"20\"")}),
             StartsWith("--set simulation.steps=\"20\": simulation.steps must be an integer >= 1 (control steps T), "
                        "got '20' (a quoted string"));
  // Quoted names are fine.
  CHECK(load_experiment(f.config(f.base() + "trajectory: \"A\"\nrobot: {root: 'base_link'}\n")).grid.size() == 1);
}

TEST_CASE("an invisible character in a key or value is shown", "[config][errors]") {
  Fixture f;
  const std::string bom = "\xEF\xBB\xBF";
  const std::string zwsp = "\xE2\x80\x8B";
  const std::string key = f.base() + "trajectory: A\nhuman:\n  " + bom + "scale: 2\n";
  CHECK(error_of(f.config(key)) ==
        f.file() + ":" + pos(key, bom + "scale") +
            ": unknown key 'human.<U+FEFF>scale' (it holds an invisible character, U+FEFF); did you mean 'human.scale'?");
  const std::string value = f.base() + "trajectory: A" + zwsp + "\n";
  CHECK_THAT(error_of(f.config(value)), Contains("'A<U+200B>'"));
  const std::string number = f.base() + "trajectory: A\nseed: 3" + "\xC2\xA0" + "\n";
  CHECK_THAT(error_of(f.config(number)), Contains("got 3<U+00A0>"));
}

TEST_CASE("a directory or device where a file is expected says so", "[config][errors]") {
  Fixture f;
  fs::create_directories(f.dir / "adir");
  const std::string base = f.base();
  struct Case {
    std::string yaml, key;
  };
  const std::vector<Case> cases = {
      {"trajectory: A\nrobot: {urdf: adir}\n", "robot.urdf"},
      {"  C: adir\ntrajectory: A\n", "trajectories.C"},
      {"trajectory: A\nhuman: {replay: adir}\n", "human.replay"},
      {"trajectory: A\noutput: {reference: adir}\n", "output.reference"},
  };
  for (const auto& c : cases) {
    INFO(c.yaml);
    const std::string text = base + c.yaml;
    CHECK_THAT(error_of(f.config(text)),
               StartsWith(f.file() + ":" + pos(text, "adir") + ": " + c.key + ": " + (f.dir / "adir").string() +
                          " is a directory, not a file"));
  }
  if (fs::exists("/dev/null")) {
    const std::string text = base + "trajectory: A\nhuman: {replay: /dev/null}\n";
    CHECK_THAT(error_of(f.config(text)),
               StartsWith(f.file() + ":" + pos(text, "/dev/null") + ": human.replay: /dev/null is not a regular file"));
  }
}

TEST_CASE("a key and its sweep axis on the command line: the later --set wins", "[config][set][sweep]") {
  Fixture f;
  const auto p = f.config(f.base() + "trajectory: A\n");
  const auto later_axis = load_experiment(p, {set("human.scale=4"), set("sweep.human.scale=[1,8]")});
  REQUIRE(later_axis.grid.size() == 2);
  CHECK(later_axis.grid[0].settings.human.scale == 1.0);
  CHECK(later_axis.grid[1].settings.human.scale == 8.0);
  const auto later_value = load_experiment(p, {set("sweep.human.scale=[1,8]"), set("human.scale=4")});
  REQUIRE(later_value.grid.size() == 1);
  CHECK(later_value.grid[0].settings.human.scale == 4.0);
  REQUIRE(later_value.axes.size() == 1);
  CHECK(later_value.axes[0].values == std::vector<std::string>{"4"});
  // The same through a whole sweep map.
  const auto later_map = load_experiment(p, {set("human.scale=4"), set("sweep={human.scale: [2, 3]}")});
  REQUIRE(later_map.grid.size() == 2);
  CHECK(later_map.grid[1].settings.human.scale == 3.0);
}

TEST_CASE("every ranged key accepts its edge and rejects one past it", "[config][errors]") {
  Fixture f;
  struct Case {
    std::string key, edge, past, message;  // message: the start of the range error
  };
  const std::string u64max = std::to_string(std::numeric_limits<std::uint64_t>::max());
  const std::string intmax = std::to_string(std::numeric_limits<int>::max());
  // The smallest positive number a file accepts: a subnormal is refused as an underflow.
  const std::string tiny = "2.2250738585072014e-308";
  const std::vector<Case> cases = {
      {"controller.horizon", "64", "65", "controller.horizon must be an integer between 1 and 64"},
      {"controller.horizon", "1", "0", "controller.horizon must be an integer between 1 and 64"},
      {"simulation.steps", "1", "0", "simulation.steps must be an integer >= 1"},
      {"simulation.steps", "100000000", "100000001", "simulation.steps must be an integer"},
      {"simulation.tau", tiny, "0", "simulation.tau must be a number > 0"},
      {"simulation.unreachable_error", tiny, "0", "simulation.unreachable_error must be a number > 0"},
      {"simulation.unreachable_steps", "0", "-1", "simulation.unreachable_steps must be an integer >= 0"},
      {"simulation.unreachable_steps", "100000000", "100000001", "simulation.unreachable_steps must be an integer"},
      {"robot.track_width", tiny, "0", "robot.track_width must be a number > 0"},
      {"robot.max_wheel_speed", tiny, "0", "robot.max_wheel_speed must be a number > 0"},
      {"human.scale", "0", "-5e-324", "human.scale must be a number >= 0"},
      {"human.stddev", "[0, 0, 0]", "[0, -5e-324, 0]", "human.stddev[1] must be a number >= 0"},
      {"trials", "1", "0", "trials must be an integer >= 1"},
      {"trials", intmax, std::to_string(std::numeric_limits<int>::max() + 1LL), "trials must be an integer"},
      {"seed", "0", "-1", "seed must be an unsigned 64-bit integer"},
      {"seed", u64max, "18446744073709551616", "seed must be an unsigned 64-bit integer"},
      {"controllers.a.margin", "0", "-5e-324", "controllers.a.margin must be"},
      {"controllers.a.margin", "3.2", "3.2000000000000006", "controllers.a.margin must be"},
  };
  const std::string text = f.base() + "trajectory: A\n";
  const auto p = f.config(text);
  for (const auto& c : cases) {
    INFO(c.key << " edge " << c.edge << " past " << c.past);
    std::vector<Override> extra;
    if (c.key.rfind("controllers.a.", 0) == 0) extra.push_back(set("controllers={a: {kind: ua_mpc_box}}"));
    // Steps other than the trajectories' length fail later, at the trajectory; never at the range.
    auto edge = extra;
    edge.push_back(set(c.key + "=" + c.edge));
    if (c.key == "simulation.steps" && c.edge != "1") {
      CHECK_THAT(error_of(p, edge), !Contains("must be an integer"));
    } else if (c.key == "simulation.steps" || c.key.rfind("controllers.a.margin", 0) == 0) {
      // steps 1 needs 2-row trajectories; a margin is checked against the robot at run time.
      if (c.key == "simulation.steps") {
        write_trajectory(f.dir / "traj/two.csv", 1);
        edge.push_back(set("trajectories={A: " + (f.dir / "traj/two.csv").string() + "}"));
      }
      CHECK_NOTHROW(load_experiment(p, edge));
    } else {
      CHECK_NOTHROW(load_experiment(p, edge));
    }
    auto past = extra;
    past.push_back(set(c.key + "=" + c.past));
    CHECK_THAT(error_of(p, past), StartsWith("--set " + c.key + "=" + c.past + ": " + c.message));
  }
  CHECK(load_experiment(p, {set("seed=" + u64max)}).seed == std::numeric_limits<std::uint64_t>::max());
}

// ---------------------------------------------------------------------------------------
// Online beliefs and human segments

TEST_CASE("online beliefs are read with their defaults and dumped so that they load back", "[config][online]") {
  Fixture f;
  const std::string text = f.base() + R"(trajectory: A
human:
  mu: [0.001, 0.002, 0.003]
  stddev: [0.01, 0.02, 0.03]
  segments:
    - {from_step: 5, mu: [-0.001, 0, 0]}
    - {from_step: 12, stddev: [0.02, 0.02, 0.02]}
controllers:
  plain: {kind: ua_dare, belief: online}
  model: {kind: ua_dare, belief: {online: {prior: model, forgetting: 0.95}}}
  given: {kind: ua_mpc_box, belief: {online: {prior: {mu: [0, 0, 0.01], stddev: [1, 2, 3]}, strength: 0}}}
  none: {kind: ua_dare, belief: none}
baseline: none
)";
  const auto e = load_experiment(f.config(text));
  const auto& cs = e.grid[0].settings.controllers;
  const auto& plain = belief_of(cs[0]);
  CHECK(plain.source == BeliefSpec::Source::online);
  CHECK(plain.online.prior == OnlineBeliefSpec::Prior::none);
  CHECK(plain.online.strength == 1.0);
  CHECK(plain.online.forgetting == 1.0);
  CHECK(belief_of(cs[1]).online.prior == OnlineBeliefSpec::Prior::model);
  CHECK(belief_of(cs[1]).online.forgetting == 0.95);
  const auto& given = belief_of(cs[2]).online;
  CHECK(given.prior == OnlineBeliefSpec::Prior::given);
  CHECK(given.strength == 0.0);
  CHECK(given.given.mu == Vec3(0, 0, 0.01));
  CHECK(given.given.sigma == Mat3(Vec3(1, 4, 9).asDiagonal()));
  // Segments: what one leaves out carries over from the stretch before it.
  const auto& segs = e.grid[0].settings.human.segments;
  REQUIRE(segs.size() == 2);
  CHECK(segs[0].from_step == 5);
  CHECK(segs[0].mu == Vec3(-0.001, 0, 0));
  CHECK(segs[0].sigma == Mat3(Vec3(1e-4, 4e-4, 9e-4).asDiagonal()));
  CHECK(segs[1].mu == Vec3(-0.001, 0, 0));
  CHECK(segs[1].sigma == Mat3(Vec3(4e-4, 4e-4, 4e-4).asDiagonal()));
  // human.scale multiplies every segment's covariance, not its mean.
  const auto scaled = load_experiment(f.config(text), {set("human.scale=4")});
  const auto schedule = scaled.grid[0].settings.human.schedule();
  REQUIRE(schedule.size() == 3);
  CHECK(schedule[2].sigma == 4.0 * segs[1].sigma);
  CHECK(schedule[1].mu == segs[0].mu);
  CHECK(schedule[0].from_step == 0);

  CHECK_THAT(e.resolved, Contains("    belief: online\n"));
  CHECK_THAT(e.resolved, Contains("    belief: {online: {prior: model, strength: 1, forgetting: 0.95}}\n"));
  const auto again_file = f.dir / "elsewhere/resolved.yaml";
  write_file(again_file, describe_experiment(e));
  const auto again = load_experiment(again_file);
  for (std::size_t k = 0; k < cs.size(); ++k) {
    INFO(cs[k].name);
    const auto& a = belief_of(cs[k]);
    const auto& b = belief_of(again.grid[0].settings.controllers[k]);
    CHECK(a.source == b.source);
    CHECK(a.online.prior == b.online.prior);
    CHECK(a.online.given.mu == b.online.given.mu);
    CHECK(a.online.given.sigma == b.online.given.sigma);
    CHECK(a.online.strength == b.online.strength);
    CHECK(a.online.forgetting == b.online.forgetting);
  }
  CHECK(again.grid[0].settings.human.segments == segs);
  CHECK(again.identity.fingerprint == e.identity.fingerprint);
  // The fingerprint follows the online parameters and the segments.
  // Each setting changed alone (controllers.model.belief is {online: {prior: model,
  // forgetting: 0.95}}): only its key differs, and it does.
  const auto one_change = [&](const std::string& override_text, const std::string& key) {
    INFO(override_text);
    const Experiment changed = load_experiment(f.config(text), {set(override_text)});
    CHECK(changed.identity.fingerprint != e.identity.fingerprint);
    CHECK(changed.identity.differences(e.identity) == std::vector<std::string>{key});
    return changed;
  };
  const auto belief_changed = [&](const std::string& value) {
    const Experiment c = one_change("controllers.model.belief=" + value, "controllers.model.belief");
    return belief_of(c.grid[0].settings.controllers[1]);
  };
  const BeliefSpec& model_belief = belief_of(cs[1]);
  const BeliefSpec forgets = belief_changed("{online: {prior: model, forgetting: 0.9}}");
  CHECK(forgets.online.forgetting == 0.9);
  CHECK(forgets.online.prior == model_belief.online.prior);
  CHECK(forgets.online.strength == model_belief.online.strength);
  CHECK(forgets.source == model_belief.source);
  const BeliefSpec stronger = belief_changed("{online: {prior: model, strength: 2, forgetting: 0.95}}");
  CHECK(stronger.online.strength == 2.0);
  CHECK(stronger.online.forgetting == model_belief.online.forgetting);
  CHECK(stronger.online.prior == model_belief.online.prior);
  const BeliefSpec no_prior = belief_changed("{online: {prior: none, forgetting: 0.95}}");
  CHECK(no_prior.online.prior == OnlineBeliefSpec::Prior::none);
  CHECK(no_prior.online.forgetting == model_belief.online.forgetting);
  CHECK(no_prior.online.strength == model_belief.online.strength);
  // The given prior's mean and covariance (controllers.given), each alone.
  one_change("controllers.given.belief={online: {prior: {mu: [0, 0, 0.02], stddev: [1, 2, 3]}, strength: 0}}",
             "controllers.given.belief");
  one_change("controllers.given.belief={online: {prior: {mu: [0, 0, 0.01], stddev: [1, 2, 4]}, strength: 0}}",
             "controllers.given.belief");
  // One segment's start alone (both segments kept, their values as written).
  one_change("human.segments=[{from_step: 6, mu: [-0.001, 0, 0]}, {from_step: 12, stddev: [0.02, 0.02, 0.02]}]",
             "human.segments");
  // No segments: the dump has no segments line, as before they existed.
  CHECK_THAT(load_experiment(f.config(text), {set("human.segments=null")}).resolved, !Contains("segments"));
}

TEST_CASE("online beliefs and segments errors name the place, the key and what is accepted", "[config][online][errors]") {
  Fixture f;
  const auto check = [&](const std::string& yaml, const std::string& needle, const std::string& message) {
    const std::string text = f.base() + "trajectory: A\n" + yaml;
    INFO(yaml);
    CHECK(error_of(f.config(text)) == f.file() + ":" + pos(text, needle, f.base().size()) + ": " + message);
  };
  const std::string c = "controllers: {n: {kind: ua_dare, belief: none}, a: {kind: ua_dare, belief: ";
  const std::string end = "}}\nbaseline: n\n";
  check(c + "onlin" + end, "onlin", "controllers.a.belief must be model, none, online, {mu: [3 numbers], stddev: [3 numbers >= 0]}, "
        "{mu: [3 numbers], covariance: a 3x3 list of lists} (mu defaults to zero) or {online: {prior: model | none | {mu, "
        "stddev | covariance}, strength: a number >= 0, forgetting: a number in (0, 1]}}, got onlin; did you mean 'online'?");
  check(c + "{online: {forgetting: 0}}" + end, "0}",
        "controllers.a.belief.online.forgetting must be a number in (0, 1] (lambda: 1 keeps every observation, smaller "
        "forgets faster), got 0");
  check(c + "{online: {forgetting: 1.01}}" + end, "1.01",
        "controllers.a.belief.online.forgetting must be a number in (0, 1] (lambda: 1 keeps every observation, smaller "
        "forgets faster), got 1.01");
  check(c + "{online: {strength: -1}}" + end, "-1",
        "controllers.a.belief.online.strength must be a number >= 0 (the prior's weight in observations), got -1");
  check(c + "{online: {prior: modle}}" + end, "modle",
        "controllers.a.belief.online.prior must be model, none, {mu: [3 numbers], stddev: [3 numbers >= 0]} or {mu: [3 "
        "numbers], covariance: a 3x3 list of lists} (mu defaults to zero), got modle; did you mean 'model'?");
  check(c + "{online: {prio: model}}" + end, "prio",
        "unknown key 'controllers.a.belief.online.prio'; did you mean 'controllers.a.belief.online.prior'? (keys of an "
        "online belief: prior, strength, forgetting)");
  check(c + "{online: {prior: {mu: [0, 0, 0], stddev: [1, -1, 1]}}}" + end, "-1",
        "controllers.a.belief.online.prior.stddev[1] must be a number >= 0, got -1");
  check(c + "{online: 3}" + end, "3}", "controllers.a.belief.online must be a map {prior: ..., strength: ..., forgetting: "
        "...} (each may be left out), got 3");
  check(c + "{mu: [0, 0, 0], online: {}}" + end, "mu",
        "unknown key 'controllers.a.belief.mu' (keys of an online belief (online alone): online)");

  check("human:\n  segments: [{from_step: 0, mu: [0, 0, 0]}]\n", "0,",
        "human.segments[0].from_step must be an integer in [1, 20] (simulation.steps; steps before the first segment use "
        "human.mu and human.stddev/covariance), got 0");
  check("human:\n  segments: [{from_step: 21, mu: [0, 0, 0]}]\n", "21",
        "human.segments[0].from_step must be an integer in [1, 20] (simulation.steps; steps before the first segment use "
        "human.mu and human.stddev/covariance), got 21");
  check("human:\n  segments: [{from_step: 9, mu: [0, 0, 0]}, {from_step: 9, mu: [1, 0, 0]}]\n", "9, mu: [1",
        "human.segments[1].from_step must be greater than the segment before it (9), got 9");
  check("human:\n  segments: [{from_step: 9, mus: [0, 0, 0]}]\n", "mus",
        "unknown key 'human.segments[0].mus'; did you mean 'human.segments[0].mu'? (keys of a segment: from_step, mu, "
        "stddev, covariance)");
  check("human:\n  segments: [{mu: [0, 0, 0]}]\n", "{mu",
        "human.segments[0].from_step is required: the first step of the segment, an integer in [1, 20]");
  check("human:\n  segments: [{from_step: 3}]\n", "{from",
        "human.segments[0] must change something: give human.segments[0].mu, human.segments[0].stddev or "
        "human.segments[0].covariance");
  check("human:\n  segments: [{from_step: 3, mu: [0, 0]}]\n", "[0, 0]",
        "human.segments[0].mu must be a list of 3 numbers, got [0, 0]");
  check("human:\n  segments: [{from_step: 3, stddev: [1, 1, 1], covariance: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}]\n", "[[",
        "give either human.segments[0].stddev or human.segments[0].covariance, not both");
  check("human:\n  segments: [{from_step: 3, covariance: [[1, 2, 0], [2, 1, 0], [0, 0, 1]]}]\n", "[[",
        "human.segments[0].covariance: Sigma must be symmetric positive semidefinite, but its smallest eigenvalue is -1 "
        "(largest 3)");
  check("human:\n  segments: {from_step: 3}\n", "{from",
        "human.segments must be a list of {from_step: an integer in [1, simulation.steps], mu: [3 numbers], stddev: [3 "
        "numbers >= 0] | covariance: a 3x3 list of lists}, from_step strictly increasing; what a segment leaves out "
        "carries over from the stretch before it, got {from_step: 3}");
  write_replay(f.dir / "h.csv", Fixture::T);
  check("human:\n  replay: h.csv\n  segments: [{from_step: 3, mu: [0, 0, 0]}]\n", "[{",
        "human.segments cannot be combined with human.replay (at " + f.file() + ":" +
            pos(f.base() + "trajectory: A\nhuman:\n  replay: h.csv\n", "h.csv", f.base().size()) +
            "): a replayed human has no law to change");
}

// ---------------------------------------------------------------------------------------
// The experiment's identity (the shard fingerprint) covers every key

namespace {

const std::uint64_t* digest_of(const Experiment& e, const std::string& key) {
  for (const auto& [k, d] : e.identity.keys)
    if (k == key) return &d;
  return nullptr;
}

// Another valid value of a controller parameter, from its declaration alone.
std::string other_value(const ParamSpec& p) {
  return std::visit(
      [&](const auto& v) -> std::string {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, double>) {
          for (double x : {v + 1, v / 2, (v + p.max) / 2, (p.min + v) / 2, p.min, p.max})
            if (std::isfinite(x) && x >= p.min && x <= p.max && x != v) return fmt::format("{}", x);
          FAIL("no other value of " << p.name);
        } else if constexpr (std::is_same_v<T, long long>) {
          return std::to_string(static_cast<double>(v + 1) <= p.max ? v + 1 : v - 1);
        } else if constexpr (std::is_same_v<T, bool>) {
          return v ? "false" : "true";
        } else if constexpr (std::is_same_v<T, std::string>) {
          for (const auto& c : p.choices)
            if (c != v) return c;
          FAIL("no other choice of " << p.name);
        } else {
          return v.source == BeliefSpec::Source::model ? "none" : "model";
        }
        return {};
      },
      p.fallback);
}

}  // namespace

TEST_CASE("every key of the schema and every controller parameter moves the experiment's fingerprint", "[config][identity]") {
  Fixture f;
  const auto urdf = f.dir / "robot2.urdf";  // fetch.urdf, other bytes
  write_file(urdf, read_file(data_file("fetch.urdf")) + "\n<!-- another file -->\n");
  const auto mujoco_model = f.dir / "robot2.xml";  // fetch_mujoco.xml, other bytes
  write_file(mujoco_model, read_file(data_file("fetch_mujoco.xml")) + "\n<!-- another file -->\n");
  write_replay(f.dir / "h.csv", Fixture::T);
  write_file(f.dir / "ref.csv", "trajectory,Q,q,bhu,nbhu\nA,10000,1,1,2\n");
  const auto at = [&](const std::string& rel) { return (f.dir / rel).string(); };
  const auto cfg = f.config(f.base() + "trajectory: A\n");

  // Per key of the schema: --set overrides that give it another valid value. A key added
  // to the schema fails this test until it has a line here (or in `exempt`).
  const std::map<std::string, std::vector<std::string>> alternatives = {
      // Other bytes are another robot, of no preset: the Fetch's values named by robot.preset.
      {"robot.urdf", {"robot.urdf=" + urdf.string(), "robot.preset=fetch"}},
      {"robot.root", {"robot.root=torso_lift_link", "robot.locked={}"}},
      {"robot.tip", {"robot.tip=wrist_roll_link"}},
      {"robot.locked", {"robot.locked={torso_lift_joint: 0.1}"}},
      {"robot.base_model", {"robot.base_model=unicycle"}},
      {"robot.track_width", {"robot.track_width=0.4"}},
      {"robot.limits", {"robot.limits=ignore"}},
      {"robot.max_wheel_speed", {"robot.max_wheel_speed=0.5"}},
      {"robot.initial.heading", {"robot.initial.heading=0.1"}},
      {"robot.initial.base", {"robot.initial.base=[0.1, 0.2]"}},
      {"robot.initial.joints", {"robot.initial.joints=[0.1, 0.3, 0, 0.7, 0, -1, 0]"}},
      {"robot.plant", {"robot.plant=mujoco"}},
      {"robot.mujoco.model", {"robot.plant=mujoco", "robot.mujoco.model=" + mujoco_model.string()}},
      {"robot.mujoco.timestep", {"robot.plant=mujoco", "robot.mujoco.timestep=0.001"}},
      {"robot.mujoco.servo_gain", {"robot.plant=mujoco", "robot.mujoco.servo_gain=4"}},
      {"robot.mujoco.gravity", {"robot.plant=mujoco", "robot.mujoco.gravity=false"}},
      {"robot.mujoco.coupling", {"robot.plant=mujoco", "robot.mujoco.coupling=spring"}},
      {"robot.mujoco.stiffness", {"robot.plant=mujoco", "robot.mujoco.coupling=spring", "robot.mujoco.stiffness=100"}},
      {"robot.mujoco.damping", {"robot.plant=mujoco", "robot.mujoco.coupling=spring", "robot.mujoco.damping=10"}},
      {"simulation.steps", {"simulation.steps=19", "trajectories={A: " + at("traj/short.csv") + "}"}},
      {"simulation.tau", {"simulation.tau=0.05"}},
      {"simulation.unreachable_error", {"simulation.unreachable_error=0.2"}},
      {"simulation.unreachable_steps", {"simulation.unreachable_steps=5"}},
      {"controller.horizon", {"controller.horizon=3"}},
      {"controller.Q", {"controller.Q=5000"}},
      {"controller.R", {"controller.R=2"}},
      {"controllers", {"controllers={a: {kind: ua_dare}, nbhu: {kind: ua_dare, belief: none}}", "baseline=nbhu"}},
      {"baseline", {"baseline=bhu"}},
      {"human.process", {"human.process=offset"}},
      {"human.mu", {"human.mu=[0.001, 0, 0]"}},
      {"human.stddev", {"human.stddev=[0.01, 0.02, 0.03]"}},
      {"human.covariance", {"human.covariance=[[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-4]]"}},
      {"human.scale", {"human.scale=2"}},
      {"human.segments", {"human.segments=[{from_step: 5, mu: [0.001, 0, 0]}]"}},
      {"human.replay", {"human.replay=" + at("h.csv")}},
      {"human.draws", {"human.draws=independent"}},
      {"trajectories", {"trajectories={A: " + at("traj/B.csv") + "}"}},
      {"trajectory", {"trajectory=B"}},
      {"seed", {"seed=2"}},
      {"trials", {"trials=3"}},
      {"sweep", {"sweep={human.scale: [1, 2]}"}},
      {"output.per_step", {"output.per_step=true"}},
      {"output.trials", {"output.trials=true"}},
      {"output.reference", {"output.reference=" + at("ref.csv")}},
  };
  // Keys that cannot change what a run computes or writes, and why.
  const std::map<std::string, std::string> exempt = {
      {"output.directory", "where the files go: shards share OUT through --out paths that may differ"},
      {"robot.preset", "the robot's defaults: what they decide is in the identity through the keys they fill"},
  };

  // Keys in the identity with one accepted value today: nothing to change them to yet
  // (none at present; a key of one value goes here rather than in `alternatives`).
  const std::set<std::string> one_value = {};

  const Experiment base = load_experiment(cfg);
  for (const auto& k : config::all_keys()) {
    const std::string key(k.path);
    INFO("key " << key);
    if (k.kind == config::KeyKind::section) continue;
    if (one_value.count(key)) {
      CHECK(k.in_identity);
      CHECK(digest_of(base, key) != nullptr);
      continue;
    }
    if (exempt.count(key)) {
      CHECK_FALSE(k.in_identity);
      CHECK(digest_of(base, key) == nullptr);
      continue;
    }
    CHECK(k.in_identity);
    // A new key of the schema: give it another value in `alternatives` above.
    REQUIRE(alternatives.count(key) == 1);
    REQUIRE(digest_of(base, key) != nullptr);
  }
  for (const auto& [key, sets] : alternatives) {
    INFO("key " << key << " set by " << sets.front());
    REQUIRE(config::find_key(key) != nullptr);  // no line for a key the schema dropped
    std::vector<Override> overrides;
    for (const auto& t : sets) overrides.push_back(set(t));
    const Experiment changed = load_experiment(cfg, overrides);
    CHECK(changed.identity.fingerprint != base.identity.fingerprint);
    REQUIRE(digest_of(changed, key) != nullptr);
    CHECK(*digest_of(changed, key) != *digest_of(base, key));
    CHECK(changed.identity.differences(base.identity) != std::vector<std::string>{});
  }
  // The exempt keys: another value, the same identity.
  CHECK(load_experiment(cfg, {set("output.directory=" + at("elsewhere"))}).identity.fingerprint ==
        base.identity.fingerprint);
  // Files count by their contents: the same bytes elsewhere are the same experiment.
  write_file(f.dir / "copy/A.csv", read_file(f.dir / "traj/A.csv"));
  CHECK(load_experiment(cfg, {set("trajectories={A: " + at("copy/A.csv") + "}")}).identity.fingerprint ==
        base.identity.fingerprint);

  // Every parameter of every kind, in a controller of that kind.
  for (const auto& kind : controller_kinds()) {
    const auto kcfg = f.config(f.base() + "trajectory: A\ncontrollers: {c: {kind: " + kind.kind + "}}\n",
                               "kind_" + kind.kind + ".yaml");
    const Experiment kbase = load_experiment(kcfg);
    REQUIRE(digest_of(kbase, "controllers.c.kind") != nullptr);
    for (const auto& p : kind.params) {
      const std::string key = "controllers.c." + p.name;
      const std::string value = other_value(p);
      INFO("kind " << kind.kind << ", " << key << "=" << value);
      const Experiment changed = load_experiment(kcfg, {set(key + "=" + value)});
      CHECK(changed.identity.fingerprint != kbase.identity.fingerprint);
      REQUIRE(digest_of(kbase, key) != nullptr);
      REQUIRE(digest_of(changed, key) != nullptr);
      CHECK(*digest_of(changed, key) != *digest_of(kbase, key));
    }
  }
}

TEST_CASE("an axis of another length differs in that axis and the sweep alone", "[config][identity]") {
  Fixture f;
  const auto cfg = f.config(f.base() + "trajectory: A\nsweep: {human.scale: [1, 2, 4], controller.R: [1, 2]}\n");
  const Experiment base = load_experiment(cfg);
  REQUIRE(base.grid.size() == 6);
  const auto differ = [&](const std::string& sweep) {
    return load_experiment(cfg, {set("sweep=" + sweep)}).identity.differences(base.identity);
  };
  // q loses a value (6 points become 4): every other key has its one value at every point.
  CHECK(differ("{human.scale: [1, 2], controller.R: [1, 2]}") == std::vector<std::string>{"human.scale", "sweep"});
  CHECK(differ("{human.scale: [1, 2, 4], controller.R: [1, 2, 3]}") == std::vector<std::string>{"controller.R", "sweep"});
  // The same values in another order: the same keys differ, and no other.
  CHECK(differ("{human.scale: [4, 2, 1], controller.R: [1, 2]}") == std::vector<std::string>{"human.scale", "sweep"});
  // No sweep at all against the grid.
  const auto one = load_experiment(cfg, {set("sweep=null")}).identity.differences(base.identity);
  CHECK(one == std::vector<std::string>{"controller.R", "human.scale", "sweep"});
  CHECK(std::find(one.begin(), one.end(), "seed") == one.end());
  // The same grid is the same identity.
  CHECK(load_experiment(cfg).identity.fingerprint == base.identity.fingerprint);
}

TEST_CASE("the files a MuJoCo model includes or names are in the experiment's identity, each by its bytes",
          "[config][identity][mujoco]") {
  Fixture f;
  // fetch_mujoco.xml split in three: the actuators in sub/actuators.xml, which includes
  // size.xml (named, as MuJoCo 2.2 resolves every include, from the model's directory).
  const std::string model = read_file(data_file("fetch_mujoco.xml"));
  const auto at = model.find("  <actuator>"), end = model.find("</actuator>") + std::string("</actuator>").size();
  REQUIRE(at != std::string::npos);
  write_file(f.dir / "m/model.xml", model.substr(0, at) + "  <include file=\"sub/actuators.xml\"/>\n" +
                                        model.substr(end));
  const auto actuators = f.dir / "m/sub/actuators.xml";
  write_file(actuators, "<mujoco>\n" + model.substr(at, end - at) + "\n<include file=\"size.xml\"/>\n</mujoco>\n");
  const auto size = f.dir / "m/size.xml";
  write_file(size, "<mujoco><size nuser_geom=\"0\"/><!-- a --></mujoco>\n");
  const auto cfg = f.config(f.base() + "trajectory: A\nrobot: {plant: mujoco, mujoco: {model: m/model.xml}}\n");
  const Experiment base = load_experiment(cfg);
  REQUIRE(digest_of(base, "robot.mujoco.model[sub/actuators.xml]") != nullptr);
  REQUIRE(digest_of(base, "robot.mujoco.model[size.xml]") != nullptr);
  // One byte of an included file, at any depth, is another experiment, and the key names it.
  const std::string size_text = read_file(size);
  write_file(size, "<mujoco><size nuser_geom=\"0\"/><!-- b --></mujoco>\n");
  CHECK(load_experiment(cfg).identity.differences(base.identity) ==
        std::vector<std::string>{"robot.mujoco.model[size.xml]"});
  write_file(size, size_text);
  const std::string actuators_text = read_file(actuators);
  write_file(actuators, actuators_text + " ");
  CHECK(load_experiment(cfg).identity.differences(base.identity) ==
        std::vector<std::string>{"robot.mujoco.model[sub/actuators.xml]"});
  write_file(actuators, actuators_text);
  CHECK(load_experiment(cfg).identity.fingerprint == base.identity.fingerprint);
  // The model elsewhere, with the same bytes in every file: the same experiment.
  fs::copy(f.dir / "m", f.dir / "copy", fs::copy_options::recursive);
  CHECK(load_experiment(cfg, {set("robot.mujoco.model=" + (f.dir / "copy/model.xml").string())}).identity.fingerprint ==
        base.identity.fingerprint);
  // The model's own bytes, with the mujoco plant on both sides.
  write_file(f.dir / "other.xml", model + "<!-- another file -->\n");
  const Experiment other = load_experiment(cfg, {set("robot.mujoco.model=" + (f.dir / "other.xml").string())});
  CHECK(*digest_of(other, "robot.mujoco.model") != *digest_of(base, "robot.mujoco.model"));
}

TEST_CASE("mujoco_model_files lists includes and assets as MuJoCo resolves them, each once", "[mujoco]") {
  TempDir dir;
  // A cycle: a.xml includes b.xml, which includes a.xml and the model itself.
  write_file(dir / "model.xml",
             "<mujoco><compiler meshdir=\"meshes\" texturedir=\"/abs/textures\"/><include file=\"inc/a.xml\"/>\n"
             "<asset><mesh file=\"arm.stl\"/><mesh name=\"inline\" vertex=\"0 0 0\"/><hfield file=\"/abs/h.png\"/>"
             "<texture file=\"t.png\" fileup=\"up.png\"/></asset></mujoco>\n");
  write_file(dir / "inc/a.xml", "<mujoco><include file=\"b.xml\"/><asset><skin file=\"../s.skn\"/></asset></mujoco>\n");
  write_file(dir / "b.xml", "<mujoco><include file=\"inc/a.xml\"/><include file=\"model.xml\"/></mujoco>\n");
  const auto files = mujoco_model_files(dir / "model.xml");
  std::vector<std::string> names;
  for (const auto& m : files) names.push_back(m.name);
  // The includes as met, then the assets (once the compiler's directories are known);
  // named relative to the model's directory, or by their absolute path outside it.
  CHECK(names == std::vector<std::string>{"inc/a.xml", "b.xml", "s.skn", "meshes/arm.stl", "/abs/h.png",
                                          "/abs/textures/t.png", "/abs/textures/up.png"});
  REQUIRE(files.size() == 7);
  CHECK(files[0].path == dir.path() / "inc/a.xml");
  CHECK(files[2].path == dir.path() / "meshes/../s.skn");
  CHECK(files[3].path == dir.path() / "meshes/arm.stl");
  CHECK(files[4].path == fs::path("/abs/h.png"));
  CHECK(files[6].path == fs::path("/abs/textures/up.png"));
  // A later compiler element sets the directory; strippath drops the file's own directories.
  write_file(dir / "late.xml",
             "<mujoco><asset><mesh file=\"x/arm.stl\"/></asset><compiler meshdir=\"m1\"/>"
             "<compiler meshdir=\"m2\" strippath=\"true\"/></mujoco>\n");
  const auto late = mujoco_model_files(dir / "late.xml");
  REQUIRE(late.size() == 1);
  CHECK(late[0].path == dir.path() / "m2/arm.stl");
  // A model that is not XML lists nothing.
  write_file(dir / "bad.xml", "<mujoco><asset>");
  CHECK(mujoco_model_files(dir / "bad.xml").empty());
}

TEST_CASE("docs/config.md documents every key of the schema and every parameter of every kind", "[config][docs]") {
  const std::string doc = read_file(fs::path(UAMPC_SOURCE_DIR) / "docs/config.md");
  const auto row = [](const std::string& text, const std::string& key) {
    return text.find("\n| `" + key + "` |") != std::string::npos;
  };
  for (const auto& k : config::all_keys()) {
    if (k.kind == config::KeyKind::section) continue;
    INFO("key " << k.path);
    // A row of its section's table, or a section of its own (sweep).
    CHECK((row(doc, std::string(k.path)) || doc.find("\n## `" + std::string(k.path) + "`\n") != std::string::npos));
  }
  for (const auto& kind : controller_kinds()) {
    INFO("kind " << kind.kind);
    const std::string head = "\n### kind `" + kind.kind + "`\n";
    const auto at = doc.find(head);
    REQUIRE(at != std::string::npos);
    const auto end = doc.find("\n### ", at + head.size());
    const std::string section = doc.substr(at, end == std::string::npos ? std::string::npos : end - at);
    for (const auto& p : kind.params) {
      INFO("parameter " << p.name);
      // A grouped parameter (pose.every) has its own row, or its group's (pose).
      CHECK((row(section, p.name) || row(section, p.name.substr(0, p.name.find('.')))));
    }
  }
}
