// The uncertainty-aware Riccati recursion of one MPC horizon (paper Theorem 1, as
// corrected in model.md) and the controller interface built on it.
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
};

// One horizon: the problem handed to a controller.
struct Horizon {
  Mat69 B = Mat69::Zero();          // tau * J(theta(t)), constant over the horizon
  int H = 1;                        // 1 <= H <= kMaxHorizon
  std::array<Vec6, kMaxHorizon + 1> ref{};  // nominal r(t+k), k = 0..H (orientation rows unwrapped ok)
  HumanBelief human;                // mu = 0, Sigma = 0 gives plain LQ tracking (N-BHU)
  Vec6 e0 = Vec6::Zero();           // e(0) = s(t) - (r(t) + D h(t))
};

// What a solve returns.
struct Plan {
  int H = 0;
  std::array<Vec9, kMaxHorizon> u{};  // u*(0..H-1) along the mean trajectory
  double cost = 0.0;                  // J*(e0) = e0' P0 e0 + 2 e0' p0 + c0
  Mat6 P0 = Mat6::Zero();
  Vec6 p0 = Vec6::Zero();
  double c0 = 0.0;
  const Vec9& first() const { return u[0]; }
};

// Weights of the tracking cost; validated once, reused by every solve.
struct Weights {
  Mat6 Q = Mat6::Identity();
  Mat9 R = Mat9::Identity();
};

// Throws a usage Error with a specific message: Q not symmetric PSD, R not symmetric PD,
// non-finite entries. `where` prefixes the message (e.g. "controller.Q").
void validate_weights(const Weights& w);
// Throws a usage Error: Sigma not symmetric PSD, non-finite mu or Sigma.
void validate_belief(const HumanBelief& b);
// Throws a usage Error: H < 1 or H > kMaxHorizon, non-finite B, ref or e0.
void validate_horizon(const Horizon& h);

// The ua-DARE solver. Construction validates and factors the weights; solve() is
// allocation free and does not re-validate (call validate_horizon at the edges).
class UaDareSolver {
 public:
  explicit UaDareSolver(const Weights& w);
  void solve(const Horizon& h, Plan& out) const;
  const Weights& weights() const { return w_; }

 private:
  Weights w_;
  Mat9 Rinv_;
};

// Reference implementation: the textbook 9x9 recursion of model.md, used by tests and
// benchmarks as the dense truth beside the fast path.
void solve_textbook(const Weights& w, const Horizon& h, Plan& out);

}  // namespace uampc
