// The robot: a serial chain of n actuated joints (robot/description.hpp, read from a URDF by
// robot/urdf.hpp), on a planar mobile base or on a fixed one, its kinematics and its plant
// step. Everything robot-specific is data here: its sizes (RobotDims) come from the chain
// and the base model, so another robot needs only another RobotSpec, not code.
#pragma once

#include <array>
#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "angles.hpp"  // wrap_angle, used with pose_difference
#include "robot/description.hpp"
#include "types.hpp"

namespace uampc {

// How the base inputs u(0..b-1) move the base (model.md decision 3).
enum class BaseModel {
  differential_drive,  // u = [v_a, v_b, ...]: v = (v_a + v_b)/2, dpsi = (v_b - v_a)/W
  unicycle,            // u = [v, dpsi, ...]
  heading_only,        // wheel inputs as differential_drive, but the base never translates
  fixed,               // no base inputs: u = the joint rates; no heading, the base never moves
  holonomic,           // u = [v_x, v_y, dpsi, ...], v_x, v_y in the base frame (along and left of the heading)
};
const char* to_string(BaseModel m);
// Parses "differential_drive" | "unicycle" | "heading_only" | "fixed" | "holonomic"; throws a
// usage Error otherwise.
BaseModel parse_base_model(const std::string& name);
// The base inputs b of a base model: 0 (fixed), 2 (differential_drive, unicycle,
// heading_only) or 3 (holonomic).
int base_inputs(BaseModel m);

// The sizes of a robot: b base inputs, n actuated joints, m = b + n inputs; the state's
// theta = [psi, q1..qn] holds 1 + n values (psi stays 0 on a fixed base).
struct RobotDims {
  int base = 2;
  int joints = 7;
  int inputs() const { return base + joints; }
  int theta() const { return 1 + joints; }
  bool operator==(const RobotDims&) const = default;
};

struct LockedJoint {
  std::string name;
  double value = 0.0;
};

// robot.mujoco: the settings of the `mujoco` plant (plants/mujoco.cpp, docs/physics.md).
// The kinematic plant reads none of them.
struct MujocoSpec {
  std::filesystem::path model;  // the MJCF; the config layer fills in data/fetch_mujoco.xml
  double timestep = 0.002;      // physics step, s; divides simulation.tau
  double servo_gain = 1.0;      // factor on every velocity servo's kv in the model
  bool gravity = true;
  // How the human acts on the robot: none (the reference only), or spring (their hand
  // pulls the tip through a spring-damper of `stiffness` and `damping`).
  std::string coupling = "none";
  double stiffness = 300.0;  // N/m
  double damping = 30.0;     // N s/m
};

// What a user configures about the robot (config key robot.*).
struct RobotSpec {
  std::filesystem::path urdf;
  std::string root = "base_link";
  std::string tip = "gripper_link";
  std::vector<LockedJoint> locked = {{"torso_lift_joint", 0.0}};
  BaseModel base_model = BaseModel::differential_drive;
  double track_width = 0.37476;  // W, metres between the wheels
  // robot.limits: the plant respects the limits below (enforce) or integrates any input
  // (ignore, the paper's idealised robot).
  bool enforce_limits = true;
  // robot.plant: the plant kind the closed loop steps (plants/plant.hpp).
  std::string plant = "kinematic";
  // Wheel surface speed limit, m/s (the Fetch base controller's 1.0 m/s; its wheels'
  // 17.4 rad/s at 0.0605 m give 1.05). It bounds the turn rate too.
  double max_wheel_speed = 1.0;
  MujocoSpec mujoco;
};

// What the plant can do (robot.limits): the largest |u_i| and the joint position range.
struct PlantLimits {
  // Per input (m of them): the wheel speeds (differential_drive, heading_only), v and the
  // turn rate 2 max_wheel_speed / W (unicycle), v_x, v_y and that turn rate (holonomic),
  // none (fixed), then each joint's URDF velocity limit (a URDF velocity of 0 or none means
  // no limit). +inf where there is none.
  // No limits by default, sized for a 2-input base and 7 joints (as RobotState's default);
  // Robot's own are sized for the robot.
  VecU max_input = VecU::Constant(9, std::numeric_limits<double>::infinity());
  std::array<bool, kMaxJoints> limited{};  // joints with a position range (not continuous)
  VecJ lower = VecJ::Constant(7, -std::numeric_limits<double>::infinity());  // per joint (n)
  VecJ upper = VecJ::Constant(7, std::numeric_limits<double>::infinity());
};

struct JointInfo {
  std::string name;
  bool continuous = false;
  double lower = 0.0, upper = 0.0;  // position limits (rad); +-inf when continuous
  double max_velocity = 0.0;        // rad/s, from the URDF <limit velocity=...>
};

// theta = [psi, q1..qn] and the base position in the world plane. A default state has room
// for 7 joints; Robot::rest_state() gives one of the robot's own size, and the plant and
// the kinematics refuse a state of another size (Robot::check_state).
struct RobotState {
  VecQ theta = VecQ::Zero(8);
  Vec2 base = Vec2::Zero();  // (x_b, y_b), metres
};

class Robot {
 public:
  // Reads and checks the URDF (read_urdf, robot/urdf.hpp) and builds the kinematics of
  // its chain (from_description); throws a usage Error naming the file and the problem
  // (missing file, malformed URDF, unknown root/tip, locked joint not on the chain,
  // a chain without actuated joints or with more than kMaxJoints, ...).
  static Robot load(const RobotSpec& spec);
  // The kinematics of a chain of 1..kMaxJoints actuated joints with unit axes, on the base
  // of spec (base_model, track_width, max_wheel_speed; spec.urdf, root, tip and locked are
  // not read). Throws a usage Error otherwise (subject "chain" for the joint count).
  static Robot from_description(const ChainDescription& chain, const RobotSpec& spec);

