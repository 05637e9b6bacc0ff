// The robot model against independent truths: orocos-kdl on the same URDF, central
// finite differences of the forward kinematics and of the plant, the official Fetch
// description, and the error messages a user sees.
//
// Random configurations come from a seeded engine; set UAMPC_TEST_SEED to reproduce a
// failure and UAMPC_TEST_CONFIGS to change how many are drawn (default 1000).
#include <catch2/catch.hpp>

#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <new>
#include <numbers>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <unistd.h>

#include <Eigen/SVD>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <urdf_parser/urdf_parser.h>

#include "error.hpp"
#include "fetch_sizes.hpp"
#include "kdl_chain.hpp"
#include "world/random.hpp"
#include "experiment/experiment.hpp"
#include "controllers/pose.hpp"
#include "plants/mujoco.hpp"
#include "plants/plant.hpp"
#include "robot/robot.hpp"
#include "robot/urdf.hpp"

#include "alloc_counter.hpp"  // heap allocations counted, to show that FK and the Jacobian never allocate

using namespace uampc;

namespace {

constexpr double kPi = std::numbers::pi;
const std::filesystem::path kShipped = UAMPC_SOURCE_DIR "/data/fetch.urdf";
const std::filesystem::path kOfficial = UAMPC_SOURCE_DIR "/../shared/reference/fetch.urdf";

std::uint64_t base_seed() {
  const char* s = std::getenv("UAMPC_TEST_SEED");
  return s ? std::strtoull(s, nullptr, 10) : 20240521ULL;
}
int config_count() {
  const char* s = std::getenv("UAMPC_TEST_CONFIGS");
  return s ? std::atoi(s) : 1000;
}

Robot load(BaseModel model = BaseModel::differential_drive,
           const std::filesystem::path& urdf = kShipped, double torso = 0.0) {
  RobotSpec spec;
  spec.urdf = urdf;
  spec.base_model = model;
  spec.locked = {{"torso_lift_joint", torso}};
  return Robot::load(spec);
}

double uniform(Engine& e, double lo, double hi) { return lo + (hi - lo) * e.uniform(); }

// A configuration within the joint limits (continuous joints over one turn either way)
// and a base anywhere in a 10 m square.
// A fixed base stays at the origin with heading 0.
RobotState random_state(const Robot& robot, Engine& e) {
  RobotState x = robot.rest_state();
  const bool fixed = robot.spec().base_model == BaseModel::fixed;
  x.theta[0] = fixed ? 0.0 : uniform(e, -kPi, kPi);
  for (int i = 0; i < robot.dims().joints; ++i) {
    const JointInfo& j = robot.joints()[static_cast<std::size_t>(i)];
    x.theta[i + 1] = j.continuous ? uniform(e, -2 * kPi, 2 * kPi) : uniform(e, j.lower, j.upper);
  }
  if (!fixed) x.base << uniform(e, -5, 5), uniform(e, -5, 5);
  return x;
}

// RPY rates blow up as cos(pitch) -> 0 (model.md: E is singular at pitch = +-90 deg);
// comparisons of RPY-rate rows use configurations away from there.
bool away_from_gimbal_lock(const Robot& robot, const RobotState& x) {
  return std::cos(robot.pose(x)[4]) > 0.2;
}

// Runs check(x, seed) on `count` random configurations that pass `accept`; each has its own
// seed, captured so a failure names it.
void for_random_states(const Robot& robot, std::uint64_t stream, int count,
                       const std::function<void(const RobotState&, std::uint64_t)>& check,
                       bool avoid_gimbal_lock = true) {
  int done = 0;
  for (std::uint64_t i = 0; done < count; ++i) {
    const std::uint64_t seed = derive_seed(base_seed(), stream, i);
    Engine e(seed);
    const RobotState x = random_state(robot, e);
    if (avoid_gimbal_lock && !away_from_gimbal_lock(robot, x)) continue;
    check(x, seed);
    ++done;
  }
}

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

// ---- The reference: KDL's FK and Jacobian, mapped to the world, RPY rates and u here,
// with trigonometry from KDL's own RPY angles (independent of robot.cpp's mapping).
struct KdlModel {
  explicit KdlModel(const std::filesystem::path& urdf, const std::string& tip = "gripper_link")
      : c(testing::make_kdl_chain(urdf, "base_link", tip)), fk(c.chain), jac(c.chain) {}
  testing::KdlChain c;
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac;
};

struct KdlResult {
  Mat3 rotation;
  Vec3 position;
  Vec3 rpy;
  Eigen::MatrixXd jacobian;
};

KdlResult kdl_evaluate(KdlModel& m, const Robot& robot, const RobotState& x) {
  const unsigned n = m.c.chain.getNrOfJoints();
  KDL::JntArray q(n);
  std::vector<int> column(n, -1);  // u column of each KDL joint, -1 when locked
  const int b = robot.dims().base;
  for (unsigned k = 0; k < n; ++k) {
    const int idx = robot.joint_index(m.c.joint_names[k]);
    if (idx >= 0) {
      q(k) = x.theta[idx + 1];
      column[k] = idx + b;
    } else {
      bool found = false;
      for (const auto& l : robot.spec().locked) {
        if (l.name == m.c.joint_names[k]) q(k) = l.value, found = true;
      }
      REQUIRE(found);
    }
  }
  KDL::Frame tip;
  REQUIRE(m.fk.JntToCart(q, tip) >= 0);
  KDL::Jacobian jk(n);
  REQUIRE(m.jac.JntToJac(q, jk) >= 0);

  const double psi = x.theta[0];
  const KDL::Rotation rz = KDL::Rotation::RotZ(psi);
  const KDL::Frame world(rz, KDL::Vector(x.base[0], x.base[1], 0.0));
  const KDL::Frame t = world * tip;
  jk.changeBase(rz);  // reference point stays the tip; now expressed in the world

  KdlResult r;
  for (int i = 0; i < 3; ++i) {
    r.position[i] = t.p(i);
    for (int j = 0; j < 3; ++j) r.rotation(i, j) = t.M(i, j);
  }
  double roll, pitch, yaw;
  t.M.GetRPY(roll, pitch, yaw);
  r.rpy << roll, pitch, yaw;

  // Twist columns [v; omega] per u, before the RPY mapping.
  Eigen::MatrixXd twist = Eigen::MatrixXd::Zero(6, robot.inputs());
  for (unsigned k = 0; k < n; ++k) {
    if (column[k] < 0) continue;
    for (int i = 0; i < 6; ++i) twist(i, column[k]) = jk(i, k);
  }
  Eigen::Matrix<double, 6, 1> turn, drive;  // d/dpsi and d/d(forward distance)
  turn << -(r.position[1] - x.base[1]), r.position[0] - x.base[0], 0, 0, 0, 1;
  drive << std::cos(psi), std::sin(psi), 0, 0, 0, 0;
  const double w = robot.spec().track_width;
  switch (robot.spec().base_model) {
    case BaseModel::differential_drive:
      twist.col(0) = 0.5 * drive - turn / w;
      twist.col(1) = 0.5 * drive + turn / w;
      break;
    case BaseModel::unicycle:
      twist.col(0) = drive;
      twist.col(1) = turn;
      break;
    case BaseModel::heading_only:
      twist.col(0) = -turn / w;
      twist.col(1) = turn / w;
      break;
    case BaseModel::holonomic:  // (v_x, v_y) in the base frame, then the turn rate
      twist.col(0) = drive;
      twist.col(1) << -std::sin(psi), std::cos(psi), 0, 0, 0, 0;
      twist.col(2) = turn;
      break;
    case BaseModel::fixed: break;
  }
  Mat3 e_inv;  // d(rpy)/dt = E^-1 omega, ZYX
  const double cp = std::cos(pitch), sp = std::sin(pitch), cy = std::cos(yaw), sy = std::sin(yaw);
  e_inv << cy / cp, sy / cp, 0, -sy, cy, 0, cy * sp / cp, sy * sp / cp, 1;
  r.jacobian.resize(6, robot.inputs());
  r.jacobian.topRows<3>() = twist.topRows<3>();
  r.jacobian.bottomRows<3>() = e_inv * twist.bottomRows<3>();
  return r;
}

// uampc's tip transform, pose and Jacobian at x against KDL's: 1e-12 for the pose
// (position, rotation, RPY), 1e-9 for J.
void check_against_kdl(KdlModel& kdl, const Robot& robot, const RobotState& x) {
  const KdlResult ref = kdl_evaluate(kdl, robot, x);
  const Eigen::Isometry3d t = robot.tip_transform(x);
  Vec6 s;
  Mat6U jac;
  robot.pose_and_jacobian(x, s, jac);
  CHECK(max_abs(t.translation() - ref.position) < 1e-12);
  CHECK(max_abs(t.linear() - ref.rotation) < 1e-12);
  CHECK(max_abs(s.head<3>() - ref.position) < 1e-12);
  CHECK(max_abs(pose_difference(s, (Vec6() << ref.position, ref.rpy).finished())) < 1e-12);
  CHECK(max_abs(jac - ref.jacobian) < 1e-9);
}

// ---- Running the executable.
struct Run {
  int status = -1;
  std::string out, err;
};

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A per-process scratch directory, removed when the test program exits.
std::filesystem::path scratch_dir() {
  struct Scratch {
    std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                ("uampc_test_robot_" + std::to_string(::getpid()));
    ~Scratch() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  };
  static const Scratch scratch;
  std::filesystem::create_directories(scratch.dir);
  return scratch.dir;
}

Run run_uampc(const std::string& args) {
  const auto dir = scratch_dir();
  const std::string cmd = std::string("'") + UAMPC_BINARY + "' " + args + " >'" +
                          (dir / "out").string() + "' 2>'" + (dir / "err").string() + "'";
  const int raw = std::system(cmd.c_str());
  Run r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = slurp(dir / "out");
  r.err = slurp(dir / "err");
  return r;
}

std::filesystem::path write_file(const std::string& name, const std::string& text) {
  const auto p = scratch_dir() / name;
  std::ofstream(p) << text;
  return p;
}

// The message of the usage Error that loading `spec` throws, or nullopt when it loads.
std::optional<std::string> load_error(const RobotSpec& spec) {
  try {
    Robot::load(spec);
  } catch (const Error& e) {
    CHECK(e.kind() == Error::Kind::usage);
    CHECK(e.exit_status() == 2);
    return std::string(e.what());
  }
  return std::nullopt;
}

std::string shipped_text_with(const std::string& marker, const std::string& insert) {
  std::string text = slurp(kShipped);
  const auto at = text.find(marker);
  REQUIRE(at != std::string::npos);
  return text.insert(at, insert);
}

const char* kModels[] = {"differential_drive", "unicycle", "heading_only"};

}  // namespace

TEST_CASE("the shipped URDF loads as the chain of model.md", "[robot]") {
  const Robot robot = load();
  // Joint names, limits and speeds as urdfdom reads them from the same file.
  const auto model = urdf::parseURDFFile(kShipped.string());
  REQUIRE(model);
  const char* names[] = {"shoulder_pan_joint", "shoulder_lift_joint", "upperarm_roll_joint",
                         "elbow_flex_joint",   "forearm_roll_joint",  "wrist_flex_joint",
                         "wrist_roll_joint"};
  for (int i = 0; i < kArm; ++i) {
    const JointInfo& j = robot.joints()[i];
    CAPTURE(i, j.name);
    CHECK(j.name == names[i]);
    CHECK(robot.joint_index(names[i]) == i);
    const auto u = model->getJoint(names[i]);
    REQUIRE(u);
    CHECK(j.continuous == (u->type == urdf::Joint::CONTINUOUS));
    CHECK(j.max_velocity == u->limits->velocity);
    if (j.continuous) {
      CHECK(std::isinf(j.lower));
      CHECK(std::isinf(j.upper));
      CHECK(j.lower < 0);
    } else {
      CHECK(j.lower == u->limits->lower);
      CHECK(j.upper == u->limits->upper);
    }
  }
  CHECK(robot.joint_index("torso_lift_joint") == -1);  // locked, not a DOF

  // model.md: with every joint at 0 the gripper sits at (1.1281, 0, 0.7860) in base_link.
  const Vec6 s = robot.pose(RobotState{});
  CHECK(s[0] == Approx(1.1281).margin(1e-4));
  CHECK(s[1] == Approx(0.0).margin(1e-4));
  CHECK(s[2] == Approx(0.7860).margin(1e-4));
  CHECK(s.tail<3>().norm() < 1e-15);
}

TEST_CASE("FK and Jacobian agree with orocos-kdl on random configurations", "[robot][kdl]") {
  const std::filesystem::path file = GENERATE(as<std::filesystem::path>{}, kShipped, kOfficial);
  if (!std::filesystem::exists(file)) {
    WARN("skipped: " << file << " does not exist");
    return;
  }
  KdlModel kdl(file);
  REQUIRE(kdl.c.chain.getNrOfJoints() == 8);  // torso and the seven arm joints
  const int per_lock = config_count() / 4 + 1;
  int checked = 0;
  for (const char* model_name : kModels) {
    for (double torso : {0.0, 0.1, 0.25, 0.38615}) {
      const Robot robot = load(parse_base_model(model_name), file, torso);
      for_random_states(robot, 1 + static_cast<std::uint64_t>(torso * 1e5), per_lock,
                        [&](const RobotState& x, std::uint64_t seed) {
                          CAPTURE(seed, model_name, torso, file.string());
                          check_against_kdl(kdl, robot, x);
                          ++checked;
                        });
    }
  }
  CHECK(checked >= 3 * config_count());
}

