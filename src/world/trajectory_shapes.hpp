// The three shipped nominal trajectories A, B, C (model.md decision 4), defined in
// closed form so that `uampc trajectories` regenerates data/trajectories/ exactly.
#pragma once

#include <string>
#include <vector>

#include "world/trajectory.hpp"
#include "types.hpp"

namespace uampc {

inline constexpr int kShippedSteps = 400;   // T
inline constexpr double kShippedTau = 0.1;  // seconds per step

// "A", "B", "C".
std::vector<std::string> shipped_trajectory_names();

// Minimum-jerk time law on [t0, t1]: 0 before, 1 after, 10u^3 - 15u^4 + 6u^5 between.
// C2, starting and ending at rest with zero acceleration.
double minimum_jerk(double t, double t0, double t1);

// r(0..steps) of trajectory `name`, starting at the position of `start` with
// roll = pitch = yaw = 0 throughout (the board stays level and keeps its heading).
// Throws a usage Error for an unknown name.
Trajectory shipped_trajectory(const std::string& name, const Vec6& start,
                              int steps = kShippedSteps, double tau = kShippedTau);

// A shipped shape placed for any robot: its displacement times `scale`, turned by
// `heading` about the vertical (the frame of the robot's start heading), added to the
// start position; the orientation is the start's throughout (`hold_orientation`) or zero
// (level, as the shipped files). Scale 1, heading 0 and level give shipped_trajectory.
struct ShapePlacement {
  std::string shape;  // A, B or C
  double scale = 1.0;
  double heading = 0.0;  // rad
  bool hold_orientation = true;
  Vec6 start = Vec6::Zero();  // the robot's tip pose at its initial state
};
Trajectory placed_trajectory(const ShapePlacement& p, const std::string& name, int steps, double tau);

}  // namespace uampc
