// Fixed-size linear-algebra types shared by every module of the hot path.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace uampc {

inline constexpr int kPose = 6;    // s = [x, y, z, roll, pitch, yaw]
inline constexpr int kInput = 9;   // u = [base input a, base input b, dq1..dq7]
inline constexpr int kArm = 7;     // actuated joints of the arm chain
inline constexpr int kTheta = 8;   // theta = [psi, q1..q7]
inline constexpr int kHuman = 3;   // human position offset h, step w

using Vec2 = Eigen::Matrix<double, 2, 1>;
using Vec3 = Eigen::Matrix<double, 3, 1>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Vec7 = Eigen::Matrix<double, 7, 1>;
using Vec8 = Eigen::Matrix<double, 8, 1>;
using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat3 = Eigen::Matrix<double, 3, 3>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat9 = Eigen::Matrix<double, 9, 9>;
using Mat69 = Eigen::Matrix<double, 6, 9>;
using Mat96 = Eigen::Matrix<double, 9, 6>;
using Mat63 = Eigen::Matrix<double, 6, 3>;

// D = [I3; 0]: maps a human position offset into a pose (model.md, "Symbols").
inline Mat63 human_map() {
  Mat63 d = Mat63::Zero();
  d.topRows<3>().setIdentity();
  return d;
}

}  // namespace uampc
