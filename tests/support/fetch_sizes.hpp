// Test and benchmark support: the sizes of the Fetch as the shipped configs load it (a
// two-input base and seven arm joints, the torso locked), for tests written against it.
// The library itself takes every size from the robot (RobotDims).
#pragma once

namespace uampc {

inline constexpr int kArm = 7;    // actuated joints of the Fetch's arm chain
inline constexpr int kInput = 9;  // u = [base input a, base input b, dq1..dq7]
inline constexpr int kTheta = 8;  // theta = [psi, q1..q7]

}  // namespace uampc