TEST_CASE("the Jacobian equals central finite differences of FK", "[robot][fd]") {
  const char* model_name = GENERATE(from_range(std::begin(kModels), std::end(kModels)));
  const Robot robot = load(parse_base_model(model_name));
  const double h = 1e-6;
  const double w = robot.spec().track_width;
  for_random_states(robot, 100, config_count(), [&](const RobotState& x, std::uint64_t seed) {
    CAPTURE(seed, model_name);
    Vec6 s;
    Mat6U jac;
    robot.pose_and_jacobian(x, s, jac);
    CHECK(max_abs(pose_difference(s, robot.pose(x))) == 0.0);

    // d pose / d (psi, q1..q7, x_b, y_b), each by a central difference.
    auto derivative = [&](auto perturb) {
      RobotState plus = x, minus = x;
      perturb(plus, h);
      perturb(minus, -h);
      return Vec6(pose_difference(robot.pose(plus), robot.pose(minus)) / (2 * h));
    };
    for (int i = 0; i < kArm; ++i) {
      const Vec6 d = derivative([i](RobotState& y, double e) { y.theta[i + 1] += e; });
      CAPTURE(i);
      CHECK(max_abs(d - jac.col(i + 2)) < 1e-6);
    }
    const Vec6 d_psi = derivative([](RobotState& y, double e) { y.theta[0] += e; });
    const Vec6 d_x = derivative([](RobotState& y, double e) { y.base[0] += e; });
    const Vec6 d_y = derivative([](RobotState& y, double e) { y.base[1] += e; });
    const Vec6 d_forward = std::cos(x.theta[0]) * d_x + std::sin(x.theta[0]) * d_y;
    Vec6 col0, col1;  // chain rule through (v, dpsi) of each base model
    switch (robot.spec().base_model) {
      case BaseModel::differential_drive:
        col0 = 0.5 * d_forward - d_psi / w;
        col1 = 0.5 * d_forward + d_psi / w;
        break;
      case BaseModel::unicycle:
        col0 = d_forward;
        col1 = d_psi;
        break;
      case BaseModel::heading_only:
        col0 = -d_psi / w;
        col1 = d_psi / w;
        break;
    }
    CHECK(max_abs(col0 - jac.col(0)) < 1e-6);
    CHECK(max_abs(col1 - jac.col(1)) < 1e-6);
  });
}

TEST_CASE("the Jacobian equals finite differences of the plant's own integration of u",
          "[robot][fd][step]") {
  const char* model_name = GENERATE(from_range(std::begin(kModels), std::end(kModels)));
  const Robot robot = load(parse_base_model(model_name));
  const double h = 1e-6;  // duration of the step: s(step(x, u, h)) = s(x) + h J u + O(h^2)
  for_random_states(robot, 200, config_count(), [&](const RobotState& x, std::uint64_t seed) {
    CAPTURE(seed, model_name);
    Vec6 s;
    Mat6U jac;
    robot.pose_and_jacobian(x, s, jac);
    for (int k = 0; k < kInput; ++k) {
      CAPTURE(k);
      const Vec9 u = Vec9::Unit(k);
      const Vec6 d =
          pose_difference(robot.pose(robot.step(x, u, h)), robot.pose(robot.step(x, -u, h))) / (2 * h);
      CHECK(max_abs(d - jac.col(k)) < 1e-6);
    }
  });
}

TEST_CASE("the plant integrates a held input exactly", "[robot][step]") {
  const char* model_name = GENERATE(from_range(std::begin(kModels), std::end(kModels)));
  const Robot robot = load(parse_base_model(model_name));
  const double w = robot.spec().track_width;
  for_random_states(
      robot, 300, config_count(),
      [&](const RobotState& x, std::uint64_t seed) {
        CAPTURE(seed, model_name);
        Engine e(seed ^ 0x5bd1e995ULL);
        Vec9 u;
        for (int k = 0; k < kInput; ++k) u[k] = uniform(e, -1.0, 1.0);
        const double t1 = uniform(e, 0.0, 0.3), t2 = uniform(e, 0.0, 0.3);

        // A held input composes: two steps equal one of the summed duration (ZOH is exact;
        // an Euler step of the base would not pass this).
        const RobotState once = robot.step(x, u, t1 + t2);
        const RobotState twice = robot.step(robot.step(x, u, t1), u, t2);
        CHECK(max_abs(once.theta - twice.theta) < 1e-12);
        CHECK(max_abs(once.base - twice.base) < 1e-12);

        // Arm joints: theta += tau * dq.
        CHECK(max_abs(once.theta.tail<kArm>() - (x.theta.tail<kArm>() + (t1 + t2) * u.tail<kArm>())) <
              1e-15);

        // The base against model.md step 3 as printed (v/w form; w is far from 0 here).
        double v = 0, dpsi = 0;
        switch (robot.spec().base_model) {
          case BaseModel::differential_drive:
            v = (u[0] + u[1]) / 2, dpsi = (u[1] - u[0]) / w;
            break;
          case BaseModel::unicycle:
            v = u[0], dpsi = u[1];
            break;
          case BaseModel::heading_only:
            dpsi = (u[1] - u[0]) / w;
            break;
        }
        const double tau = t1 + t2, psi = x.theta[0];
        CHECK(once.theta[0] == Approx(psi + tau * dpsi).margin(1e-14));
        if (std::abs(dpsi) > 1e-3) {
          CHECK(once.base[0] ==
                Approx(x.base[0] + v / dpsi * (std::sin(psi + tau * dpsi) - std::sin(psi))).margin(1e-12));
          CHECK(once.base[1] ==
                Approx(x.base[1] - v / dpsi * (std::cos(psi + tau * dpsi) - std::cos(psi))).margin(1e-12));
        }
        if (robot.spec().base_model == BaseModel::heading_only) CHECK(once.base == x.base);
      },
      false);
}

TEST_CASE("the plant's base: straight lines, full circles, and the two base inputs", "[robot][step]") {
  const Robot dd = load(BaseModel::differential_drive);
  const Robot uni = load(BaseModel::unicycle);
  const double w = dd.spec().track_width;
  Engine e(derive_seed(base_seed(), 400));
  for (int i = 0; i < 100; ++i) {
    RobotState x = random_state(dd, e);
    const double v = uniform(e, -1, 1), tau = uniform(e, 0.01, 1);
    CAPTURE(i, v, tau);
    // Equal wheel speeds drive straight along the heading.
    const RobotState s = dd.step(x, (Vec9() << v, v, 0, 0, 0, 0, 0, 0, 0).finished(), tau);
    CHECK(s.base[0] == Approx(x.base[0] + v * tau * std::cos(x.theta[0])).margin(1e-14));
    CHECK(s.base[1] == Approx(x.base[1] + v * tau * std::sin(x.theta[0])).margin(1e-14));
    CHECK(s.theta[0] == x.theta[0]);
    // A turn rate of 1e-12 rad/s bends the path by |v| tau^2 w / 2 < 1e-12 m; the printed
    // v/w form would lose ~1e-4 m to cancellation here.
    const RobotState nearly = uni.step(x, (Vec9() << v, 1e-12, 0, 0, 0, 0, 0, 0, 0).finished(), tau);
    CHECK(max_abs(nearly.base - s.base) < 1e-11);
    // One full turn at a constant rate comes back to the start.
    const double dpsi = uniform(e, 0.2, 4.5);
    const RobotState circle =
        uni.step(x, (Vec9() << v, dpsi, 0, 0, 0, 0, 0, 0, 0).finished(), 2 * kPi / dpsi);
    CHECK(max_abs(circle.base - x.base) < 1e-12);
    // Wheel speeds (v_a, v_b) and the unicycle input ((v_a+v_b)/2, (v_b-v_a)/W) agree.
    const double va = uniform(e, -1, 1), vb = uniform(e, -1, 1);
    const RobotState a = dd.step(x, (Vec9() << va, vb, 0, 0, 0, 0, 0, 0, 0).finished(), tau);
    const RobotState b =
        uni.step(x, (Vec9() << (va + vb) / 2, (vb - va) / w, 0, 0, 0, 0, 0, 0, 0).finished(), tau);
    CHECK(max_abs(a.base - b.base) < 1e-14);
    CHECK(a.theta[0] == Approx(b.theta[0]).margin(1e-14));
  }
}

TEST_CASE("the shipped URDF and the official Fetch URDF give identical kinematics",
          "[robot][official]") {
  if (!std::filesystem::exists(kOfficial)) {
    WARN("skipped: the official Fetch URDF " << kOfficial << " does not exist");
    return;
  }
  for (double torso : {0.0, 0.2, 0.38615}) {
    const Robot ours = load(BaseModel::differential_drive, kShipped, torso);
    const Robot official = load(BaseModel::differential_drive, kOfficial, torso);
    for (int i = 0; i < kArm; ++i) {
      const JointInfo &a = ours.joints()[i], &b = official.joints()[i];
      CAPTURE(i, a.name, b.name);
      CHECK(a.name == b.name);
      CHECK(a.continuous == b.continuous);
      CHECK(a.lower == b.lower);
      CHECK(a.upper == b.upper);
      CHECK(a.max_velocity == b.max_velocity);
    }
    for_random_states(ours, 500, config_count() / 3 + 1, [&](const RobotState& x, std::uint64_t seed) {
      CAPTURE(seed, torso);
      Vec6 s1, s2;
      Mat6U j1, j2;
      ours.pose_and_jacobian(x, s1, j1);
      official.pose_and_jacobian(x, s2, j2);
      CHECK(max_abs(pose_difference(s1, s2)) < 1e-12);
      CHECK(max_abs(j1 - j2) < 1e-12);
    });
  }
}

// ---- Any robot: the project's hand-written fixture chains (tests/fixtures/), each shape
// with its instantiation of the kinematics (6, 7, 8 joints) on the base models that give it
// m inputs (types.hpp, input_shape: 6, 7, 9, 10 and the bounded fallback).
struct Shape {
  const char* urdf;
  const char* tip;
  BaseModel base;
  int joints;
};
const Shape kShapes[] = {
    {"arm6r.urdf", "tool", BaseModel::fixed, 6},                   // m = 6
    {"arm7r.urdf", "tool", BaseModel::fixed, 7},                   // m = 7
    {"arm7r.urdf", "tool", BaseModel::holonomic, 7},               // m = 10
    {"arm6r.urdf", "tool", BaseModel::differential_drive, 6},      // m = 8, the fallback
    {"mobile8.urdf", "tool", BaseModel::differential_drive, 8},    // m = 10, a prismatic torso
    {"mobile8.urdf", "tool", BaseModel::holonomic, 8},             // m = 11, the fallback
    {"mobile8.urdf", "tool", BaseModel::unicycle, 8},
};

Robot load_shape(const Shape& shape) {
  RobotSpec spec;
  spec.urdf = std::filesystem::path(UAMPC_SOURCE_DIR "/tests/fixtures") / shape.urdf;
  spec.tip = shape.tip;
  spec.locked.clear();
  spec.base_model = shape.base;
  return Robot::load(spec);
}

TEST_CASE("every supported shape's pose and Jacobian agree with orocos-kdl: 6R, 7R fixed, base + 8 with a prismatic joint",
          "[robot][kdl][shapes]") {
  for (const Shape& shape : kShapes) {
    const Robot robot = load_shape(shape);
    CAPTURE(shape.urdf, to_string(shape.base));
    REQUIRE(robot.dims().joints == shape.joints);
    REQUIRE(robot.inputs() == base_inputs(shape.base) + shape.joints);
    KdlModel kdl(robot.spec().urdf, shape.tip);
    REQUIRE(kdl.c.joint_names.size() == static_cast<std::size_t>(shape.joints));
    for_random_states(robot, 970 + static_cast<std::uint64_t>(shape.joints), config_count() / 4 + 1,
                      [&](const RobotState& x, std::uint64_t seed) {
                        CAPTURE(seed);
                        check_against_kdl(kdl, robot, x);
                      });
  }
}

TEST_CASE("every supported shape's Jacobian equals finite differences of the plant's integration of u",
          "[robot][fd][shapes]") {
  const double h = 1e-6;
  for (const Shape& shape : kShapes) {
    const Robot robot = load_shape(shape);
    CAPTURE(shape.urdf, to_string(shape.base));
    for_random_states(robot, 980 + static_cast<std::uint64_t>(shape.joints), config_count() / 4 + 1,
                      [&](const RobotState& x, std::uint64_t seed) {
                        CAPTURE(seed);
                        Vec6 s;
                        Mat6U jac;
                        robot.pose_and_jacobian(x, s, jac);
                        REQUIRE(jac.cols() == robot.inputs());
                        for (int k = 0; k < robot.inputs(); ++k) {
                          CAPTURE(k);
                          const VecU u = VecU::Unit(robot.inputs(), k);
                          const Vec6 d = pose_difference(robot.pose(robot.step(x, u, h)),
                                                         robot.pose(robot.step(x, -u, h))) / (2 * h);
                          CHECK(max_abs(d - jac.col(k)) < 1e-6);
                        }
                      });
  }
}

TEST_CASE("a fixed base never moves: no heading, no base position, u is the joint rates", "[robot][step][shapes]") {
  const Robot robot = load_shape(kShapes[1]);  // the 7R arm
  REQUIRE(robot.dims() == (RobotDims{0, 7}));
  REQUIRE(robot.limits().max_input.size() == 7);
  CHECK(robot.limits().max_input[0] == 2.2);  // the first joint's URDF velocity, not a wheel's
  Engine e(derive_seed(base_seed(), 990));
  RobotState x = random_state(robot, e);
  for (int t = 0; t < 50; ++t) {
    VecU u(7);
    for (int k = 0; k < 7; ++k) u[k] = uniform(e, -5.0, 5.0);
    VecU applied;
    const RobotState next = robot.step_within_limits(x, u, 0.1, applied);
    CHECK(next.theta[0] == 0.0);
    CHECK(next.base == Vec2::Zero());
    const RobotState free = robot.step(x, u, 0.1);
    CHECK(free.theta[0] == 0.0);
    CHECK(free.base == Vec2::Zero());
    CHECK(free.theta.tail(7) == x.theta.tail(7) + 0.1 * u);
    x = next;
  }
}