  const RobotSpec& spec() const { return spec_; }
  const RobotDims& dims() const { return dims_; }
  int inputs() const { return dims_.inputs(); }
  std::span<const JointInfo> joints() const { return {joints_.data(), static_cast<std::size_t>(dims_.joints)}; }
  // Index 0..n-1 of a joint by name, or -1.
  int joint_index(const std::string& name) const;
  // theta = 0 (heading and joints), base at the origin, sized for this robot.
  RobotState rest_state() const;
  // Throws a usage Error when x.theta does not hold 1 + n values.
  void check_state(const RobotState& x) const;

  // Tip pose s = [x, y, z, roll, pitch, yaw] in the world frame (URDF RPY).
  Vec6 pose(const RobotState& x) const;
  // Pose and J = ds/du (6 x m, resized): RPY-rate rows, base columns per the base model
  // (none for a fixed base), then one column per joint. Analytic, allocation free.
  void pose_and_jacobian(const RobotState& x, Vec6& s, Mat6U& jac) const;
  // Tip transform in the world frame (for tests against other kinematics).
  Eigen::Isometry3d tip_transform(const RobotState& x) const;

  // Plant: the input held over tau and integrated exactly (model.md step 3).
  RobotState step(const RobotState& x, const VecU& u, double tau) const;
  // The same within the limits: each input clipped to its limit; a joint whose motion
  // would pass a position limit within the step stops at the limit and rests there for
  // the rest of the step. `applied` receives the input the plant actually executed (the
  // mean rate over the step: the clipped input, or (limit - q) / tau for a stopped joint);
  // returns true when any limit acted. Exactly step() when none does.
  RobotState step_within_limits(const RobotState& x, const VecU& u, double tau, VecU& applied) const;
  const PlantLimits& limits() const { return limits_; }

 private:
  // One actuated joint of the chain: the fixed transform from the previous joint's
  // moving frame (fixed and locked joints folded in), then the joint's own motion.
  // Axes along a frame axis get a cheap two-column update instead of a 3x3 product.
  enum class Axis : unsigned char { x, y, z, general };
  struct Segment {
    Mat3 rotation = Mat3::Identity();  // origin rotation (parent -> joint frame)
    Vec3 translation = Vec3::Zero();   // origin translation, in the parent frame
    Vec3 axis = Vec3::UnitZ();         // unit joint axis in the joint frame
    Axis axis_kind = Axis::z;
    double axis_sign = 1.0;            // +-1 when axis_kind is x, y or z
    bool rotation_identity = true;
    bool prismatic = false;
  };
  // Frames of one evaluation, in the world: the tip and each joint's point and axis.
  // Vectors are padded to 4 (x, y, z, 0) so that they move as two whole SSE2 packets:
  // 3-vectors are written as scalars and read back as a packet, and each such read
  // stalls on store forwarding.
  using Col = Eigen::Matrix<double, 4, 1>;
  struct Frames {
    Col tip_x, tip_y, tip_z;  // columns of the tip rotation
    Col tip_position;
    std::array<Col, kMaxJoints> joint_position;
    std::array<Col, kMaxJoints> joint_axis;
    double heading_cos, heading_sin;
    Mat3 tip_rotation() const;
  };
  // The pass over the chain, for N = n joints (a fixed N for the common chains, Dynamic for
  // any other); forward() picks it from n.
  template <int N>
  void forward_n(const RobotState& x, Frames& f) const;
  void forward(const RobotState& x, Frames& f) const;

  RobotSpec spec_;
  RobotDims dims_;
  PlantLimits limits_;
  std::array<JointInfo, kMaxJoints> joints_{};
  std::array<Segment, kMaxJoints> segments_{};
  Mat3 tip_rotation_ = Mat3::Identity();     // after the last joint
  Vec3 tip_translation_ = Vec3::Zero();
  bool tip_rotation_identity_ = true;
};

// URDF RPY angles of a rotation, R = Rz(yaw) Ry(pitch) Rx(roll); roll and yaw in (-pi, pi].
Vec3 rotation_to_rpy(const Mat3& r);

// a - b with the orientation rows wrapped to (-pi, pi].
Vec6 pose_difference(const Vec6& a, const Vec6& b);

}  // namespace uampc
