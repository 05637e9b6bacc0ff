// Trajectory files (strict reading, lossless writing) and the shipped trajectories
// A, B, C: where they start, how fast and how smoothly they move, and that
// `uampc trajectories` regenerates them byte for byte.
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include "error.hpp"
#include "experiment/experiment.hpp"
#include "robot/robot.hpp"
#include "test_files.hpp"
#include "world/trajectory.hpp"
#include "world/trajectory_shapes.hpp"

namespace fs = std::filesystem;
using namespace uampc;

namespace {

fs::path fresh_dir(const std::string& tag) { return testing::fresh_dir("traj_" + tag); }
using testing::read_text;
using testing::write_text;

const fs::path kShipped = fs::path(UAMPC_SOURCE_DIR) / "data" / "trajectories";

Vec6 initial_pose() {
  RobotSpec spec;
  spec.urdf = fs::path(UAMPC_SOURCE_DIR) / "data" / "fetch.urdf";
  return Robot::load(spec).pose(default_initial_state());
}

// Finite differences of the position: velocity, acceleration, jerk (per tau^k).
double max_difference(const Trajectory& tr, int order, double tau) {
  std::vector<Vec3> d;
  for (const auto& r : tr.poses) d.push_back(r.head<3>());
  for (int k = 0; k < order; ++k) {
    for (std::size_t i = 0; i + 1 < d.size(); ++i) d[i] = (d[i + 1] - d[i]) / tau;
    d.pop_back();
  }
  double m = 0.0;
  for (const auto& v : d) m = std::max(m, v.norm());
  return m;
}

}  // namespace

TEST_CASE("a trajectory file reads back bit for bit", "[trajectory]") {
  Trajectory tr;
  tr.name = "x";
  for (int t = 0; t <= 50; ++t) {
    Vec6 r;
    r << 0.945 + 0.01 * t, std::sin(0.1 * t) / 3.0, 0.839 - 1e-17 * t, -0.0, 5e-324 * t,
        M_PI * t / 7.0;
    tr.poses.push_back(r);
  }
  tr.poses[3](0) = 0.1 + 0.2;
  tr.poses[4](1) = -1.7976931348623157e308;
  const fs::path dir = fresh_dir("roundtrip");
  write_text(dir / "x.csv", format_trajectory(tr));
  const Trajectory back = read_trajectory(dir / "x.csv", "x");
  CHECK(back.name == "x");
  REQUIRE(back.poses.size() == tr.poses.size());
  CHECK(back.steps() == 50);
  CHECK(std::memcmp(back.poses.data(), tr.poses.data(), tr.poses.size() * sizeof(Vec6)) == 0);
  CHECK(format_trajectory(back) == format_trajectory(tr));
  CHECK(read_text(dir / "x.csv").rfind("t,x,y,z,roll,pitch,yaw\n0,0.945,0,0.839,-0,0,0\n", 0) ==
        0);
  // The last sample is held beyond the end.
  CHECK(back.at(60) == back.poses.back());
  CHECK(back.at(7) == back.poses[7]);
  fs::remove_all(dir);
}

TEST_CASE("Windows line endings and spaces around fields are accepted", "[trajectory]") {
  const fs::path dir = fresh_dir("crlf");
  write_text(dir / "c.csv", "t,x,y,z,roll,pitch,yaw\r\n0, 1.5,2,3,0,0,0\r\n1,+1.5e0,2,3,0,0,-0.25\r\n");
  const Trajectory tr = read_trajectory(dir / "c.csv", "c");
  REQUIRE(tr.poses.size() == 2);
  CHECK(tr.poses[0](0) == 1.5);
  CHECK(tr.poses[1](0) == 1.5);
  CHECK(tr.poses[1](5) == -0.25);
  fs::remove_all(dir);
}

