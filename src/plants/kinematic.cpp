// The kinematic plant: the input held over tau and integrated exactly (Robot::step), or
// within the robot's limits (Robot::step_within_limits) when robot.limits is enforce.
// No internal state beyond the configuration, no diagnostics.
#include "plants/plant.hpp"

namespace uampc {

namespace {

class KinematicPlant final : public Plant {
 public:
  KinematicPlant(const Robot& robot, bool enforce_limits) : robot_(robot), enforce_limits_(enforce_limits) {}

  void reset(const RobotState& initial) override {
    robot_.check_state(initial);
    state_ = initial;
  }

  bool step(const VecU& u, double tau, VecU& executed, std::span<double>) override {
    if (!enforce_limits_) {
      state_ = robot_.step(state_, u, tau);
      executed = u;
      return false;
    }
    state_ = robot_.step_within_limits(state_, u, tau, executed);
    return executed != u;
  }

  const RobotState& state() const override { return state_; }

 private:
  const Robot& robot_;
  bool enforce_limits_;
  RobotState state_;
};

std::unique_ptr<Plant> make_kinematic(const Robot& kinematics, const RobotSpec& settings) {
  return std::make_unique<KinematicPlant>(kinematics, settings.enforce_limits);
}

}  // namespace

PlantKind kinematic_plant_kind() {
  return {"kinematic", "the input integrated exactly over each step, within the limits when robot.limits is enforce",
          make_kinematic};
}

}  // namespace uampc
