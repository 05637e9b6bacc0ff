// The robot: a serial arm chain (robot/description.hpp, read from a URDF by robot/urdf.hpp)
// mounted on a planar mobile base, its kinematics and its plant step. Everything
// robot-specific is data here; another mobile manipulator with a 7-joint arm needs only
// another RobotSpec, not code.
#pragma once

#include <array>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "angles.hpp"  // wrap_angle, used with pose_difference
#include "robot/description.hpp"
#include "types.hpp"

namespace uampc {

// How the two base inputs u(0), u(1) move the base (model.md decision 3).
enum class BaseModel {
  differential_drive,  // u = [v_a, v_b, ...]: v = (v_a + v_b)/2, dpsi = (v_b - v_a)/W
  unicycle,            // u = [v, dpsi, ...]
  heading_only,        // wheel inputs as differential_drive, but the base never translates
};
const char* to_string(BaseModel m);
// Parses "differential_drive" | "unicycle" | "heading_only"; throws a usage Error otherwise.
BaseModel parse_base_model(const std::string& name);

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
  // Per input: the wheel speeds (differential_drive, heading_only) or v and the turn rate
  // 2 max_wheel_speed / W (unicycle), then each arm joint's URDF velocity limit (a URDF
  // velocity of 0 or none means no limit). +inf where there is none.
  Vec9 max_input = Vec9::Constant(std::numeric_limits<double>::infinity());
  std::array<bool, kArm> limited{};  // joints with a position range (not continuous)
  Vec7 lower = Vec7::Constant(-std::numeric_limits<double>::infinity());
  Vec7 upper = Vec7::Constant(std::numeric_limits<double>::infinity());
};

struct JointInfo {
  std::string name;
  bool continuous = false;
  double lower = 0.0, upper = 0.0;  // position limits (rad); +-inf when continuous
  double max_velocity = 0.0;        // rad/s, from the URDF <limit velocity=...>
};

// theta = [psi, q1..q7] and the base position in the world plane.
struct RobotState {
  Vec8 theta = Vec8::Zero();
  Vec2 base = Vec2::Zero();  // (x_b, y_b), metres
};

class Robot {
 public:
  // Reads and checks the URDF (read_urdf, robot/urdf.hpp) and builds the kinematics of
  // its chain (from_description); throws a usage Error naming the file and the problem
  // (missing file, malformed URDF, unknown root/tip, locked joint not on the chain,
  // a chain without exactly kArm actuated joints, ...).
  static Robot load(const RobotSpec& spec);
  // The kinematics of a chain of exactly kArm actuated joints with unit axes, on the base
  // of spec (base_model, track_width, max_wheel_speed; spec.urdf, root, tip and locked are
  // not read). Throws a usage Error otherwise.
  static Robot from_description(const ChainDescription& chain, const RobotSpec& spec);

  const RobotSpec& spec() const { return spec_; }
  const std::array<JointInfo, kArm>& joints() const { return joints_; }
  // Index 0..6 of an arm joint by name, or -1.
  int joint_index(const std::string& name) const;

  // Tip pose s = [x, y, z, roll, pitch, yaw] in the world frame (URDF RPY).
  Vec6 pose(const RobotState& x) const;
  // Pose and J = ds/du (6x9): RPY-rate rows, base columns per the base model.
  // Analytic, allocation free.
  void pose_and_jacobian(const RobotState& x, Vec6& s, Mat69& jac) const;
  // Tip transform in the world frame (for tests against other kinematics).
  Eigen::Isometry3d tip_transform(const RobotState& x) const;

  // Plant: the input held over tau and integrated exactly (model.md step 3).
  RobotState step(const RobotState& x, const Vec9& u, double tau) const;
  // The same within the limits: each input clipped to its limit; a joint whose motion
  // would pass a position limit within the step stops at the limit and rests there for
  // the rest of the step. `applied` receives the input the plant actually executed (the
  // mean rate over the step: the clipped input, or (limit - q) / tau for a stopped joint);
  // returns true when any limit acted. Exactly step() when none does.
  RobotState step_within_limits(const RobotState& x, const Vec9& u, double tau, Vec9& applied) const;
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
    std::array<Col, kArm> joint_position;
    std::array<Col, kArm> joint_axis;
    double heading_cos, heading_sin;
    Mat3 tip_rotation() const;
  };
  void forward(const RobotState& x, Frames& f) const;

  RobotSpec spec_;
  PlantLimits limits_;
  std::array<JointInfo, kArm> joints_{};
  std::array<Segment, kArm> segments_{};
  Mat3 tip_rotation_ = Mat3::Identity();     // after the last joint
  Vec3 tip_translation_ = Vec3::Zero();
  bool tip_rotation_identity_ = true;
};

// URDF RPY angles of a rotation, R = Rz(yaw) Ry(pitch) Rx(roll); roll and yaw in (-pi, pi].
Vec3 rotation_to_rpy(const Mat3& r);

// a - b with the orientation rows wrapped to (-pi, pi].
Vec6 pose_difference(const Vec6& a, const Vec6& b);

}  // namespace uampc