TEST_CASE("a holonomic base drives along and across its heading while it turns", "[robot][step][shapes]") {
  const Robot robot = load_shape(kShapes[2]);  // the 7R arm on a holonomic base, m = 10
  REQUIRE(robot.inputs() == 10);
  RobotState x = robot.rest_state();
  x.theta[0] = 0.5;
  VecU u = VecU::Zero(10);
  u[1] = 0.2;  // sideways, no turn: a straight line to the left of the heading
  RobotState y = robot.step(x, u, 2.0);
  CHECK(y.base[0] == Approx(-0.4 * std::sin(0.5)).margin(1e-15));
  CHECK(y.base[1] == Approx(0.4 * std::cos(0.5)).margin(1e-15));
  CHECK(y.theta[0] == 0.5);
  // Forward at v while turning at w for a full turn comes back to the start.
  u.setZero();
  u[0] = 0.3;
  u[2] = 2 * kPi / 4.0;
  y = robot.step(x, u, 4.0);
  CHECK(std::abs(y.base[0]) < 1e-15);
  CHECK(std::abs(y.base[1]) < 1e-15);
  // The chained steps give the single step's arc (the velocity is held in the base frame).
  u[1] = -0.1;
  const RobotState once = robot.step(x, u, 0.2);
  const RobotState twice = robot.step(robot.step(x, u, 0.1), u, 0.1);
  CHECK((once.base - twice.base).cwiseAbs().maxCoeff() < 1e-15);
}

TEST_CASE("chains of 1 to 12 joints load, and none or more than 12 are refused naming the maximum", "[robot][errors][shapes]") {
  auto chain = [](int n) {
    std::string urdf = "<robot name='c'><link name='base_link'/>";
    for (int i = 0; i < n; ++i) {
      urdf += fmt::format("<link name='l{0}'/><joint name='j{0}' type='revolute'><parent link='{1}'/>"
                          "<child link='l{0}'/><origin xyz='0.1 0 0.05'/><axis xyz='0 {2} {3}'/>"
                          "<limit lower='-2' upper='2' velocity='1' effort='1'/></joint>",
                          i, i == 0 ? "base_link" : fmt::format("l{}", i - 1), i % 2, (i + 1) % 2);
    }
    urdf += fmt::format("<link name='tool'/><joint name='t' type='fixed'><parent link='{}'/><child link='tool'/>"
                        "</joint></robot>",
                        n == 0 ? "base_link" : fmt::format("l{}", n - 1));
    RobotSpec spec;
    spec.urdf = write_file(fmt::format("chain{}.urdf", n), urdf);
    spec.tip = "tool";
    spec.locked.clear();
    spec.base_model = BaseModel::fixed;
    return spec;
  };
  for (int n : {1, 5, 9, 12}) {
    const Robot robot = Robot::load(chain(n));
    CHECK(robot.dims().joints == n);
    Vec6 s;
    Mat6U jac;
    robot.pose_and_jacobian(robot.rest_state(), s, jac);
    CHECK(jac.cols() == n);
  }
  const auto too_many = load_error(chain(13));
  REQUIRE(too_many);
  CHECK_THAT(*too_many, Catch::Contains("has 13 actuated joints") && Catch::Contains("at most 12 are supported") &&
                            Catch::Contains("lock the others"));
  const auto none = load_error(chain(0));
  REQUIRE(none);
  CHECK_THAT(*none, Catch::Contains("no actuated joint") && !Catch::Contains("lock the others"));
}

TEST_CASE("FK and Jacobian do not allocate", "[robot]") {
  const Robot robot = load();
  Engine e(derive_seed(base_seed(), 600));
  const RobotState x = random_state(robot, e);
  Vec6 s;
  Mat6U jac;
  uampc::testing::AllocationCounter counter;
  for (int i = 0; i < 100; ++i) {
    robot.pose_and_jacobian(x, s, jac);
    s = robot.pose(x);
    const RobotState next = robot.step(x, Vec9::Constant(0.1), 0.1);
    s[0] += next.base[0];
  }
  CHECK(counter.stop() == 0);
  // The counter itself works (operator new through a volatile pointer, so that the
  // allocation cannot be elided).
  void* (*volatile allocate)(std::size_t) = &::operator new;
  uampc::testing::AllocationCounter one;
  void* p = allocate(sizeof(int));
  CHECK(one.stop() == 1);
  ::operator delete(p);
}

TEST_CASE("RPY extraction inverts R = Rz(yaw) Ry(pitch) Rx(roll)", "[robot]") {
  Engine e(derive_seed(base_seed(), 700));
  for (int i = 0; i < 1000; ++i) {
    const Vec3 rpy(uniform(e, -kPi, kPi), uniform(e, -1.5, 1.5), uniform(e, -kPi, kPi));
    CAPTURE(i, rpy.transpose());
    const Mat3 r = (Eigen::AngleAxisd(rpy[2], Vec3::UnitZ()) * Eigen::AngleAxisd(rpy[1], Vec3::UnitY()) *
                    Eigen::AngleAxisd(rpy[0], Vec3::UnitX()))
                       .toRotationMatrix();
    CHECK(max_abs(rotation_to_rpy(r) - rpy) < 1e-12);
  }
}

TEST_CASE("angles wrap to the half-open interval above -pi up to pi", "[robot]") {
  CHECK(wrap_angle(kPi) == kPi);
  CHECK(wrap_angle(-kPi) == kPi);
  CHECK(wrap_angle(3 * kPi) == Approx(kPi));
  CHECK(wrap_angle(0.5) == 0.5);
  CHECK(wrap_angle(-0.5) == -0.5);
  Engine e(derive_seed(base_seed(), 800));
  for (int i = 0; i < 1000; ++i) {
    const double a = uniform(e, -50, 50);
    const double r = wrap_angle(a);
    CAPTURE(a, r);
    CHECK(r > -kPi);
    CHECK(r <= kPi);
    const double turns = (a - r) / (2 * kPi);
    CHECK(std::abs(turns - std::round(turns)) < 1e-12);
  }
  // Orientation rows of a pose difference wrap; positions do not.
  Vec6 a, b;
  a << 10, 0, 0, 3.1, 0, -3.1;
  b << -10, 0, 0, -3.1, 0, 3.1;
  const Vec6 d = pose_difference(a, b);
  CHECK(d[0] == 20);
  CHECK(d[3] == Approx(6.2 - 2 * kPi));
  CHECK(d[5] == Approx(2 * kPi - 6.2));
}

TEST_CASE("base models parse by name", "[robot]") {
  for (const char* name : kModels) CHECK(std::string(to_string(parse_base_model(name))) == name);
  try {
    parse_base_model("tank");
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == Error::Kind::usage);
    CHECK_THAT(e.what(), Catch::Contains("unknown base model 'tank'") &&
                             Catch::Contains("differential_drive, unicycle, heading_only, fixed or holonomic"));
  }
}

TEST_CASE("bad robot descriptions give one-line usage errors naming file and problem",
          "[robot][errors]") {
  RobotSpec spec;
  spec.urdf = kShipped;
  const std::string file = kShipped.string();
  auto expect = [](const std::optional<std::string>& m, const std::string& text) {
    REQUIRE(m.has_value());
    CHECK_THAT(*m, Catch::Contains(text));
    CHECK(m->find('\n') == std::string::npos);
  };
  CHECK_FALSE(load_error(spec).has_value());

  SECTION("missing file") {
    spec.urdf = scratch_dir() / "absent.urdf";
    expect(load_error(spec), spec.urdf.string() + ": robot URDF file does not exist");
  }
  SECTION("malformed XML") {
    spec.urdf = write_file("truncated.urdf", slurp(kShipped).substr(0, 900));
    expect(load_error(spec), spec.urdf.string() + ": malformed URDF");
  }
  SECTION("a URDF the parser rejects says why") {
    spec.urdf = write_file("nolimit.urdf",
                           "<robot name='r'><link name='a'/><link name='b'/>"
                           "<joint name='j' type='revolute'><parent link='a'/><child link='b'/>"
                           "<axis xyz='0 0 1'/></joint></robot>");
    expect(load_error(spec), "malformed URDF: Joint [j] is of type REVOLUTE but it does not specify limits");
  }
  SECTION("unknown root") {
    spec.root = "bse_link";
    expect(load_error(spec), file + ": root 'bse_link' is not a link of the URDF (did you mean 'base_link'?)");
  }
  SECTION("unknown tip") {
    spec.tip = "hand";
    expect(load_error(spec), file + ": tip 'hand' is not a link of the URDF");
  }
  SECTION("tip not below root") {
    spec.root = "wrist_roll_link";
    spec.tip = "elbow_flex_link";
    expect(load_error(spec), "tip 'elbow_flex_link' is not below the root 'wrist_roll_link'");
  }
  SECTION("locked joint that does not exist") {
    spec.locked = {{"torso_joint", 0.0}};
    expect(load_error(spec), file + ": locked joint 'torso_joint' is not a joint of the URDF (did you mean 'torso_lift_joint'?)");
  }
  SECTION("locked joint not on the chain") {
    spec.urdf = write_file(
        "branch.urdf", shipped_text_with("</robot>", "<link name='head_link'/>"
                                                     "<joint name='head_pan_joint' type='revolute'>"
                                                     "<parent link='torso_lift_link'/><child link='head_link'/>"
                                                     "<axis xyz='0 0 1'/><limit lower='-1' upper='1' "
                                                     "velocity='1' effort='0'/></joint>"));
    spec.locked.push_back({"head_pan_joint", 0.0});
    expect(load_error(spec), spec.urdf.string() +
                                 ": locked joint 'head_pan_joint' is not on the chain base_link -> gripper_link");
  }
  SECTION("locked value outside the limits") {
    spec.locked = {{"torso_lift_joint", 0.5}};
    expect(load_error(spec), "locked joint 'torso_lift_joint' value 0.5 is outside its limits [0, 0.38615]");
  }
  SECTION("locked fixed joint") {
    spec.locked.push_back({"gripper_axis", 0.0});
    expect(load_error(spec), "locked joint 'gripper_axis' is fixed");
  }
  SECTION("eight and six actuated joints load: the sizes come from the chain") {
    spec.locked.clear();
    CHECK(Robot::load(spec).dims() == (RobotDims{2, 8}));
    spec.locked = {{"torso_lift_joint", 0.0}, {"wrist_roll_joint", 0.0}};
    CHECK(Robot::load(spec).dims() == (RobotDims{2, 6}));
  }
  SECTION("every joint locked") {
    spec.tip = "torso_lift_link";
    expect(load_error(spec), file + ": the chain base_link -> torso_lift_link has no actuated joint");
  }
  SECTION("track width") {
    spec.track_width = GENERATE(0.0, -0.3, std::numeric_limits<double>::quiet_NaN());
    expect(load_error(spec), file + ": track_width must be a finite number > 0");
  }
}

TEST_CASE("another robot needs only another description", "[robot]") {
  // A different chain: lock the wrist roll instead of the torso, so the torso is a DOF,
  // and end at the wrist roll link with a new root further up the tree.
  RobotSpec spec;
  spec.urdf = kShipped;
  spec.root = "base_link";
  spec.tip = "gripper_link";
  spec.locked = {{"wrist_roll_joint", 0.3}};
  const Robot robot = Robot::load(spec);
  CHECK(robot.joints()[0].name == "torso_lift_joint");
  CHECK(robot.joints()[0].max_velocity == 0.1);
  // A prismatic first joint: its Jacobian column is its axis (z) and it does not rotate.
  KdlModel kdl(kShipped);
  REQUIRE(kdl.c.joint_names.size() == 8);
  for_random_states(robot, 900, 200, [&](const RobotState& x, std::uint64_t seed) {
    CAPTURE(seed);
    const KdlResult ref = kdl_evaluate(kdl, robot, x);
    Vec6 s;
    Mat6U jac;
    robot.pose_and_jacobian(x, s, jac);
    CHECK(max_abs(s.head<3>() - ref.position) < 1e-12);
    CHECK(max_abs(jac - ref.jacobian) < 1e-9);
    CHECK(jac(2, 2) == 1.0);
  });
}

TEST_CASE("a chain with tilted axes and turned joint frames matches KDL", "[robot]") {
  // Fetch's axes lie along frame axes and its joint frames are not turned, so this
  // synthetic arm covers the other paths: axes off the frame axes (one of them
  // negative), origins with rpy, a prismatic joint, and a fixed tip with its own turn.
  struct J {
    const char* type;
    const char* xyz;
    const char* rpy;
    const char* axis;
  };
  const J joints[] = {
      {"revolute", "0.1 0 0.3", "0 0 0", "0 0 1"},
      {"revolute", "0.05 0.02 0.1", "0.3 -0.2 0.1", "0.6 0 0.8"},
      {"continuous", "0.2 0 0", "0 0.5 0", "0 -1 0"},
      {"prismatic", "0 0.1 0.05", "-0.4 0 0.7", "0.48 0.6 0.64"},
      {"revolute", "0.15 -0.05 0", "0 0 0", "-1 0 0"},
      {"revolute", "0.1 0 0.02", "1.1 0.2 -0.3", "0 0.28 0.96"},
      {"continuous", "0.08 0 0", "0 0 0", "1 1 1"},
  };
  std::string urdf = "<robot name='tilted'><link name='base_link'/>";
  for (int i = 0; i < 7; ++i) {
    const std::string parent = i == 0 ? "base_link" : fmt::format("l{}", i - 1);
    urdf += fmt::format(
        "<link name='l{0}'/><joint name='j{0}' type='{1}'><parent link='{2}'/><child link='l{0}'/>"
        "<origin xyz='{3}' rpy='{4}'/><axis xyz='{5}'/>"
        "<limit lower='-2' upper='2' velocity='1' effort='1'/></joint>",
        i, joints[i].type, parent, joints[i].xyz, joints[i].rpy, joints[i].axis);
  }
  urdf += "<link name='gripper_link'/><joint name='tip' type='fixed'><parent link='l6'/>"
          "<child link='gripper_link'/><origin xyz='0.12 0.01 -0.02' rpy='0.2 0.3 -0.5'/></joint>"
          "</robot>";
  RobotSpec spec;
  spec.urdf = write_file("tilted.urdf", urdf);
  spec.locked.clear();
  const Robot robot = Robot::load(spec);
  KdlModel kdl(spec.urdf);
  REQUIRE(kdl.c.joint_names.size() == 7);
  for_random_states(robot, 950, 300, [&](const RobotState& x, std::uint64_t seed) {
    CAPTURE(seed);
    check_against_kdl(kdl, robot, x);
  });
}

