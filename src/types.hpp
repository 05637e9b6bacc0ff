// Linear-algebra types shared by every module of the hot path.
//
// The robot's sizes are data (robot/robot.hpp, RobotDims): n actuated joints and 0, 2 or 3
// base inputs, m = base inputs + n. Interfaces carry them in bounded-dynamic types (a run-time
// size up to a fixed maximum, stored inline: no heap); the hot code inside a solver, the
// kinematics or the closed loop is instantiated for a few fixed shapes (input_shape below)
// and maps those to fixed-size types.
#pragma once

#include <type_traits>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace uampc {

inline constexpr int kPose = 6;        // s = [x, y, z, roll, pitch, yaw]
inline constexpr int kHuman = 3;       // human position offset h, step w
inline constexpr int kMaxJoints = 12;  // actuated joints of the chain, n <= kMaxJoints
inline constexpr int kMaxBaseInputs = 3;
inline constexpr int kMaxInput = kMaxBaseInputs + kMaxJoints;  // u = [base inputs, dq1..dqn]
inline constexpr int kMaxTheta = 1 + kMaxJoints;               // theta = [psi, q1..qn]

// Bounded-dynamic: the run-time size (m inputs, n joints) at most the maximum, no heap.
using VecU = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxInput, 1>;                 // u, m
using MatU = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxInput, kMaxInput>;  // R, m x m
using Mat6U = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxInput>;                // J, B: 6 x m
using MatU6 = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxInput, 6>;                // m x 6
using VecJ = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxJoints, 1>;                // per joint, n
using VecQ = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxTheta, 1>;                 // theta, 1 + n

// The same at a compile-time size M, or bounded-dynamic for M = Eigen::Dynamic.
template <int M>
inline constexpr int kMaxOf = M == Eigen::Dynamic ? kMaxInput : M;
template <int M>
using VecM = Eigen::Matrix<double, M, 1, 0, kMaxOf<M>, 1>;
template <int M>
using MatMM = Eigen::Matrix<double, M, M, 0, kMaxOf<M>, kMaxOf<M>>;
template <int M>
using Mat6M = Eigen::Matrix<double, 6, M, 0, 6, kMaxOf<M>>;
template <int M>
using MatM6 = Eigen::Matrix<double, M, 6, 0, kMaxOf<M>, 6>;

// The input counts with an instantiation of their own (the Fetch's 2 + 7; fixed-base arms
// of 6 and 7 joints; a mobile base with 8 joints); any other m runs the bounded-dynamic
// fallback. `fallback` forces it (tests compare the two on the same robot).
template <int M>
using InputShape = std::integral_constant<int, M>;
template <typename F>
decltype(auto) input_shape(int m, bool fallback, F&& f) {
  if (!fallback) {
    switch (m) {
      case 9: return f(InputShape<9>{});
      case 7: return f(InputShape<7>{});
      case 6: return f(InputShape<6>{});
      case 10: return f(InputShape<10>{});
      default: break;
    }
  }
  return f(InputShape<Eigen::Dynamic>{});
}

// A view of a bounded-dynamic matrix at the compile-time size of an instantiation: a Map
// for a fixed M (the storage is contiguous, column-major, leading dimension its rows), the
// object itself for M = Dynamic.
template <int Rows, int Cols, typename Plain>
[[gnu::always_inline]] inline decltype(auto) sized(Plain& a) {
  if constexpr (Rows == Eigen::Dynamic || Cols == Eigen::Dynamic) {
    return (a);
  } else {
    using Fixed = Eigen::Matrix<double, Rows, Cols>;
    using Target = std::conditional_t<std::is_const_v<Plain>, const Fixed, Fixed>;
    return Eigen::Map<Target>(a.data());
  }
}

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