TEST_CASE("a malformed trajectory file is an error naming file and line", "[trajectory]") {
  const fs::path dir = fresh_dir("bad");
  const fs::path file = dir / "bad.csv";
  const std::string f = file.string();
  const std::string header = "t,x,y,z,roll,pitch,yaw\n";
  auto error_of = [&](const std::string& text) -> std::string {
    write_text(file, text);
    try {
      read_trajectory(file, "bad");
    } catch (const Error& e) {
      CHECK(e.exit_status() == 2);
      return e.what();
    }
    return "no error";
  };
  CHECK(error_of("t,x,y,z,yaw,pitch,roll\n0,0,0,0,0,0,0\n") ==
        f + ":1: expected the trajectory header 't,x,y,z,roll,pitch,yaw', got "
            "'t,x,y,z,yaw,pitch,roll'");
  CHECK(error_of("") == f + ":1: empty file, expected the trajectory header 't,x,y,z,roll,pitch,yaw'");
  CHECK(error_of(header) == f + ":1: no data rows after the header");
  CHECK(error_of(header + "0,0,0,0,0,0,0\n1,0,0,0,0,0\n") ==
        f + ":3: expected 7 fields (t,x,y,z,roll,pitch,yaw), got 6");
  CHECK(error_of(header + "0,0,0,0,0,0,0,0\n") ==
        f + ":2: expected 7 fields (t,x,y,z,roll,pitch,yaw), got 8");
  CHECK(error_of(header + "0,0,0,0.5m,0,0,0\n") == f + ":2: z must be a number, got '0.5m'");
  CHECK(error_of(header + "0,0,,0,0,0,0\n") == f + ":2: y must be a number, got ''");
  CHECK(error_of(header + "0,0,0,0,nan,0,0\n") == f + ":2: roll must be finite, got 'nan'");
  CHECK(error_of(header + "0,0,0,0,0,-inf,0\n") == f + ":2: pitch must be finite, got '-inf'");
  CHECK(error_of(header + "0,1e999,0,0,0,0,0\n") == f + ":2: x must be finite, got '1e999'");
  CHECK(error_of(header + "0,1e-999,0,0,0,0,0\n") == "no error");
  CHECK(error_of(header + "1,0,0,0,0,0,0\n") ==
        f + ":2: t must be 0 (rows are numbered 0, 1, 2, ...), got '1'");
  CHECK(error_of(header + "0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n1,0,0,0,0,0,0\n") ==
        f + ":4: t must be 2 (rows are numbered 0, 1, 2, ...), got '1'");
  CHECK(error_of(header + "0,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n") ==
        f + ":3: t must be 1 (rows are numbered 0, 1, 2, ...), got '0.5'");
  CHECK(error_of(header + "0,0,0,0,0,0,0\n\n1,0,0,0,0,0,0\n") == f + ":3: empty line");
  CHECK_THROWS_WITH(read_trajectory(dir / "nowhere.csv", "n"),
                    (dir / "nowhere.csv").string() + ": cannot open trajectory file");
  fs::remove_all(dir);
}

TEST_CASE("the minimum-jerk time law starts and ends at rest", "[trajectory][shapes]") {
  CHECK(minimum_jerk(-1.0, 0.0, 10.0) == 0.0);
  CHECK(minimum_jerk(0.0, 0.0, 10.0) == 0.0);
  CHECK(minimum_jerk(5.0, 0.0, 10.0) == 0.5);
  CHECK(minimum_jerk(10.0, 0.0, 10.0) == 1.0);
  CHECK(minimum_jerk(11.0, 0.0, 10.0) == 1.0);
  // Velocity and acceleration vanish at both ends (one-sided differences, O(h^2), O(h)).
  const double h = 1e-4;
  for (double t : {0.0, 10.0 - 2 * h}) {
    const double v = (minimum_jerk(t + 2 * h, 0, 10) - minimum_jerk(t, 0, 10)) / (2 * h);
    CHECK(std::abs(v) < 1e-6);
  }
  double prev = 0.0;
  for (int i = 1; i <= 100; ++i) {
    const double s = minimum_jerk(0.1 * i, 0.0, 10.0);
    CHECK(s >= prev);
    prev = s;
  }
  CHECK_THROWS_WITH(shipped_trajectory("D", Vec6::Zero()), Catch::Contains("'D'"));
}

TEST_CASE("the shipped trajectories start at the initial tip pose and keep the board level",
          "[trajectory][shipped]") {
  const Vec6 start = initial_pose();
  for (const std::string& name : shipped_trajectory_names()) {
    INFO("trajectory " << name);
    const Trajectory tr = read_trajectory(kShipped / (name + ".csv"), name);
    REQUIRE(tr.poses.size() == static_cast<std::size_t>(kShippedSteps) + 1);
    CHECK((tr.poses[0] - start).cwiseAbs().maxCoeff() < 1e-12);
    for (const Vec6& r : tr.poses) {
      CHECK(r(3) == 0.0);
      CHECK(r(4) == 0.0);
      CHECK(r(5) == 0.0);
    }
    // The library's definition is what the files hold.
    CHECK(format_trajectory(tr) == format_trajectory(shipped_trajectory(name, start)));
  }
}