TEST_CASE("uampc kinematics prints the pose and Jacobian in full precision", "[robot][cli]") {
  const Robot robot = load(BaseModel::unicycle);
  Engine e(derive_seed(base_seed(), 1000));
  const RobotState x = random_state(robot, e);
  std::string joints;
  for (int i = 0; i < kTheta; ++i) joints += fmt::format("{}{:.17g}", i ? "," : "", x.theta[i]);
  const Run r = run_uampc(fmt::format("kinematics --robot '{}' --joints {} --base {:.17g},{:.17g} "
                                      "--base-model unicycle",
                                      kShipped.string(), joints, x.base[0], x.base[1]));
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(r.err.empty());
  REQUIRE(r.out.rfind("{\"pose\": [", 0) == 0);
  const auto jac_at = r.out.find("\"jacobian\": [[");
  REQUIRE(jac_at != std::string::npos);
  CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);

  auto numbers = [](const std::string& text) {
    std::vector<double> v;
    const std::regex number(R"([-+]?[0-9][0-9.eE+-]*)");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), number); it != std::sregex_iterator(); ++it) {
      v.push_back(std::strtod(it->str().c_str(), nullptr));
    }
    return v;
  };
  const std::vector<double> pose = numbers(r.out.substr(0, jac_at));
  const std::vector<double> jac = numbers(r.out.substr(jac_at));
  REQUIRE(pose.size() == 6);
  REQUIRE(jac.size() == 54);
  Vec6 s;
  Mat6U j;
  robot.pose_and_jacobian(x, s, j);
  for (int i = 0; i < 6; ++i) CHECK(pose[i] == s[i]);  // 17 digits round-trip exactly
  for (int row = 0; row < 6; ++row) {
    for (int c = 0; c < 9; ++c) CHECK(jac[row * 9 + c] == j(row, c));
  }
}

TEST_CASE("uampc kinematics of a fixed base takes the joints without a heading", "[robot][cli][shapes]") {
  const std::string arm = UAMPC_SOURCE_DIR "/tests/fixtures/arm7r.urdf";
  const Run r = run_uampc("kinematics --robot '" + arm + "' --tip tool --lock none --base-model fixed "
                          "--joints 0.1,-0.2,0.3,-1.5,0.5,1.2,-0.7");
  INFO(r.err);
  REQUIRE(r.status == 0);
  RobotSpec spec;
  spec.urdf = arm;
  spec.tip = "tool";
  spec.locked.clear();
  spec.base_model = BaseModel::fixed;
  const Robot robot = Robot::load(spec);
  RobotState x = robot.rest_state();
  x.theta << 0.0, 0.1, -0.2, 0.3, -1.5, 0.5, 1.2, -0.7;
  Vec6 s;
  Mat6U j;
  robot.pose_and_jacobian(x, s, j);
  REQUIRE(j.cols() == 7);
  std::string want = "{\"pose\": [";
  for (int i = 0; i < 6; ++i) want += fmt::format("{}{:.17g}", i ? ", " : "", s[i]);
  want += "], \"jacobian\": [";
  for (int row = 0; row < 6; ++row) {
    want += row ? ", [" : "[";
    for (int c = 0; c < 7; ++c) want += fmt::format("{}{:.17g}", c ? ", " : "", j(row, c));
    want += "]";
  }
  CHECK(r.out == want + "]}\n");
}

TEST_CASE("uampc kinematics rejects bad input with one line and exit status 2", "[robot][cli]") {
  const std::string zeros = "--joints 0,0,0,0,0,0,0,0";
  struct Case {
    std::string args, message;
  };
  const auto bad = write_file("bad.urdf", "<robot name='x'><link name='a'");
  const std::vector<Case> cases = {
      {"--robot /nonexistent/robot.urdf " + zeros, "/nonexistent/robot.urdf: robot URDF file does not exist"},
      {"--robot '" + bad.string() + "' " + zeros, bad.string() + ": malformed URDF"},
      {"--root nowhere " + zeros, ": root 'nowhere' is not a link of the URDF"},
      {"--tip grippr_link " + zeros, ": tip 'grippr_link' is not a link of the URDF (did you mean 'gripper_link'?)"},
      {"--lock torso_lift_joint=0 --lock bogus_joint=1 " + zeros, "locked joint 'bogus_joint' is not a joint of the URDF"},
      {"--lock none " + zeros, "--joints needs 9 comma-separated values (psi,q1,...,q8), got 8"},
      {"--base-model fixed " + zeros, "--joints needs 7 comma-separated values (q1,...,q7), got 8"},
      {"--joints 0,0,0", "--joints needs 8 comma-separated values (psi,q1,...,q7), got 3"},
      {"--joints 0,0,0,0,0,0,0,0,0", "--joints needs 8 comma-separated values (psi,q1,...,q7), got 9"},
      {"--joints 0,0,nan,0,0,0,0,0", "--joints value 3 is nan; values must be finite"},
      {"--joints 0,0,0,0,0,0,0,inf", "--joints value 8 is inf; values must be finite"},
      {"--joints 0,0,0,x,0,0,0,0", "--joints value 4 'x' is not a number"},
      {"--base 1,-inf " + zeros, "--base value 2 is -inf; values must be finite"},
      {"--base 1 " + zeros, "--base needs 2 comma-separated values (x,y), got 1"},
      {"--base-model tank " + zeros, "unknown base model 'tank'"},
      {"--track-width 0 " + zeros, "track_width must be a finite number > 0"},
      {"--lock torso_lift_joint " + zeros, "--lock 'torso_lift_joint' must be NAME=VALUE"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.args);
    const Run r = run_uampc("kinematics " + c.args);
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    CHECK_THAT(r.err, Catch::StartsWith("uampc: error: ") && Catch::Contains(c.message));
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  }
  // The locked joint not on the chain, through the official file when it is there.
  if (std::filesystem::exists(kOfficial)) {
    const Run r = run_uampc("kinematics --robot '" + kOfficial.string() +
                            "' --lock torso_lift_joint=0 --lock head_pan_joint=0 " + zeros);
    CHECK(r.status == 2);
    CHECK_THAT(r.err, Catch::Contains("locked joint 'head_pan_joint' is not on the chain base_link -> gripper_link"));
  }
}

TEST_CASE("the plant within its limits clips inputs and stops joints exactly at their limits", "[robot][limits]") {
  const Robot robot = load();
  const PlantLimits& l = robot.limits();
  // From the shipped URDF: shoulder_pan [-1.6056, 1.6056] at 1.256 rad/s, upperarm_roll continuous.
  CHECK(l.max_input[0] == 1.0);
  CHECK(l.max_input[1] == 1.0);
  CHECK(l.max_input[2] == 1.256);
  CHECK(l.limited[0]);
  CHECK(l.lower[0] == -1.6056);
  CHECK(l.upper[0] == 1.6056);
  CHECK_FALSE(l.limited[2]);  // upperarm_roll_joint is continuous
  RobotState x = default_initial_state();
  const double tau = 0.1;
  SECTION("no limit acting: exactly the unlimited step") {
    const Vec9 u = Vec9::Constant(0.05);
    VecU applied;
    const RobotState a = robot.step_within_limits(x, u, tau, applied);
    const RobotState b = robot.step(x, u, tau);
    CHECK(applied == u);
    CHECK(a.theta == b.theta);
    CHECK(a.base == b.base);
  }
  SECTION("velocity and wheel-speed clipping") {
    Vec9 u = Vec9::Zero();
    u[0] = 3.0;    // wheel a
    u[1] = -2.0;   // wheel b
    u[2] = -5.0;   // shoulder pan, limit 1.256 rad/s
    u[4] = 9.0;    // upperarm roll (continuous), limit 1.571 rad/s
    VecU applied;
    const RobotState next = robot.step_within_limits(x, u, tau, applied);
    CHECK(applied[0] == 1.0);
    CHECK(applied[1] == -1.0);
    CHECK(applied[2] == -1.256);
    CHECK(applied[4] == 1.571);
    CHECK(next.theta == robot.step(x, applied, tau).theta);
  }
  SECTION("a joint commanded past its position limit stops exactly at it and stays there") {
    x.theta[1] = 1.6;  // shoulder pan, 0.0056 rad below its upper limit
    Vec9 u = Vec9::Zero();
    u[2] = 1.0;
    VecU applied;
    RobotState next = robot.step_within_limits(x, u, tau, applied);
    CHECK(next.theta[1] == 1.6056);
    CHECK(applied[2] == Approx((1.6056 - 1.6) / tau));
    next = robot.step_within_limits(next, u, tau, applied);
    CHECK(next.theta[1] == 1.6056);
    CHECK(applied[2] == 0.0);
    u[2] = -1.0;  // and it moves away freely
    next = robot.step_within_limits(next, u, tau, applied);
    CHECK(applied[2] == -1.0);
    CHECK(next.theta[1] == Approx(1.5056));
  }
  SECTION("a joint that reaches its limit within the step stops on it, never past it, from anywhere short of it") {
    // q + tau (limit - q) / tau rounds past the limit for some q and tau: the state never
    // leaves the range, at either end, and ends within rounding of the limit.
    Engine e(20261218);
    int past = 0;
    for (int i = 0; i < 2000; ++i) {
      const bool up = i % 2 == 0;
      const double limit = up ? l.upper[0] : l.lower[0];
      const double distance = uniform(e, 0.0, 3.0);  // the range is 3.2112 rad
      x.theta[1] = limit + (up ? -1.0 : 1.0) * distance;
      Vec9 u = Vec9::Zero();
      u[2] = (up ? 1.0 : -1.0) * uniform(e, 0.5, 1.256);
      const double t = distance / std::abs(u[2]) * uniform(e, 1.01, 3.0);  // past the limit within the step
      VecU applied;
      const RobotState next = robot.step_within_limits(x, u, t, applied);
      CHECK(next.theta[1] <= l.upper[0]);
      CHECK(next.theta[1] >= l.lower[0]);
      CHECK(std::abs(next.theta[1] - limit) <= 1e-15);
      const double sum = x.theta[1] + t * applied[2];
      past += up ? sum > limit : sum < limit;
    }
    CHECK(past > 0);  // the sum alone passes the limit for some of them
  }
  SECTION("the unicycle's turn rate is bounded by the wheels") {
    const Robot uni = load(BaseModel::unicycle);
    CHECK(uni.limits().max_input[0] == 1.0);
    CHECK(uni.limits().max_input[1] == Approx(2.0 / 0.37476));
  }
}

// ---- Hostile URDFs: every one loads or is refused with a one-line usage error naming the
// file, in a child process so that a crash or a hang fails the case instead of the program.
namespace {

struct Outcome {
  enum Kind { loaded, usage_error, other_error, crashed, timed_out } kind;
  std::string message;  // what() of the error, or the signal
};

Outcome load_in_child(const RobotSpec& spec, unsigned seconds = 10) {
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  if constexpr (uampc::testing::kAllocatorSanitized) {
    static bool warned = false;
    if (!warned) WARN("built with a sanitizer: the children that load hostile URDFs run without their 2 GiB address-space limit (the sanitizer's shadow memory cannot live under it); the time limit stays");
    warned = true;
  }
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::close(fds[0]);
    ::alarm(seconds);
    if constexpr (!uampc::testing::kAllocatorSanitized) {
      rlimit as{};  // unbounded growth ends as bad_alloc rather than swapping
      as.rlim_cur = as.rlim_max = 2UL << 30;
      ::setrlimit(RLIMIT_AS, &as);
    }
    int code = 0;
    std::string message;
    try {
      Robot::load(spec);
    } catch (const Error& e) {
      code = e.kind() == Error::Kind::usage ? 1 : 2;
      message = e.what();
    } catch (const std::exception& e) {
      code = 2;
      message = e.what();
    }
    for (std::size_t at = 0; at < message.size();) {
      const ssize_t w = ::write(fds[1], message.data() + at, message.size() - at);
      if (w <= 0) break;
      at += static_cast<std::size_t>(w);
    }
    ::_exit(code);
  }
  ::close(fds[1]);
  Outcome o{Outcome::loaded, {}};
  char buf[4096];
  for (ssize_t r; (r = ::read(fds[0], buf, sizeof buf)) > 0;) o.message.append(buf, static_cast<std::size_t>(r));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) {
    o.kind = WTERMSIG(status) == SIGALRM ? Outcome::timed_out : Outcome::crashed;
    o.message = fmt::format("signal {}", WTERMSIG(status));
  } else {
    const int code = WEXITSTATUS(status);
    o.kind = code == 0 ? Outcome::loaded : code == 1 ? Outcome::usage_error : Outcome::other_error;
  }
  return o;
}

