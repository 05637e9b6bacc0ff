// The controller interface: what a controller sees at each step of the closed loop and
// what it returns. The loop knows only this; each kind (controllers/<kind>.cpp) builds
// its own problem from the observation (a linearised horizon for the ua-DARE, bounds for
// a constrained MPC, a running estimate of mu and Sigma for a learning one).
#pragma once

#include <memory>
#include <span>
#include <string>

#include "diagnostics.hpp"
#include "robot/robot.hpp"
#include "solvers/horizon.hpp"
#include "types.hpp"
#include "world/trajectory.hpp"

namespace uampc {

// The world at step t, as the robot's sensors and the experiment give it. References
// into the loop's state: valid only during the call to plan().
struct Observation {
  int t = 0;                        // step index, 0..T-1
  double tau = 0.1;                 // seconds per step
  const RobotState& state;          // heading psi, base position, arm joints
  const Vec6& pose;                 // s(t), from exact forward kinematics
  const Mat6U& jacobian;            // J(theta(t)) of s with respect to u, 6 x m
  const Vec3& h;                    // the human's offset h(t)
  std::span<const Vec3> history;    // h(0..t), the human so far
  const Trajectory& nominal;        // r(0..T), the last sample held beyond the end
  const Vec6& error;                // e(t) = s(t) - (r(t) + D h(t)), orientation wrapped
  const Robot* robot = nullptr;     // the plant's kinematics, for controllers that evaluate other configurations
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual const std::string& name() const = 0;
  // What plan() reports besides the input, one value per entry each step, in the order of
  // the per-step files' columns (at most kMaxDiagnostics). Fixed for the controller's life.
  virtual const DiagnosticList& diagnostics() const {
    static const DiagnosticList none;
    return none;
  }
  // Called before each trial: stateful controllers forget what they learnt.
  virtual void reset() {}
  // Fills `out`: at least u*(0) (out.u[0]); out.cost when the controller predicts one; and
  // `diagnostics`, which holds diagnostics().size() entries, with this step's values.
  virtual void plan(const Observation& obs, Plan& out, std::span<double> diagnostics) = 0;
};

}  // namespace uampc