TEST_CASE("the shipped trajectories move smoothly at walking-with-a-board speeds",
          "[trajectory][shipped]") {
  const double tau = kShippedTau;
  for (const std::string& name : shipped_trajectory_names()) {
    INFO("trajectory " << name);
    const Trajectory tr = read_trajectory(kShipped / (name + ".csv"), name);
    const double speed = max_difference(tr, 1, tau);
    const double accel = max_difference(tr, 2, tau);
    const double jerk = max_difference(tr, 3, tau);
    INFO("peak speed " << speed << " m/s, acceleration " << accel << " m/s^2, jerk " << jerk
                       << " m/s^3");
    CHECK(speed > 0.1);
    CHECK(speed <= 0.3);
    CHECK(accel <= 0.05);
    // C2: a jump in acceleration would show as a jerk of the jump over tau.
    CHECK(jerk <= 0.05);
    // Starts and ends at rest.
    CHECK((tr.poses[1] - tr.poses[0]).head<3>().norm() / tau < 1e-3);
    CHECK((tr.poses[kShippedSteps] - tr.poses[kShippedSteps - 1]).head<3>().norm() / tau < 1e-3);
    // Reachable with the human's mean upward drift of 400 mu_z = 0.84 m: with the
    // gripper level and the torso down the tip rises to at most 0.786 m (shoulder lift
    // height) + 0.352 m (upper arm) + 0.3215 m (forearm) = 1.46 m, less with the
    // shoulder-lift limit of -1.221 rad (sin = -0.939): 1.438 m.
    for (const Vec6& r : tr.poses) CHECK(r(2) + 0.84 < 1.438);
  }
}

TEST_CASE("A transports straight, B turns, C changes height", "[trajectory][shipped]") {
  auto load = [](const std::string& n) { return read_trajectory(kShipped / (n + ".csv"), n); };
  const Trajectory a = load("A"), b = load("B"), c = load("C");
  const Vec6 a_move = a.poses.back() - a.poses.front();
  CHECK(a_move(0) >= 3.0);
  CHECK(a_move(0) <= 4.0);
  for (const Vec6& r : a.poses) {
    CHECK(r(1) == a.poses[0](1));
    CHECK(r(2) == a.poses[0](2));
  }

  const Vec6 b_move = b.poses.back() - b.poses.front();
  CHECK(b_move(0) >= 2.0);
  CHECK(b_move(1) >= 1.5);
  CHECK(b.poses.back()(2) == b.poses[0](2));
  // The direction of travel sweeps from +x to +y.
  const Vec3 first = (b.poses[20] - b.poses[0]).head<3>().normalized();
  const Vec3 last = (b.poses[400] - b.poses[380]).head<3>().normalized();
  CHECK(first(0) > 0.99);
  CHECK(last(1) > 0.99);

  const Vec6 c_move = c.poses.back() - c.poses.front();
  CHECK(c_move(0) >= 2.0);
  CHECK(c_move(2) <= -0.2);
  CHECK(c_move(2) >= -0.3);
}

TEST_CASE("uampc trajectories reproduces the shipped files byte for byte",
          "[trajectory][shipped][cli]") {
  const fs::path dir = fresh_dir("regen");
  const std::string cmd =
      fmt::format("'{}' trajectories --out '{}' > /dev/null", UAMPC_BINARY, dir.string());
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  for (const std::string& name : shipped_trajectory_names()) {
    INFO("trajectory " << name);
    const std::string shipped = read_text(kShipped / (name + ".csv"));
    REQUIRE(!shipped.empty());
    CHECK(read_text(dir / (name + ".csv")) == shipped);
  }
  // No temporary files left behind.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  CHECK(entries == 3);
  fs::remove_all(dir);
}

TEST_CASE("a placed shape: scaled, turned with the start heading, the start's orientation held",
          "[trajectory][placed]") {
  Vec6 start;
  start << 0.4, -0.2, 0.6, 0.1, 1.2, -0.3;
  ShapePlacement p;
  p.shape = "B";
  p.scale = 0.1;
  p.heading = 0.5;
  p.start = start;
  const Trajectory placed = placed_trajectory(p, "reach", 40, 0.1);
  const Trajectory shipped = shipped_trajectory("B", Vec6::Zero(), 40, 0.1);  // the displacement alone
  REQUIRE(placed.poses.size() == shipped.poses.size());
  const double c = std::cos(0.5), s = std::sin(0.5);
  for (std::size_t k = 0; k < placed.poses.size(); ++k) {
    const Vec3 d = 0.1 * shipped.poses[k].head<3>();
    const Vec3 want(start(0) + c * d(0) - s * d(1), start(1) + s * d(0) + c * d(1), start(2) + d(2));
    CHECK((placed.poses[k].head<3>() - want).cwiseAbs().maxCoeff() < 1e-15);
    CHECK(placed.poses[k].tail<3>() == start.tail<3>());
  }
  // level: the orientation of the shipped files; scale 1 and heading 0: their positions.
  p.hold_orientation = false;
  p.scale = 1.0;
  p.heading = 0.0;
  for (const std::string& name : shipped_trajectory_names()) {
    p.shape = name;
    CHECK(format_trajectory(placed_trajectory(p, name, kShippedSteps, kShippedTau)) ==
          format_trajectory(shipped_trajectory(name, start)));
  }
  p.scale = 0.0;
  CHECK_THROWS_WITH(placed_trajectory(p, "x", 10, 0.1), Catch::Contains("scale must be > 0"));
}