// Loads or refuses with one line naming the file; returns the message ("" when it loaded).
std::string check_loads_or_refuses(const std::string& name, const std::string& text) {
  RobotSpec spec;
  spec.urdf = write_file(name, text);
  const Outcome o = load_in_child(spec);
  INFO(name << ": " << o.message);
  REQUIRE((o.kind == Outcome::loaded || o.kind == Outcome::usage_error));
  if (o.kind == Outcome::loaded) return {};
  CHECK(o.message.find('\n') == std::string::npos);
  CHECK_THAT(o.message, Catch::StartsWith(spec.urdf.string() + ": "));
  return o.message;
}

// The text with the `nth` occurrence of `from` (counting from 0) replaced by `to`.
std::string replace_nth(std::string text, const std::string& from, const std::string& to, int nth = 0) {
  std::size_t at = text.find(from);
  for (int i = 0; i < nth && at != std::string::npos; ++i) at = text.find(from, at + 1);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

std::string nested(int depth, const std::string& open = "<a>", const std::string& close = "</a>") {
  std::string s;
  for (int i = 0; i < depth; ++i) s += open;
  for (int i = 0; i < depth; ++i) s += close;
  return s;
}

const std::vector<std::string> kChainLinks = {
    "base_link",       "torso_lift_link", "shoulder_pan_link", "shoulder_lift_link", "upperarm_roll_link",
    "elbow_flex_link", "forearm_roll_link", "wrist_flex_link", "wrist_roll_link",   "gripper_link"};

}  // namespace

TEST_CASE("a URDF with a kinematic cycle is refused naming the file and the joint", "[robot][errors][fuzz]") {
  const std::string text = slurp(kShipped);
  SECTION("a cycle below the root, which urdfdom lets through") {
    // shoulder_pan_link hangs from wrist_roll_link: the walk up from the tip never ends.
    const auto msg = check_loads_or_refuses(
        "cycle.urdf", replace_nth(text, "<parent link=\"torso_lift_link\"/>", "<parent link=\"wrist_roll_link\"/>"));
    CHECK_THAT(msg, Catch::Contains("malformed URDF: link '"));
    CHECK_THAT(msg, Catch::Contains("is its own ancestor: joint '"));
  }
  SECTION("base_link below gripper_link, with another root") {
    const auto msg = check_loads_or_refuses(
        "cycle_root.urdf", replace_nth(text, "</robot>",
                                       "<link name='world'/><link name='w2'/>"
                                       "<joint name='loop' type='fixed'><parent link='gripper_link'/>"
                                       "<child link='base_link'/></joint>"
                                       "<joint name='w' type='fixed'><parent link='world'/>"
                                       "<child link='w2'/></joint></robot>"));
    CHECK_THAT(msg, Catch::Contains("malformed URDF: link '"));
    CHECK_THAT(msg, Catch::Contains("is its own ancestor: joint '"));
  }
  SECTION("a cycle through the root, which leaves no root at all") {
    const auto msg = check_loads_or_refuses(
        "no_root.urdf", replace_nth(text, "</robot>",
                                    "<joint name='loop' type='fixed'><parent link='gripper_link'/>"
                                    "<child link='base_link'/></joint></robot>"));
    CHECK_THAT(msg, Catch::Contains("no_root.urdf: malformed URDF"));
    CHECK_THAT(msg, Catch::Contains("the joints form a cycle through the root"));
  }
  SECTION("a link that is the child of two joints") {
    const auto msg = check_loads_or_refuses(
        "two_parents.urdf", replace_nth(text, "</robot>",
                                        "<joint name='extra' type='fixed'>"
                                        "<parent link='gripper_link'/><child link='torso_lift_link'/></joint></robot>"));
    CHECK_THAT(msg, Catch::Contains("malformed URDF: link 'torso_lift_link' is the child of two joints, "
                                    "'extra' and 'torso_lift_joint'"));
  }
  SECTION("through the command line too, with exit status 2") {
    const auto file = write_file(
        "cycle_cli.urdf", replace_nth(text, "<parent link=\"torso_lift_link\"/>", "<parent link=\"wrist_roll_link\"/>"));
    const Run r = run_uampc("kinematics --robot '" + file.string() + "' --joints 0,0,0,0,0,0,0,0");
    CHECK(r.status == 2);
    CHECK_THAT(r.err, Catch::StartsWith("uampc: error: " + file.string() + ": malformed URDF"));
  }
}

TEST_CASE("a URDF nested deeper than 1000 elements is refused before it reaches the parser",
          "[robot][errors][fuzz]") {
  const std::string text = slurp(kShipped);
  const std::string limit_message = "malformed URDF: elements are nested more than 1000 deep";
  // <robot> is one level, so 999 more is the limit.
  CHECK(check_loads_or_refuses("deep999.urdf", replace_nth(text, "</robot>", nested(999) + "</robot>")).empty());
  for (int depth : {1000, 5000, 100000}) {
    CAPTURE(depth);
    CHECK_THAT(check_loads_or_refuses("deep.urdf", replace_nth(text, "</robot>", nested(depth) + "</robot>")),
               Catch::Contains(limit_message));
  }
  // Self-closing elements, comments, CDATA, declarations and quoted '>' and '/' open nothing.
  std::string flat;
  for (int i = 0; i < 5000; ++i) flat += "<a b='/>x>'/><!-- <c> --><![CDATA[<d>]]><?pi <e>?>";
  CHECK(check_loads_or_refuses("flat.urdf", replace_nth(text, "</robot>", flat + "</robot>")).empty());
  // Deep nesting inside a comment is text, not elements.
  CHECK(check_loads_or_refuses("comment.urdf", replace_nth(text, "</robot>", "<!--" + nested(5000) + "--></robot>"))
            .empty());
  // Unclosed tags count too: a file that only opens.
  std::string opens(100000 * 3, ' ');
  for (std::size_t i = 0; i < opens.size(); i += 3) opens.replace(i, 3, "<a>");
  CHECK_THAT(check_loads_or_refuses("opens.urdf", opens), Catch::Contains(limit_message));
  const Run r = run_uampc("kinematics --robot '" + write_file("deep_cli.urdf", "<robot name='r'>" + nested(100000) +
                                                                                "</robot>").string() +
                          "' --joints 0,0,0,0,0,0,0,0");
  CHECK(r.status == 2);
  CHECK_THAT(r.err, Catch::Contains(limit_message));
}

TEST_CASE("fuzzed URDFs load or give a usage error, never crash or hang", "[robot][errors][fuzz]") {
  const std::string text = slurp(kShipped);
  std::vector<std::pair<std::string, std::string>> cases;  // name, text
  // Cycles: each chain link's parent joint re-parented to a link at or below it.
  for (std::size_t j = 1; j < kChainLinks.size(); ++j) {
    const std::string parent = "<parent link=\"" + kChainLinks[j - 1] + "\"/>";
    for (std::size_t below = j; below < kChainLinks.size(); ++below) {
      cases.emplace_back(fmt::format("cycle {} under {}", kChainLinks[j], kChainLinks[below]),
                         replace_nth(text, parent, "<parent link=\"" + kChainLinks[below] + "\"/>"));
    }
  }
  // Missing links: each declaration dropped, or a reference to a link that is not there.
  for (const auto& link : kChainLinks) {
    cases.emplace_back("no link " + link, replace_nth(text, "<link name=\"" + link + "\"/>", ""));
    cases.emplace_back("dangling child " + link, replace_nth(text, "link=\"" + link + "\"", "link=\"ghost\""));
  }
  // Duplicate names: a link declared twice, a joint block twice, two joints with one name.
  for (const auto& link : kChainLinks) {
    cases.emplace_back("duplicate link " + link,
                       replace_nth(text, "</robot>", "<link name=\"" + link + "\"/></robot>"));
  }
  for (int k = 0; k < 9; ++k) {
    const std::size_t start = [&] {
      std::size_t at = text.find("<joint ");
      for (int i = 0; i < k; ++i) at = text.find("<joint ", at + 1);
      return at;
    }();
    const std::size_t end = text.find("</joint>", start) + 8;
    const std::string block = text.substr(start, end - start);
    cases.emplace_back(fmt::format("joint block {} twice", k), replace_nth(text, "</robot>", block + "</robot>"));
    if (k > 0) {
      cases.emplace_back(fmt::format("joint {} named like joint 0", k),
                         replace_nth(text, block, std::regex_replace(block, std::regex("name=\"[^\"]*\""),
                                                                     "name=\"torso_lift_joint\"",
                                                                     std::regex_constants::format_first_only)));
    }
  }
  // Deep nesting at the limit and past it, inside a link and at the top.
  for (int depth : {998, 1001, 3000}) {
    cases.emplace_back(fmt::format("nested {} in a link", depth),
                       replace_nth(text, "<link name=\"base_link\"/>",
                                   "<link name=\"base_link\">" + nested(depth) + "</link>"));
    cases.emplace_back(fmt::format("nested {} before robot", depth), nested(depth) + text);
  }
  // Truncations, every 1/60 of the file.
  for (int k = 0; k < 60; ++k) {
    const std::size_t at = text.size() * static_cast<std::size_t>(k) / 60;
    cases.emplace_back(fmt::format("truncated at {}", at), text.substr(0, at));
  }
  // Random byte changes, from a fixed seed: one to four bytes, anywhere.
  Engine e(derive_seed(base_seed(), 4242));
  for (int k = 0; k < 300; ++k) {
    std::string t = text;
    const int flips = 1 + static_cast<int>(e.next() % 4);
    std::string what;
    for (int f = 0; f < flips; ++f) {
      const std::size_t at = e.next() % t.size();
      const char ch = static_cast<char>(e.next() % 256);
      what += fmt::format(" {}:{:02x}", at, static_cast<unsigned char>(ch));
      t[at] = ch;
    }
    cases.emplace_back("bytes" + what, t);
  }
  REQUIRE(cases.size() > 400);
  int loaded = 0, refused = 0;
  for (const auto& [name, t] : cases) {
    CAPTURE(name);
    (check_loads_or_refuses("fuzz.urdf", t).empty() ? loaded : refused)++;
  }
  // Both outcomes occur: the cases are neither all harmless nor all rejected outright.
  CHECK(loaded > 10);
  CHECK(refused > 100);
}

// ---- Pose candidates (controllers/pose.hpp): configurations on the self-motion manifold.

TEST_CASE("pose candidates hold the end-effector pose to 1e-9 and stay within enforced limits",
          "[robot][pose]") {
  const char* model_name = GENERATE(from_range(std::begin(kModels), std::end(kModels)));
  const Robot robot = load(parse_base_model(model_name));
  REQUIRE(robot.spec().enforce_limits);
  const PlantLimits& l = robot.limits();
  const int K = 16;
  const double reach = 0.3;
  std::array<PoseCandidate, K + 1> out;
  long generated = 0, moved = 0;
  const int count = std::min(config_count(), 100);
  for_random_states(robot, 300, count, [&](const RobotState& x, std::uint64_t seed) {
    CAPTURE(seed, model_name);
    Vec6 s;
    Mat6U J;
    robot.pose_and_jacobian(x, s, J);
    const int n = pose_candidates(robot, x, s, J, K, reach, out);
    REQUIRE(n >= 1);
    CHECK(out[0].index == 0);
    CHECK(out[0].state.theta == x.theta);
    for (int i = 0; i < n; ++i) {
      const PoseCandidate& c = out[static_cast<std::size_t>(i)];
      CAPTURE(i, c.index);
      // The pose is held: by fresh forward kinematics, not only by the candidate's own record.
      CHECK(max_abs(pose_difference(robot.pose(c.state), s)) < 1e-9);
      Vec6 sc;
      Mat6U Jc;
      robot.pose_and_jacobian(c.state, sc, Jc);
      CHECK(sc == c.pose);
      CHECK(Jc == c.jacobian);
      for (int j = 0; j < kArm; ++j) {
        if (!l.limited[static_cast<std::size_t>(j)]) continue;
        CHECK(c.state.theta[1 + j] >= l.lower[j]);
        CHECK(c.state.theta[1 + j] <= l.upper[j]);
      }
      if (i > 0) {
        CHECK(c.index > out[static_cast<std::size_t>(i - 1)].index);
        // A real self-motion: the configuration moved while the pose stayed.
        const double arm = (c.state.theta - x.theta).tail<kArm>().norm();
        moved += arm > 1e-3;
        CHECK(arm < 3 * reach);
      }
    }
    generated += n - 1;
  });
  // Most design points converge onto the pose within the limits.
  CHECK(generated > count * K / 2);
  CHECK(moved > generated / 2);
}

TEST_CASE("pose candidates are the same for the same configuration, and those past a limit are dropped",
          "[robot][pose]") {
  const Robot robot = load();
  Engine e(derive_seed(base_seed(), 301));
  const RobotState x = random_state(robot, e);
  Vec6 s;
  Mat6U J;
  robot.pose_and_jacobian(x, s, J);
  std::array<PoseCandidate, 17> a, b;
  const int na = pose_candidates(robot, x, s, J, 16, 0.25, a);
  const int nb = pose_candidates(robot, x, s, J, 16, 0.25, b);
  REQUIRE(na == nb);
  for (int i = 0; i < na; ++i) {
    const auto I = static_cast<std::size_t>(i);
    CHECK(a[I].index == b[I].index);
    CHECK(a[I].state.theta == b[I].state.theta);
    CHECK(a[I].state.base == b[I].state.base);
  }
  // Storage for the current pose only: nothing else is written.
  std::array<PoseCandidate, 1> one;
  CHECK(pose_candidates(robot, x, s, J, 16, 0.25, one) == 1);
  // A configuration at a joint limit with a huge reach: candidates that break a limit are dropped.
  RobotState edge = x;
  const PlantLimits& l = robot.limits();
  for (int j = 0; j < kArm; ++j)
    if (l.limited[static_cast<std::size_t>(j)]) edge.theta[1 + j] = l.upper[j];
  robot.pose_and_jacobian(edge, s, J);
  std::array<PoseCandidate, 17> c;
  const int nc = pose_candidates(robot, edge, s, J, 16, 1.0, c);
  CHECK(nc < 17);
  for (int i = 1; i < nc; ++i)
    for (int j = 0; j < kArm; ++j)
      if (l.limited[static_cast<std::size_t>(j)]) CHECK(c[static_cast<std::size_t>(i)].state.theta[1 + j] <= l.upper[j]);
}

