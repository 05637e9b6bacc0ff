// The problem one MPC horizon poses and what a solve returns: shared by every solver and
// by the controllers that build these problems from an observation. Fixed and bounded sizes
// (m inputs, at most kMaxInput), so that neither building a horizon nor solving one allocates.
#pragma once

#include <array>

#include "types.hpp"

namespace uampc {

// Longest horizon a solve accepts: the plan is stored in fixed-size arrays so that a
// solve never allocates.
inline constexpr int kMaxHorizon = 64;

// The human model as the controller sees it: one step w ~ N(mu, Sigma).
struct HumanBelief {
  Vec3 mu = Vec3::Zero();
  Mat3 sigma = Mat3::Zero();
  bool operator==(const HumanBelief&) const = default;
};

// kMaxHorizon + 1 zero poses (Eigen leaves fixed-size vectors uninitialised otherwise).
inline std::array<Vec6, kMaxHorizon + 1> zero_window() {
  std::array<Vec6, kMaxHorizon + 1> a;
  for (auto& v : a) v.setZero();
  return a;
}

// One horizon: the problem a controller hands to a solver.
struct Horizon {
  Mat6U B = Mat6U::Zero(6, 9);      // tau * J(theta(t)), 6 x m, constant over the horizon
  int H = 1;                        // 1 <= H <= kMaxHorizon
  std::array<Vec6, kMaxHorizon + 1> ref = zero_window();  // nominal r(t+k), k = 0..H (orientation rows unwrapped ok)
  HumanBelief human;                // mu = 0, Sigma = 0 gives plain LQ tracking (N-BHU)
  Vec6 e0 = Vec6::Zero();           // e(0) = s(t) - (r(t) + D h(t))
};

// What a solve returns.
struct Plan {
  int H = 0;
  std::array<VecU, kMaxHorizon> u{};  // u*(0..H-1) along the mean trajectory, m each
  double cost = 0.0;                  // J*(e0) = e0' P0 e0 + 2 e0' p0 + c0
  Mat6 P0 = Mat6::Zero();
  Vec6 p0 = Vec6::Zero();
  double c0 = 0.0;
  const VecU& first() const { return u[0]; }
};

// u*(k) = -N v into a plan. Eigen evaluates this product a coefficient at a time into a
// destination that is not 16-byte aligned until it reaches an aligned one, and summing a
// coefficient alone rounds differently from the packets. The fixed-size plans of earlier
// versions held u*(k) at alternating alignments (72-byte vectors after an int: u*(k)
// misaligned for even k); the 9-input plan is evaluated at those, so that its bits stay
// what they were. Other sizes have no earlier bits to keep.
template <class NMatrix, class Vector>
inline void store_input(int k, const NMatrix& N, const Vector& v, VecU& out) {
  constexpr int M = NMatrix::RowsAtCompileTime;
  if constexpr (M == Eigen::Dynamic) {
    out.noalias() = -N.lazyProduct(v);
  } else {
    alignas(16) double buffer[M + 1];
    Eigen::Map<Eigen::Matrix<double, M, 1>> u(buffer + (k % 2 == 0 ? 1 : 0));
    u.noalias() = -N.lazyProduct(v);
    out = u;
  }
}

// Weights of the tracking cost; validated once, reused by every solve.
struct Weights {
  Mat6 Q = Mat6::Identity();
  MatU R = MatU::Identity(9, 9);  // m x m
};

}  // namespace uampc