TEST_CASE("uampc trajectories places the shapes for another robot from its chain options",
          "[trajectory][placed][cli]") {
  const fs::path dir = fresh_dir("arm");
  // A hand-written arm of 7 revolute joints, pitch and yaw axes alternating, 0.2 m apart.
  std::string urdf = "<robot name=\"arm\">\n  <link name=\"base\"/>\n";
  for (int i = 1; i <= 8; ++i) urdf += fmt::format("  <link name=\"l{}\"/>\n", i);
  for (int i = 1; i <= 7; ++i)
    urdf += fmt::format("  <joint name=\"j{}\" type=\"revolute\"><parent link=\"{}\"/><child link=\"l{}\"/>"
                        "<origin xyz=\"0 0 0.2\"/><axis xyz=\"{}\"/><limit lower=\"-2\" upper=\"2\" velocity=\"1\" "
                        "effort=\"1\"/></joint>\n",
                        i, i == 1 ? std::string("base") : fmt::format("l{}", i - 1), i, i % 2 ? "0 0 1" : "0 1 0");
  urdf += "  <joint name=\"tool\" type=\"fixed\"><parent link=\"l7\"/><child link=\"l8\"/><origin xyz=\"0 0 0.1\"/>"
          "</joint>\n</robot>\n";
  write_text(dir / "arm.urdf", urdf);
  const auto run = [&](const std::string& args) {
    const std::string cmd = fmt::format("cd '{}' && '{}' trajectories {} > out.txt 2> err.txt", dir.string(),
                                        UAMPC_BINARY, args);
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  // Without a tip, and with a preset that does not exist: exit 2, naming the key, nothing written.
  CHECK(run("--urdf arm.urdf --out none") == 2);
  CHECK_THAT(read_text(dir / "err.txt"), Catch::Contains("robot.tip must be given"));
  CHECK_THAT(read_text(dir / "err.txt"), Catch::Contains("links that end a chain below it: l8"));
  CHECK(run("--preset nothing --out none") == 2);
  CHECK_THAT(read_text(dir / "err.txt"), Catch::Contains("--preset nothing: robot.preset 'nothing' is not a robot preset"));
  CHECK_FALSE(fs::exists(dir / "none"));

  const std::string joints = "[0, 0.6, 0, 0.8, 0, 0.5, 0]";
  REQUIRE(run("--urdf arm.urdf --tip l8 --set robot.track_width=0.4 --set robot.max_wheel_speed=1 "
              "--set 'robot.initial.joints=" + joints + "' --scale 0.1 --out placed") == 0);
  RobotSpec spec;
  spec.urdf = dir / "arm.urdf";
  spec.root = "base";
  spec.tip = "l8";
  spec.locked.clear();
  spec.track_width = 0.4;
  RobotState x;
  x.theta << 0, 0, 0.6, 0, 0.8, 0, 0.5, 0;
  const Vec6 start = Robot::load(spec).pose(x);
  REQUIRE(start(4) != 0.0);  // pitched: held, not levelled
  for (const std::string& name : shipped_trajectory_names()) {
    INFO("trajectory " << name);
    const Trajectory tr = read_trajectory(dir / "placed" / (name + ".csv"), name);
    const Trajectory shape = shipped_trajectory(name, Vec6::Zero());
    REQUIRE(tr.poses.size() == shape.poses.size());
    for (std::size_t k = 0; k < tr.poses.size(); ++k) {
      CHECK((tr.poses[k].head<3>() - (start.head<3>() + 0.1 * shape.poses[k].head<3>())).cwiseAbs().maxCoeff() < 1e-12);
      CHECK((tr.poses[k].tail<3>() - start.tail<3>()).cwiseAbs().maxCoeff() < 1e-12);
    }
  }
  // The Fetch named by its preset, levelled or held (its start is level): the shipped files.
  REQUIRE(run("--preset fetch --orientation level --out fetch") == 0);
  for (const std::string& name : shipped_trajectory_names())
    CHECK(read_text(dir / "fetch" / (name + ".csv")) == read_text(kShipped / (name + ".csv")));
  fs::remove_all(dir);
}