TEST_CASE("a step through the null space moves the end effector only to second order", "[robot][pose]") {
  const Robot robot = load();
  const double tau = 0.1;
  for_random_states(robot, 302, std::min(config_count(), 200), [&](const RobotState& x, std::uint64_t seed) {
    CAPTURE(seed);
    Vec6 s;
    Mat6U J;
    robot.pose_and_jacobian(x, s, J);
    Engine e(seed ^ 0x5eed);
    Vec9 u, g;  // an MPC input, and a joint-space pull toward some target
    for (int i = 0; i < kInput; ++i) {
      u[i] = uniform(e, -0.3, 0.3);
      g[i] = i < 2 ? 0.0 : uniform(e, -0.3, 0.3);
    }
    const Mat9 N = null_space_projector(J);
    const Vec9 n = N * g;
    CHECK(max_abs(J * n) < 1e-12 * (1 + n.norm()));
    CHECK(max_abs(N * N - N) < 1e-12);
    // The end effector with and without the null-space input, for a step scaled by eps: the
    // difference quarters when eps halves (second order), where any other input of the same
    // size halves it (first order).
    Vec9 m = Vec9::Zero();
    m[2] = n.norm();  // the first arm joint alone: not in the null space
    auto gap = [&](const Vec9& extra, double eps) {
      const RobotState with = robot.step(x, eps * (u + extra), tau);
      const RobotState without = robot.step(x, eps * u, tau);
      return pose_difference(robot.pose(with), robot.pose(without)).norm();
    };
    const double r_null = gap(n, 0.02) / gap(n, 0.01);
    const double r_other = gap(m, 0.02) / gap(m, 0.01);
    CHECK(r_null == Approx(4.0).epsilon(0.1));
    CHECK(r_other == Approx(2.0).epsilon(0.1));
  });
}

TEST_CASE("manipulability is Yoshikawa's measure of the position rows", "[robot][pose]") {
  Mat69 J = Mat69::Zero();
  J(0, 2) = 2.0;
  J(1, 3) = 3.0;
  J(2, 4) = 0.5;
  J(3, 5) = 100.0;  // orientation rows do not count
  CHECK(manipulability(J) == Approx(3.0).epsilon(1e-14));
  J(2, 4) = 0.0;  // a position direction lost: singular
  CHECK(manipulability(J) == 0.0);
  const Robot robot = load();
  for_random_states(robot, 303, 50, [&](const RobotState& x, std::uint64_t seed) {
    CAPTURE(seed);
    Vec6 s;
    Mat6U Jx;
    robot.pose_and_jacobian(x, s, Jx);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jx.topRows<3>());
    const auto sv = svd.singularValues();
    CHECK(manipulability(Jx) == Approx(sv[0] * sv[1] * sv[2]).epsilon(1e-10));
    const auto basis = null_space_basis(Jx);
    CHECK(max_abs(Jx * basis) < 1e-12);
    CHECK(max_abs(basis.transpose() * basis - Eigen::Matrix3d::Identity()) < 1e-12);
  });
}

// ---------------------------------------------------------------------------------------
// The description apart from the URDF, and the plant

namespace {

Mat3 rpy_matrix(double roll, double pitch, double yaw) {  // URDF: Rz(yaw) Ry(pitch) Rx(roll)
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .toRotationMatrix();
}

// The tip in the world, composed link by link with Eigen: base, then per joint its origin
// and its motion, then the tip's fixed transform. Independent of robot.cpp's folding.
Eigen::Isometry3d compose_tip(const ChainDescription& d, const RobotState& x) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() << x.base[0], x.base[1], 0.0;
  t.linear() = Eigen::AngleAxisd(x.theta[0], Vec3::UnitZ()).toRotationMatrix();
  for (std::size_t i = 0; i < d.joints.size(); ++i) {
    const ChainJoint& j = d.joints[i];
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    origin.linear() = j.origin_rotation;
    origin.translation() = j.origin_translation;
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    const double q = x.theta[static_cast<Eigen::Index>(i) + 1];
    if (j.type == JointType::prismatic) motion.translation() = q * j.axis;
    else motion.linear() = Eigen::AngleAxisd(q, j.axis).toRotationMatrix();
    t = t * origin * motion;
  }
  Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();
  tip.linear() = d.tip_rotation;
  tip.translation() = d.tip_translation;
  return t * tip;
}

// A planar arm: seven revolute joints about z, each link along x.
ChainDescription planar_arm() {
  ChainDescription d;
  d.root = "base";
  d.tip = "hand";
  const double lengths[] = {0.0, 0.3, 0.25, 0.2, 0.15, 0.1, 0.05};
  for (int i = 0; i < kArm; ++i) {
    ChainJoint j;
    j.name = fmt::format("q{}", i + 1);
    j.origin_translation = i == 0 ? Vec3(0.0, 0.0, 0.5) : Vec3(lengths[i], 0.0, 0.0);
    j.lower = -2.0;
    j.upper = 2.0;
    j.max_velocity = 1.5;
    d.joints.push_back(j);
  }
  d.tip_translation = Vec3(0.12, 0.0, 0.0);
  return d;
}

// Every other path of the kinematics: axes off the frame axes and negative, turned origins,
// a prismatic and a continuous joint, and a turned tip.
ChainDescription tilted_arm() {
  ChainDescription d;
  d.root = "base";
  d.tip = "hand";
  struct J {
    JointType type;
    Vec3 xyz, rpy, axis;
  };
  const J joints[] = {
      {JointType::revolute, {0.1, 0, 0.3}, {0, 0, 0}, {0, 0, 1}},
      {JointType::revolute, {0.05, 0.02, 0.1}, {0.3, -0.2, 0.1}, {0.6, 0, 0.8}},
      {JointType::continuous, {0.2, 0, 0}, {0, 0.5, 0}, {0, -1, 0}},
      {JointType::prismatic, {0, 0.1, 0.05}, {-0.4, 0, 0.7}, {0.48, 0.6, 0.64}},
      {JointType::revolute, {0.15, -0.05, 0}, {0, 0, 0}, {-1, 0, 0}},
      {JointType::revolute, {0.1, 0, 0.02}, {1.1, 0.2, -0.3}, {0, 0.28, 0.96}},
      {JointType::continuous, {0.08, 0, 0}, {0, 0, 0}, Vec3(1, 1, 1).normalized()},
  };
  for (int i = 0; i < kArm; ++i) {
    const J& s = joints[i];
    ChainJoint j;
    j.name = fmt::format("j{}", i);
    j.type = s.type;
    j.origin_rotation = rpy_matrix(s.rpy[0], s.rpy[1], s.rpy[2]);
    j.origin_translation = s.xyz;
    j.axis = s.axis;
    if (s.type != JointType::continuous) j.lower = -2.0, j.upper = 2.0;
    j.max_velocity = 1.0;
    d.joints.push_back(j);
  }
  d.tip_rotation = rpy_matrix(0.2, 0.3, -0.5);
  d.tip_translation = Vec3(0.12, 0.01, -0.02);
  return d;
}

// A random configuration for a description-built robot (theta within +-2, base in 10 m).
RobotState random_description_state(Engine& e) {
  RobotState x;
  for (int i = 0; i < kTheta; ++i) x.theta[i] = uniform(e, -2.0, 2.0);
  x.base << uniform(e, -5, 5), uniform(e, -5, 5);
  return x;
}

}  // namespace

TEST_CASE("a Robot built from a hand-written description, without a URDF, has the kinematics by hand",
          "[robot][description]") {
  RobotSpec spec;  // only the base settings are read
  spec.urdf = "/nonexistent.urdf";
  const char* model_name = GENERATE(from_range(std::begin(kModels), std::end(kModels)));
  spec.base_model = parse_base_model(model_name);

  SECTION("a planar arm: the tip by the sum of its links") {
    const ChainDescription d = planar_arm();
    const Robot robot = Robot::from_description(d, spec);
    CHECK(robot.joints()[3].name == "q4");
    CHECK(robot.joints()[3].max_velocity == 1.5);
    CHECK(robot.limits().max_input[5] == 1.5);
    CHECK(robot.limits().upper[6] == 2.0);
    const double lengths[] = {0.3, 0.25, 0.2, 0.15, 0.1, 0.05, 0.12};  // link k+1 after joint k, then the tip
    for (int n = 0; n < 200; ++n) {
      Engine e(derive_seed(base_seed(), 1300, static_cast<std::uint64_t>(n)));
      const RobotState x = random_description_state(e);
      CAPTURE(n, model_name);
      double angle = x.theta[0], px = x.base[0], py = x.base[1];
      for (int k = 0; k < kArm; ++k) {
        angle += x.theta[k + 1];
        px += lengths[k] * std::cos(angle);
        py += lengths[k] * std::sin(angle);
      }
      const Vec6 s = robot.pose(x);
      CHECK(std::abs(s[0] - px) < 1e-12);
      CHECK(std::abs(s[1] - py) < 1e-12);
      CHECK(std::abs(s[2] - 0.5) < 1e-12);
      CHECK(std::abs(s[3]) < 1e-12);
      CHECK(std::abs(s[4]) < 1e-12);
      CHECK(std::abs(wrap_angle(s[5] - angle)) < 1e-12);
    }
  }
  SECTION("tilted axes, turned frames, a prismatic joint: the composed transforms and FD Jacobian") {
    const ChainDescription d = tilted_arm();
    const Robot robot = Robot::from_description(d, spec);
    CHECK(robot.joints()[2].continuous);
    CHECK_FALSE(robot.limits().limited[2]);
    CHECK(robot.limits().limited[3]);
    int checked = 0;
    for (std::uint64_t n = 0; checked < 300; ++n) {
      Engine e(derive_seed(base_seed(), 1310, n));
      const RobotState x = random_description_state(e);
      if (!away_from_gimbal_lock(robot, x)) continue;
      ++checked;
      CAPTURE(n, model_name);
      const Eigen::Isometry3d want = compose_tip(d, x), got = robot.tip_transform(x);
      CHECK(max_abs(got.translation() - want.translation()) < 1e-12);
      CHECK(max_abs(got.linear() - want.linear()) < 1e-12);
      Vec6 s;
      Mat6U jac;
      robot.pose_and_jacobian(x, s, jac);
      const double h = 1e-6;
      for (int k = 0; k < kInput; ++k) {
        CAPTURE(k);
        const Vec9 u = Vec9::Unit(k);
        const Vec6 fd =
            pose_difference(robot.pose(robot.step(x, u, h)), robot.pose(robot.step(x, -u, h))) / (2 * h);
        CHECK(max_abs(fd - jac.col(k)) < 1e-6);
      }
    }
  }
  SECTION("a description it cannot use is refused") {
    ChainDescription d = planar_arm();
    d.joints.clear();
    CHECK_THROWS_WITH(Robot::from_description(d, spec),
                      "the chain base -> hand has no actuated joint; at least 1 is needed (at most 12)");
    d = planar_arm();
    d.joints[2].axis = Vec3(0.0, 0.0, 2.0);
    CHECK_THROWS_WITH(Robot::from_description(d, spec), Catch::Contains("joint 'q3' needs a unit axis"));
  }
}

TEST_CASE("the description read from data/fetch.urdf builds the Robot that Robot::load builds",
          "[robot][description]") {
  RobotSpec spec;
  spec.urdf = kShipped;
  const ChainDescription d = read_urdf(spec);
  CHECK(d.source == kShipped);
  CHECK(d.root == "base_link");
  CHECK(d.tip == "gripper_link");
  REQUIRE(d.joints.size() == static_cast<std::size_t>(kArm));
  CHECK(d.joints[0].name == "shoulder_pan_joint");
  CHECK(d.joints[2].type == JointType::continuous);  // upperarm roll
  CHECK(std::isinf(d.joints[2].upper));
  const Robot built = Robot::from_description(d, spec), loaded = Robot::load(spec);
  for (int j = 0; j < kArm; ++j) CHECK(built.joints()[j].name == loaded.joints()[j].name);
  CHECK(built.limits().max_input == loaded.limits().max_input);
  CHECK(built.limits().lower == loaded.limits().lower);
  CHECK(built.limits().upper == loaded.limits().upper);
  for_random_states(
      loaded, 1320, 500,
      [&](const RobotState& x, std::uint64_t seed) {
        CAPTURE(seed);
        Vec6 sa, sb;
        Mat6U ja, jb;
        built.pose_and_jacobian(x, sa, ja);
        loaded.pose_and_jacobian(x, sb, jb);
        CHECK(sa == sb);  // bit for bit
        CHECK(ja == jb);
        CHECK(built.tip_transform(x).matrix() == loaded.tip_transform(x).matrix());
      },
      false);
}

namespace {

std::unique_ptr<Plant> kinematic_plant(const Robot& robot, bool enforce_limits) {
  RobotSpec settings = robot.spec();
  settings.plant = "kinematic";
  settings.enforce_limits = enforce_limits;
  return make_plant(robot, settings);
}

}  // namespace

