// The `mujoco` plant's model (plants/mujoco.cpp, docs/physics.md): an MJCF of the robot
// loaded once per distinct robot.mujoco settings and shared read-only by every plant that
// steps it; each plant owns its own mjData. Exposed for the config layer (which loads the
// model while reading, so that a bad model fails before anything runs) and the tests.
#pragma once

#include <cstdint>
#include <memory>

#include "robot/robot.hpp"

namespace uampc {

class MujocoModel;

// The model of settings.mujoco, loaded, adjusted (timestep, gravity, servo gain) and
// checked against the kinematics: the joints, servos and end-effector site the plant needs,
// and the site where the kinematics put the tip. Throws a usage Error naming
// robot.mujoco.model and the file (with MuJoCo's own message when MuJoCo rejects it).
std::shared_ptr<const MujocoModel> load_mujoco_model(const Robot& kinematics, const RobotSpec& settings);

// The end-effector site's pose in the world at state x (MuJoCo's own forward kinematics).
Eigen::Isometry3d mujoco_site_transform(const MujocoModel& model, const RobotState& x);

// Physics steps per control step of length tau, or 0 when timestep does not divide tau (or
// the count is past 2^53, where a double cannot tell whether it does). 64 bits: a tiny
// timestep gives more than 2^31.
std::int64_t physics_steps_per_control_step(double tau, double timestep);

// The most physics steps per control step the plant takes (a timestep of at least tau /
// 10^6): beyond, one control step would take many seconds of computing, and the timestep
// would be far below what resolves the robot's dynamics (docs/physics.md, "The timestep").
inline constexpr std::int64_t kMaxPhysicsStepsPerControlStep = 1'000'000;

}  // namespace uampc
