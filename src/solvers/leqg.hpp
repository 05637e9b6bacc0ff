// The risk-sensitive (LEQG) recursion of one MPC horizon: the ua-DARE's problem with the
// expected cost replaced by the exponential-of-quadratic criterion
//   J_theta = (2 / theta) log E exp((theta / 2) C),  C = sum_{k=0..H} e'Qe + sum_{k<H} u'Ru,
// which is E C + (theta / 4) Var C + O(theta^2) and tends to the ua-DARE's J* as theta -> 0.
// Derivation, factor convention and the breakdown condition: docs/leqg.md.
#pragma once

#include <array>

#include "solvers/horizon.hpp"
#include "solvers/ua_dare.hpp"
#include "types.hpp"

namespace uampc {

// The whole recursion of one solve, for tests and diagnostics.
struct LeqgTrace {
  int H = 0;
  double theta = 0.0;
  std::array<Mat6, kMaxHorizon + 1> P{};  // P(0..H), P(H) = Q: the criterion-to-go is
  std::array<Vec6, kMaxHorizon + 1> p{};  //   e'P(k)e + 2e'p(k) + c(k)
  std::array<double, kMaxHorizon + 1> c{};
  std::array<Mat6, kMaxHorizon> Pt{};     // P~ = (I - theta P(k+1) D Sigma D')^-1 P(k+1), stage k
  std::array<Vec6, kMaxHorizon> pt{};     // p~ = (I - theta P(k+1) D Sigma D')^-1 p(k+1)
  std::array<Vec6, kMaxHorizon> d{};      // d_k = r(k) - r(k+1) - D mu, orientation wrapped
  std::array<Vec6, kMaxHorizon + 1> e{};  // mean error trajectory e(0..H) under u*
};

// The LEQG solver. Construction validates the weights (as the ua-DARE's); solve() and
// breakdown() are allocation free and do not re-validate the horizon.
//
// Stage k is the ua-DARE's stage with P(k+1), p(k+1) replaced by P~, p~ and the constant
// Tr(Sigma D'P(k+1)D) replaced by theta p'K Gamma^-1 K'p - (1/theta) log det Gamma, where
// Sigma = K3 K3', K = D K3 and Gamma = I3 - theta K'P(k+1)K. The recursion exists while
// every Gamma is positive definite (the breakdown condition).
class LeqgSolver {
 public:
  explicit LeqgSolver(const Weights& w);

  // theta >= 0. theta = 0, or a belief without covariance, runs the ua-DARE itself (the
  // same code path, so the same bits). Returns false, with `out` unspecified, when Gamma
  // is not positive definite at some stage; *broken_stage (when given) is then that k.
  bool solve(const Horizon& h, double theta, Plan& out, LeqgTrace* trace = nullptr,
             int* broken_stage = nullptr) const;

  // The breakdown value theta* of this horizon: solve() succeeds for every theta in
  // [0, theta*) and fails beyond. It depends on B, Q, R, Sigma and H, not on the
  // reference, mu or e0. +infinity when the covariance never reaches the cost (Sigma = 0,
  // or Q weighs no position row the noise moves). Found to a relative 1e-12 by a
  // safeguarded regula falsi on the smallest pivot of the Gammas.
  double breakdown(const Horizon& h) const;

  const Weights& weights() const { return ua_.weights(); }

 private:
  // The general-form recursion for theta > 0 (the tests also run it at theta = 0, against
  // the ua-DARE).
  // Runs the form the ua-DARE would run for this B (UaDareSolver::fast_form): the
  // transformed one (recurse_transformed) when it is well conditioned, the general one here.
  // The forced choices exist for tests.
  bool recurse(const Horizon& h, double theta, Plan& out, LeqgTrace* trace, int* broken_stage,
               FormChoice choice = FormChoice::automatic) const;
  template <class Form>
  bool recurse_general(const Horizon& h, double theta, const Form& f, Plan& out, LeqgTrace* trace,
                       int* broken_stage) const;
  template <class Form>
  bool recurse_transformed(const Horizon& h, double theta, const Form& f, Plan& out, LeqgTrace* trace,
                           int* broken_stage) const;
  friend struct LeqgSolverTestAccess;

  UaDareSolver ua_;
};

// Sigma = K3 K3' for a symmetric positive semidefinite Sigma (Cholesky with diagonal
// pivoting; pivots at rounding level end it, so a singular Sigma gives zero columns);
// returns K = D K3 (6x3).
Mat63 noise_factor(const Mat3& sigma);

}  // namespace uampc