TEST_CASE("the kinematic plant with limits ignored is Robot::step bit for bit", "[robot][plant]") {
  const char* model_name = GENERATE(from_range(std::begin(kModels), std::end(kModels)));
  const Robot robot = load(parse_base_model(model_name));
  const auto plant = kinematic_plant(robot, false);
  CHECK(plant->diagnostics().empty());
  for_random_states(
      robot, 1330, 200,
      [&](const RobotState& x0, std::uint64_t seed) {
        CAPTURE(seed, model_name);
        Engine e(seed ^ 0x9e3779b9ULL);
        plant->reset(x0);
        RobotState x = x0;
        for (int t = 0; t < 5; ++t) {
          Vec9 u;
          for (int k = 0; k < kInput; ++k) u[k] = uniform(e, -4.0, 4.0);  // past every limit
          VecU executed = VecU::Constant(kInput, std::numeric_limits<double>::quiet_NaN());
          CHECK_FALSE(plant->step(u, 0.1, executed, {}));
          x = robot.step(x, u, 0.1);
          CHECK(executed == u);
          CHECK(plant->state().theta == x.theta);
          CHECK(plant->state().base == x.base);
        }
      },
      false);
}

TEST_CASE("the kinematic plant with limits enforced advances by the executed input, not the commanded one",
          "[robot][plant][limits]") {
  const Robot robot = load();
  const auto plant = kinematic_plant(robot, true);
  const double tau = 0.1;
  RobotState x0 = default_initial_state();
  x0.theta[1] = 1.6;  // shoulder pan, 0.0056 rad below its upper limit 1.6056
  VecU executed;

  SECTION("an arm joint: clipped to its velocity limit, then stopped at its position limit") {
    Vec9 u = Vec9::Zero();
    u[3] = -3.0;  // shoulder lift, velocity limit 1.454 rad/s, far from its position limits
    plant->reset(x0);
    CHECK(plant->step(u, tau, executed, {}));
    CHECK(executed[3] == -1.454);
    CHECK(plant->state().theta[2] == x0.theta[2] + tau * executed[3]);
    CHECK(plant->state().theta[2] != x0.theta[2] + tau * u[3]);
    CHECK(plant->state().theta == robot.step(x0, executed, tau).theta);

    u = Vec9::Zero();
    u[2] = 1.0;  // shoulder pan towards its upper limit
    plant->reset(x0);
    CHECK(plant->step(u, tau, executed, {}));
    CHECK(plant->state().theta[1] == 1.6056);
    CHECK(executed[2] == Approx((1.6056 - 1.6) / tau));
    CHECK(std::abs(plant->state().theta[1] - (x0.theta[1] + tau * executed[2])) < 1e-15);
  }
  SECTION("the base: the wheel speeds clipped, the base moved by the clipped speeds") {
    Vec9 u = Vec9::Zero();
    u[0] = 3.0;
    u[1] = 2.5;  // both past the 1 m/s limit: the base drives straight at 1 m/s
    plant->reset(x0);
    CHECK(plant->step(u, tau, executed, {}));
    CHECK(executed[0] == 1.0);
    CHECK(executed[1] == 1.0);
    const RobotState want = robot.step(x0, executed, tau);
    CHECK(plant->state().base == want.base);
    CHECK(plant->state().theta == want.theta);
    CHECK(std::abs(plant->state().base[0] - (x0.base[0] + tau * 1.0)) < 1e-15);
    CHECK(plant->state().base != robot.step(x0, u, tau).base);
  }
  SECTION("no limit acting: the unlimited step, and false") {
    const Vec9 u = Vec9::Constant(0.01);
    plant->reset(x0);
    CHECK_FALSE(plant->step(u, tau, executed, {}));
    CHECK(executed == u);
    CHECK(plant->state().theta == robot.step(x0, u, tau).theta);
    CHECK(plant->state().base == robot.step(x0, u, tau).base);
  }
}

TEST_CASE("a plant's reset restores the initial state, and the same inputs give the same states again",
          "[robot][plant]") {
  const Robot robot = load();
  const bool enforce = GENERATE(false, true);
  const auto plant = kinematic_plant(robot, enforce);
  RobotState x0 = default_initial_state();
  x0.base << 0.3, -0.2;
  plant->reset(x0);
  CHECK(plant->state().theta == x0.theta);
  CHECK(plant->state().base == x0.base);
  const Vec9 u = (Vec9() << 2.0, -1.5, 0.8, -0.4, 2.0, 0.3, -0.7, 0.2, 0.5).finished();
  VecU executed;
  std::vector<RobotState> first;
  for (int t = 0; t < 20; ++t) {
    plant->step(u, 0.1, executed, {});
    first.push_back(plant->state());
  }
  CHECK(plant->state().theta != x0.theta);
  plant->reset(x0);
  CHECK(plant->state().theta == x0.theta);
  CHECK(plant->state().base == x0.base);
  for (int t = 0; t < 20; ++t) {
    plant->step(u, 0.1, executed, {});
    CHECK(plant->state().theta == first[static_cast<std::size_t>(t)].theta);
    CHECK(plant->state().base == first[static_cast<std::size_t>(t)].base);
  }
}

TEST_CASE("plant kinds: kinematic is the default, mujoco the other, and an unknown kind is refused", "[robot][plant]") {
  REQUIRE(!plant_kinds().empty());
  CHECK(plant_kinds().front().kind == "kinematic");
  CHECK(RobotSpec{}.plant == "kinematic");
  CHECK(plant_kind_names() == std::vector<std::string>{"kinematic", "mujoco"});
  const Robot robot = load();
  RobotSpec settings = robot.spec();
  settings.plant = "bullet";
  CHECK_THROWS_WITH(make_plant(robot, settings),
                    "robot.plant: unknown plant kind 'bullet': expected kinematic, mujoco");
}

namespace {

const std::filesystem::path kMujocoModel = std::filesystem::path(UAMPC_SOURCE_DIR) / "data/fetch_mujoco.xml";

RobotSpec mujoco_settings(const Robot& robot) {
  RobotSpec s = robot.spec();
  s.plant = "mujoco";
  s.mujoco.model = kMujocoModel;
  return s;
}

}  // namespace

TEST_CASE("the MuJoCo model's end-effector site is uampc's forward kinematics at 200 random configurations",
          "[robot][plant][mujoco]") {
  const Robot robot = load();
  const auto model = load_mujoco_model(robot, mujoco_settings(robot));
  double worst = 0.0;
  for_random_states(
      robot, 1700, 200,
      [&](const RobotState& x, std::uint64_t seed) {
        CAPTURE(seed);
        const Eigen::Isometry3d a = mujoco_site_transform(*model, x), b = robot.tip_transform(x);
        const double gap = std::max(max_abs(a.translation() - b.translation()), max_abs(a.linear() - b.linear()));
        worst = std::max(worst, gap);
        CHECK(gap <= 1e-12);
      },
      false);
  CHECK(worst > 0.0);  // two computations, not one: they agree to rounding
}

TEST_CASE("the MuJoCo plant at rest: zero input with gravity off holds still, gravity on pulls the arm down",
          "[robot][plant][mujoco]") {
  const Robot robot = load();
  RobotSpec settings = mujoco_settings(robot);
  RobotState x0 = default_initial_state();
  x0.base << 0.4, -0.3;
  x0.theta[0] = 0.7;
  VecU executed;
  std::array<double, 10> diagnostics{};  // 3, then the 7 joints' torques
  SECTION("gravity off: the state is the initial one, exactly, and nothing is executed") {
    settings.mujoco.gravity = false;
    const auto plant = make_plant(robot, settings);
    REQUIRE(plant->diagnostics().size() == diagnostics.size());
    plant->reset(x0);
    for (int t = 0; t < 20; ++t) {
      CHECK_FALSE(plant->step(Vec9::Zero(), 0.1, executed, diagnostics));
      CHECK(plant->state().theta == x0.theta);
      CHECK(plant->state().base == x0.base);
      CHECK(executed == Vec9::Zero());
      CHECK(diagnostics[0] == 0.0);  // no torque
      CHECK(diagnostics[1] == 0.0);  // no velocity error
    }
    // Nothing moved, so no servo did any work; no torque was spent.
    std::array<double, 2> measures{-1.0, -1.0};
    REQUIRE(plant->measures().size() == measures.size());
    plant->trial_measures(measures);
    CHECK(measures[0] == 0.0);  // torque_rms
    CHECK(measures[1] == 0.0);  // actuator_work
  }
  SECTION("gravity on (the default): the shoulder and elbow sag, the servos push back") {
    REQUIRE(settings.mujoco.gravity);
    const auto plant = make_plant(robot, settings);
    plant->reset(x0);
    plant->step(Vec9::Zero(), 0.1, executed, diagnostics);
    // shoulder_lift and elbow_flex turn about y: positive is down for an arm held out.
    CHECK(plant->state().theta[2] > x0.theta[2] + 1e-4);
    CHECK(diagnostics[0] > 10.0);  // N m of servo torque holding the arm
    CHECK(diagnostics[1] > 0.0);
    // Each joint's torque: the shoulder and elbow lift against the sag (negative about y);
    // the mean torques' norm is at most the RMS of their norm.
    const DiagnosticList& declared = plant->diagnostics();
    REQUIRE(declared[3].name == "torque_shoulder_pan_joint");
    REQUIRE(declared[4].name == "torque_shoulder_lift_joint");
    REQUIRE(declared[6].name == "torque_elbow_flex_joint");
    CHECK(diagnostics[4] < -10.0);  // shoulder lift
    CHECK(diagnostics[6] < 0.0);    // elbow flex
    double sq = 0.0;
    for (std::size_t i = 3; i < 10; ++i) sq += diagnostics[i] * diagnostics[i];
    CHECK(std::sqrt(sq) <= diagnostics[0] * (1 + 1e-12));
    // The trial's torque is that step's; the servos braked the sag, which is work.
    std::array<double, 2> measures{};
    plant->trial_measures(measures);
    CHECK(measures[0] == Approx(diagnostics[0]).epsilon(1e-12));
    CHECK(measures[1] > 0.0);
    // A new trial starts its sums afresh.
    plant->reset(x0);
    plant->trial_measures(measures);
    CHECK(measures[0] == 0.0);
    CHECK(measures[1] == 0.0);
    // The base servos hold the base against the arm's pull, to their velocity error.
    CHECK(max_abs(plant->state().base - x0.base) < 1e-4);
  }
}

TEST_CASE("the MuJoCo plant follows a held command at its gain's lag and reports the rate it executed",
          "[robot][plant][mujoco]") {
  const Robot robot = load();
  RobotSpec settings = mujoco_settings(robot);
  settings.mujoco.gravity = false;
  const RobotState x0 = default_initial_state();
  Vec9 u = Vec9::Zero();
  u[0] = 0.2, u[1] = 0.3;  // forward 0.25 m/s, turning at 0.1 / W
  u[2] = 0.05;             // shoulder pan
  u[4] = 0.05;             // upper-arm roll
  VecU executed;
  std::array<double, 3> diagnostics{};
  const auto plant = make_plant(robot, settings);
  plant->reset(x0);
  for (int t = 0; t < 10; ++t) plant->step(u, 0.1, executed, diagnostics);
  // After the servos settled, a step executes the command to the servos' steady error
  // (the torque the turning base's inertial forces and the damping need, over kv): a few
  // percent, not zero.
  for (const int i : {0, 1, 2, 4}) {
    INFO("input " << i);
    CHECK(executed[i] == Approx(u[i]).epsilon(0.05));
  }
  CHECK(executed[2] != u[2]);
  CHECK(executed[3] == Approx(0.0).margin(1e-3));
  // The executed input moves the kinematic plant from the last state to this one.
  const RobotState before = plant->state();
  plant->step(u, 0.1, executed, diagnostics);
  const RobotState kinematic = robot.step(before, executed, 0.1);
  CHECK(max_abs(kinematic.theta - plant->state().theta) < 1e-12);
  // The base slips sideways only as far as the lateral servo yields to the turn's
  // centripetal force (about 7 N against kv = 10235 N s/m: 7e-4 m/s, 7e-5 m a step).
  CHECK(max_abs(kinematic.base - plant->state().base) < 1.5e-4);
}

TEST_CASE("a saturated MuJoCo servo pushes with its whole limit, and a joint at its range counts as limited",
          "[robot][plant][mujoco]") {
  const Robot robot = load();
  RobotSpec settings = mujoco_settings(robot);
  settings.mujoco.gravity = false;
  VecU executed;
  std::array<double, 3> diagnostics{};
  // The wrist roll commanded far beyond what it can reach in a step: its servo is at its
  // force limit throughout, so the motion does not depend on the gain (a saturated servo
  // whose velocity dependence were kept would push with limit x I / (I + dt kv): much less,
  // and less at a higher gain).
  settings.enforce_limits = false;
  std::vector<double> rates;
  for (const double gain : {1.0, 4.0}) {
    settings.mujoco.servo_gain = gain;
    const auto plant = make_plant(robot, settings);
    plant->reset(default_initial_state());
    Vec9 u = Vec9::Zero();
    u[8] = 1e4;  // rad/s
    CHECK(plant->step(u, 0.1, executed, diagnostics));
    CHECK(diagnostics[2] == 1.0);
    rates.push_back(executed[8]);
  }
  INFO("wrist roll's mean rate over the step at gains 1 and 4: " << rates[0] << ", " << rates[1]);
  CHECK(rates[0] > 1.0);  // rad/s: far from rest, far below the command
  CHECK(rates[1] == Approx(rates[0]).epsilon(0.02));

  // The wrist flex 2 mrad below its upper range, commanded up at 0.05 rad/s (half the
  // 0.1 rad/s at which its servo saturates): the step reaches the range, MuJoCo's limit
  // stops the joint, and the step reports a limit as acting; the same command mid-range
  // reports none.
  settings = mujoco_settings(robot);
  settings.mujoco.gravity = false;
  const PlantLimits limits = robot.limits();
  REQUIRE(limits.limited[5]);
  for (const bool at_range : {true, false}) {
    INFO((at_range ? "at the range" : "mid-range"));
    const auto plant = make_plant(robot, settings);
    RobotState x0 = default_initial_state();
    x0.theta[6] = at_range ? limits.upper[5] - 0.002 : 0.0;
    plant->reset(x0);
    Vec9 u = Vec9::Zero();
    u[7] = 0.05;
    CHECK(plant->step(u, 0.1, executed, diagnostics) == at_range);
    CHECK(diagnostics[2] < 1.0);  // no servo at its force limit
  }
}

TEST_CASE("the human coupled by a spring pulls the tip towards the hand and reports the force", "[robot][plant][mujoco]") {
  const Robot robot = load();
  RobotSpec settings = mujoco_settings(robot);
  settings.mujoco.gravity = false;
  const RobotState x0 = default_initial_state();
  const Vec6 tip = robot.pose(x0);
  Vec6 hand = tip;
  hand[0] += 0.01;  // 1 cm ahead of the tip, held there
  VecU executed;
  std::array<double, 7> diagnostics{};

  settings.mujoco.coupling = "none";
  const auto uncoupled = make_plant(robot, settings);
  CHECK(uncoupled->diagnostics().size() == 3 + 7);
  uncoupled->reset(x0);
  uncoupled->human_moves(hand, hand);
  uncoupled->step(Vec9::Zero(), 0.1, executed, std::span<double>(diagnostics).first(3));
  CHECK(uncoupled->state().theta == x0.theta);  // the hand does not act on the robot

  settings.mujoco.coupling = "spring";
  const auto plant = make_plant(robot, settings);
  const DiagnosticList& declared = plant->diagnostics();
  REQUIRE(declared.size() == 7 + 7);
  CHECK(declared[3].name == "interaction_x");
  CHECK(declared[6].name == "interaction_force");
  CHECK(declared[7].name == "torque_" + robot.joints()[0].name);
  plant->reset(x0);
  // Without a hand given the spring is slack: nothing moves.
  plant->step(Vec9::Zero(), 0.1, executed, diagnostics);
  CHECK(plant->state().theta == x0.theta);
  CHECK(diagnostics[6] == 0.0);
  plant->human_moves(hand, hand);
  plant->step(Vec9::Zero(), 0.1, executed, diagnostics);
  // The servos (commanded to rest) yield a little: the tip moves towards the hand, and the
  // force is the spring's 300 N/m x 1 cm, less what the tip gained.
  const Vec6 moved = robot.pose(plant->state());
  CHECK(moved[0] > tip[0] + 1e-7);
  CHECK(moved[0] < hand[0]);
  CHECK(diagnostics[3] == Approx(3.0).epsilon(0.05));
  CHECK(std::abs(diagnostics[4]) < 0.1);
  CHECK(std::abs(diagnostics[5]) < 0.1);
  CHECK(diagnostics[6] == Approx(std::sqrt(diagnostics[3] * diagnostics[3] + diagnostics[4] * diagnostics[4] +
                                           diagnostics[5] * diagnostics[5]))
                              .epsilon(0.01));
  // Stiffer, more force for the same offset.
  settings.mujoco.stiffness = 600.0;
  const auto stiffer = make_plant(robot, settings);
  stiffer->reset(x0);
  stiffer->human_moves(hand, hand);
  std::array<double, 7> more{};
  stiffer->step(Vec9::Zero(), 0.1, executed, more);
  CHECK(more[3] == Approx(2 * diagnostics[3]).epsilon(0.05));
}

TEST_CASE("physics steps per control step: a timestep must divide tau", "[robot][plant][mujoco]") {
  CHECK(physics_steps_per_control_step(0.1, 0.002) == 50);
  CHECK(physics_steps_per_control_step(0.1, 0.001) == 100);
  CHECK(physics_steps_per_control_step(0.1, 0.1) == 1);
  CHECK(physics_steps_per_control_step(0.1, 0.003) == 0);
  CHECK(physics_steps_per_control_step(0.1, 0.2) == 0);
  CHECK(physics_steps_per_control_step(0.1, 0.0) == 0);
  CHECK(physics_steps_per_control_step(0.05, 0.002) == 25);
  // More than 2^31 physics steps per control step is counted, not wrapped round (fixes
  // #29.4: 1e-11 once gave a negative count, which ran no physics step at all).
  CHECK(physics_steps_per_control_step(0.1, 1e-11) == 10'000'000'000LL);
  CHECK(physics_steps_per_control_step(0.1, 5e-11) == 2'000'000'000LL);
  CHECK(physics_steps_per_control_step(0.1, 1e-300) == 0);  // past 2^53: whether it divides is unknown
  STATIC_REQUIRE(kMaxPhysicsStepsPerControlStep < std::numeric_limits<int>::max());
}

TEST_CASE("a stop request ends a MuJoCo control step of many physics steps (fixes #29.8)", "[robot][plant][mujoco]") {
  const Robot robot = load();
  RobotSpec settings = mujoco_settings(robot);
  settings.mujoco.timestep = 1e-7;  // 10^6 physics steps per control step: seconds of computing
  const auto plant = make_plant(robot, settings);
  std::atomic<bool> stop{true};
  plant->watch_stop(&stop);
  plant->reset(default_initial_state());
  VecU executed;
  const auto start = std::chrono::steady_clock::now();
  CHECK_THROWS_AS(plant->step(Vec9::Zero(), 0.1, executed, {}), StopRequested);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(1));  // after 1024 of them
}

TEST_CASE("a MuJoCo model that is not the robot, or not a model, is refused naming the file", "[robot][plant][mujoco]") {
  const Robot robot = load();
  const auto dir = std::filesystem::temp_directory_path() / ("uampc_mujoco_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string good = slurp(kMujocoModel);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    RobotSpec s = mujoco_settings(robot);
    s.mujoco.model = dir / name;
    return s;
  };
  auto replace = [&](std::string text, const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    REQUIRE(at != std::string::npos);
    return text.replace(at, from.size(), to);
  };
  using Catch::Matchers::Contains;
  RobotSpec s = write("broken.xml", good.substr(0, good.size() / 2));
  CHECK_THROWS_WITH(load_mujoco_model(robot, s), Contains("robot.mujoco.model: " + s.mujoco.model.string() + ": MuJoCo: "));
  s = write("moved.xml", replace(good, "pos=\"0.219 0 0\"", "pos=\"0.22 0 0\""));
  CHECK_THROWS_WITH(load_mujoco_model(robot, s), Contains("end-effector site is") && Contains("the same chain"));
  s = write("nosite.xml", replace(good, "<site name=\"end_effector\"/>", ""));
  CHECK_THROWS_WITH(load_mujoco_model(robot, s), Contains("no site 'end_effector'"));
  s = write("motor.xml", replace(good, "<velocity name=\"wrist_roll_joint\" joint=\"wrist_roll_joint\" kv=\"73.6\"",
                                 "<motor name=\"wrist_roll_joint\" joint=\"wrist_roll_joint\""));
  CHECK_THROWS_WITH(load_mujoco_model(robot, s), Contains("joint 'wrist_roll_joint' must be a <velocity> servo"));
  s = mujoco_settings(robot);
  s.mujoco.model = dir / "absent.xml";
  CHECK_THROWS_WITH(load_mujoco_model(robot, s), Contains("absent.xml: file not found"));
  // A torso locked elsewhere is another chain than the model's.
  const Robot raised = load(BaseModel::differential_drive, kShipped, 0.1);
  CHECK_THROWS_WITH(load_mujoco_model(raised, mujoco_settings(raised)), Contains("the same locked joints"));

  // A joint the description does not have, between the root and the tip, is refused
  // naming the file and the joint (fixes #29.5: at its rest position it leaves the tip
  // where the kinematics put it, so only the model's structure shows it).
  const std::string roll = "<joint name=\"wrist_roll_joint\" type=\"hinge\" axis=\"1 0 0\" damping=\"5\"/>";
  s = write("extra_hinge.xml", replace(good, roll, roll + "<joint name=\"extra_joint\" type=\"hinge\" axis=\"0 1 0\"/>"));
  CHECK_THROWS_WITH(load_mujoco_model(robot, s), Contains("robot.mujoco.model: " + s.mujoco.model.string()) &&
                                                     Contains("the hinge joint 'extra_joint'") &&
                                                     Contains("the same chain"));
  const std::string tip = "<site name=\"end_effector\"/>";
  s = write("extra_slide.xml", replace(good, tip, "<joint name=\"slider\" type=\"slide\" axis=\"1 0 0\"/>" + tip));
  CHECK_THROWS_WITH(load_mujoco_model(robot, s), Contains("the slide joint 'slider' (body 'gripper_link')"));
  // Two joints of the chain in another order are another chain.
  const std::string lift = "<joint name=\"shoulder_lift_joint\"", pan = "<joint name=\"shoulder_pan_joint\"";
  std::string swapped = replace(replace(good, lift, "<joint name=\"PLACEHOLDER\""), pan, lift);
  s = write("swapped.xml", replace(swapped, "<joint name=\"PLACEHOLDER\"", pan));
  CHECK_THROWS_WITH(load_mujoco_model(robot, s), Contains("not the chain's order"));
  // A joint off the chain (a finger beyond the tip's body) does not move the tip: accepted,
  // the identity check having moved it at random.
  const std::string finger = "<body name=\"finger\" pos=\"0 0.05 0\"><joint name=\"finger_joint\" type=\"slide\" "
                             "axis=\"0 1 0\" limited=\"true\" range=\"0 0.05\"/><inertial pos=\"0 0 0\" mass=\"0.05\" "
                             "diaginertia=\"1e-5 1e-5 1e-5\"/></body>";
  s = write("finger.xml", replace(good, tip, tip + finger));
  CHECK_NOTHROW(load_mujoco_model(robot, s));
  // ... but an actuator on it is not one of the plant's servos.
  const std::string actuators = "<actuator>";
  s = write("finger_motor.xml", replace(replace(good, tip, tip + finger), actuators,
                                        actuators + "<motor name=\"finger_motor\" joint=\"finger_joint\"/>"));
  CHECK_THROWS_WITH(load_mujoco_model(robot, s), Contains("the actuator 'finger_motor' is not one of the plant's servos"));
  // A second actuator on an arm joint is refused naming both, before or after its servo.
  const std::string servo = "<velocity name=\"elbow_flex_joint\"";
  const std::string extra = "<velocity name=\"extra_servo\" joint=\"elbow_flex_joint\" kv=\"10\" forcelimited=\"true\" "
                            "forcerange=\"-1 1\"/>";
  for (const bool before : {true, false}) {
    INFO((before ? "the extra actuator first" : "the extra actuator last"));
    s = write("extra_actuator.xml", before ? replace(good, servo, extra + servo) : replace(good, "</actuator>", extra + "</actuator>"));
    CHECK_THROWS_WITH(load_mujoco_model(robot, s), Contains("the joint 'elbow_flex_joint' is driven by 2 actuators") &&
                                                       Contains("'extra_servo'") && Contains("'elbow_flex_joint'"));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("a MuJoCo error while stepping is a run Error, not MuJoCo's exit (fixes #29.9)", "[robot][plant][mujoco]") {
  // A model whose <size nstack> suffices to load and to step in free motion, not for the
  // constraint of a joint at its range: MuJoCo 2.2.2 calls mju_error ("stack overflow"),
  // whose default handler prints "Press Enter to exit", reads stdin and exits the process.
  using Catch::Matchers::Contains;
  constexpr int kSmallNstack = 300;  // loads (about 200 needed) and steps free (156), not at a range (396)
  const Robot robot = load();
  const auto dir = std::filesystem::temp_directory_path() / ("uampc_nstack_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::string text = slurp(kMujocoModel);
  const std::string compiler = "<compiler angle=\"radian\" inertiafromgeom=\"false\"/>";
  text.replace(text.find(compiler), compiler.size(), compiler + "<size nstack=\"" + std::to_string(kSmallNstack) + "\"/>");
  std::ofstream(dir / "small_stack.xml") << text;
  RobotSpec settings = mujoco_settings(robot);
  settings.mujoco.model = dir / "small_stack.xml";
  const auto plant = make_plant(robot, settings);
  const PlantLimits limits = robot.limits();
  VecU executed;
  Vec9 up = Vec9::Zero();
  up[3] = 1.0;  // shoulder lift, towards its upper range (and gravity pulls it there too)
  // Mid-range: no constraint, the stack suffices.
  plant->reset(default_initial_state());
  CHECK_NOTHROW(plant->step(Vec9::Zero(), 0.1, executed, {}));
  // At the range: MuJoCo's error, as an exception naming MuJoCo, the model file and its message.
  RobotState at_range = default_initial_state();
  at_range.theta[2] = limits.upper[1];
  plant->reset(at_range);
  const auto cwd = std::filesystem::current_path();
  std::filesystem::current_path(dir);  // where MuJoCo's default handler would write its log
  try {
    plant->step(up, 0.1, executed, {});
    FAIL("no error at the joint's range");
  } catch (const Error& e) {
    CHECK(e.kind() == Error::Kind::run);
    CHECK_THAT(e.what(), Contains("MuJoCo failed in mj_forward") && Contains("stack") &&
                             Contains((dir / "small_stack.xml").string()));
  }
  CHECK_FALSE(std::filesystem::exists(dir / "MUJOCO_LOG.TXT"));
  std::filesystem::current_path(cwd);
  // The plant is reset before further use and steps again as before.
  plant->reset(default_initial_state());
  CHECK_NOTHROW(plant->step(Vec9::Zero(), 0.1, executed, {}));
  std::filesystem::remove_all(dir);
}
