// The uncertainty-aware MPC of one horizon with input and joint-position limits: the
// ua-DARE's criterion minimised over the open-loop input sequence U = (u(0), .., u(H-1))
// subject to box and position constraints, solved exactly (docs/solvers.md,
// "Constrained ua-MPC (box_qp)").
//
// The problem. Along the mean trajectory e(k+1) = e(k) + B u(k) + d_k the expected cost is
//   J(U) = sum_{k=0..H} e(k)'Q e(k) + sum_{k<H} u(k)'R u(k) + H(H+1)/2 Tr(Sigma D'Q D),
// a strictly convex quadratic U'G U + 2 g'U + const with
//   G = I_H (x) R + C (x) B'QB,  C_mn = H - max(m, n)  (0-based m, n),
// under linear inequalities that each involve one input i only: lower_i <= u_i(k) <= upper_i
// and lo_i <= p_i + tau sum_{m<k} u_i(m) <= hi_i (k = 1..H).
//
// Why a dual active-set method (Goldfarb and Idnani, 1983). It starts from the
// unconstrained minimum, which is the ua-DARE's own plan, so an instance with no violated
// constraint costs one ua-DARE solve and one scan of the constraints and returns that plan
// bit for bit. Otherwise it adds one violated constraint at a time, keeping every
// multiplier >= 0 and the dual objective strictly increasing, so it never revisits an
// active set and terminates after finitely many steps with the exact optimum (up to
// rounding); with the few active constraints an MPC step meets, that is a few steps. A
// primal-dual interior point would stop at a tolerance, need a fresh factorisation of a
// 9H x 9H system every iteration and could not return the ua-DARE's plan bitwise.
//
// Why it is cheap. C = V Lambda V' (H x H, in closed form, cached per H), so
//   G = (V (x) I9) blockdiag(R + lambda_a B'QB) (V (x) I9)':
// a solve with G is H independent 9x9 Cholesky solves, and a constraint normal v (x) e_i
// (every normal here has that form) needs only column i of each block inverse. Each step
// costs O(9 H^2) besides, plus the Cholesky update of the small matrix N_A' G^-1 N_A of the
// active normals. Storage is fixed-size except the active-set buffers, which grow to the
// largest horizon seen and are reused: no heap allocation per solve after that.
//
// Tolerance. A constraint counts as violated when its slack n'U - b is below
// -kFeasibilityTolerance * (|b| + |n|_1 max|U|); the returned plan satisfies every
// constraint to that tolerance, multipliers are >= 0 by construction, and stationarity and
// complementarity hold to rounding of the 9x9 solves (tests/test_box_qp.cpp).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "solvers/horizon.hpp"
#include "solvers/ua_dare.hpp"
#include "types.hpp"

namespace uampc {

// Per input i = 0..m-1, constant over the horizon; +-infinity where there is no bound.
// Sized for m = 9 until given; a solve needs R's m.
struct InputLimits {
  VecU lower = VecU::Constant(9, -std::numeric_limits<double>::infinity());
  VecU upper = VecU::Constant(9, std::numeric_limits<double>::infinity());
  static InputLimits none(int m) {
    return {VecU::Constant(m, -std::numeric_limits<double>::infinity()),
            VecU::Constant(m, std::numeric_limits<double>::infinity())};
  }
};

// Inputs that integrate a limited joint position: lo_i <= p_i + tau sum_{m<k} u_i(m) <= hi_i.
struct PositionLimits {
  std::array<bool, kMaxInput> limited{};                   // false: no position constraint on input i
  VecU position = VecU::Zero(9);                           // p_i now (m of them)
  VecU lower = VecU::Zero(9), upper = VecU::Zero(9);       // lo_i, hi_i
  double tau = 0.1;
};

struct QpStats {
  int iterations = 0;        // constraints added plus constraints dropped
  int dropped = 0;           // constraints dropped (partial steps)
  int dependent = 0;         // of those, drops for a candidate dependent on the active set
  int active = 0;            // size of the final active set
  bool constrained = false;  // false: the unconstrained ua-DARE plan was feasible
  // max |G U + g - N_A lambda| in double, relative to the same sums in absolute values
  // (0 when unconstrained)
  double kkt_residual = 0.0;
  double sigma_constant = 0.0;  // H(H+1)/2 Tr(Sigma D'Q D), included in Plan::cost
};

// One constraint of the horizon: input i at step k (u_i(k) for a velocity bound,
// the position after k steps, k = 1..H, for a position bound).
struct QpConstraint {
  enum class Kind : std::uint8_t { input_lower, input_upper, position_lower, position_upper };
  Kind kind = Kind::input_lower;
  int input = 0;
  int step = 0;
  // >= 0. With every constraint written n'U >= b: grad J(U) = sum_j multiplier_j n_j, and
  // multiplier_j = dJ*/db_j (what tightening the bound by one unit costs).
  double multiplier = 0.0;
};

class BoxQpSolver {
 public:
  // Validates the weights as UaDareSolver does, nothing more.
  explicit BoxQpSolver(const Weights& w);

  // Fills out.u[0..H-1] with the optimal open-loop plan and out.cost with its predicted
  // expected cost over the horizon: the cost of the mean trajectory plus the open-loop
  // constant H(H+1)/2 Tr(Sigma D'Q D) (e(k) carries k steps of human noise, covariance
  // k D Sigma D', whatever U). This is not the ua-DARE's c0 constant
  // sum_k Tr(Sigma D'P(k+1) D), which belongs to the feedback law that reacts to the noise;
  // the open-loop constant is the larger. out.P0, out.p0 and out.c0 are the unconstrained
  // ua-DARE's (its value function), kept for callers that use them. When the ua-DARE's
  // plan violates no constraint it is returned bit for bit. Throws a run Error when the
  // constraints are infeasible (validate_limits with the horizon rules that out).
  // Does not re-validate the horizon or the limits.
  QpStats solve(const Horizon& h, const InputLimits& in, const PositionLimits& pos, Plan& out);
  int inputs() const { return m_; }

  // The active set of the last solve with its multipliers (for tests and diagnostics).
  std::span<const QpConstraint> active_constraints() const {
    return {active_.data(), static_cast<std::size_t>(n_active_)};
  }
  const Weights& weights() const { return dare_.weights(); }

  // A constraint counts as violated below -kFeasibilityTolerance times its scale.
  static constexpr double kFeasibilityTolerance = 1e-12;

 private:
  struct Normal;  // a constraint normal v (x) e_i with its right-hand side
  // M: the instantiation for m inputs (types.hpp, input_shape), chosen by solve().
  template <int M>
  QpStats solve_m(const Horizon& h, const InputLimits& in, const PositionLimits& pos, Plan& out);
  template <int M>
  void prepare_factors(const Horizon& h);
  void ensure_capacity(int H);
  void set_horizon(int H);
  template <int M>
  void ensure_column(int i);
  template <int M>
  void apply_inverse(const Normal& n, double* w);
  double slack(const Normal& n, const double* U) const;
  double dot_normal(const Normal& n, const double* x) const;

  Vec6 q_times(const Vec6& x) const;
  template <int M>
  VecM<M> r_times(const VecM<M>& x) const;

  UaDareSolver dare_;
  int m_;
  MatU R_;
  Mat6 Q_;
  bool r_diagonal_ = false, q_diagonal_ = false;
  // Eigen decomposition of C for the cached horizon, and prefix sums of the rows of V.
  using MatH = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxHorizon, kMaxHorizon>;
  int cached_H_ = 0;
  MatH V_, Vsum_;
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxHorizon, 1> lambda_;
  // Per solve: Cholesky factors L_a of S_a = R + lambda_a B'QB, entry (m, c) of every block
  // in factor_[m_ m + c][a] (the block index contiguous), 1 / L_a(j, j), and the columns
  // S_a^-1 e_i asked for, column_[i][m][a].
  using PerBlock = std::array<double, kMaxHorizon>;
  std::array<PerBlock, kMaxHorizon> vrow_{};  // vrow_[m][a] = V(m, a), zero for a >= H
  PerBlock lambda_pad_{};                     // lambda_a, zero for a >= H
  std::array<PerBlock, kMaxInput * kMaxInput> factor_{};
  std::array<PerBlock, kMaxInput> inv_diag_{};
  std::array<std::array<PerBlock, kMaxInput>, kMaxInput> column_{};
  std::array<bool, kMaxInput> col_ready_{};
  // Active-set buffers, capacity m H_max: normals' G^-1 columns, Cholesky of N'G^-1 N.
  int capacity_ = 0;
  std::vector<double> W_, L_, work_;
  std::vector<QpConstraint> active_;
  std::vector<double> rhs_;
  int n_active_ = 0;
};

// Throws a usage Error with a specific message, naming the input index (the caller maps
// it to config keys), when the limits are infeasible or ill-posed: a NaN, lower > upper,
// a zero-width range, lower = +inf or upper = -inf, tau not finite and > 0, a non-finite
// position limit, or positions that no input sequence can keep in range over H steps (a
// position outside its range that one step cannot bring back in, or, H > 1, bounds that
// force the joint out later). Constraints of different inputs do not interact, so this is
// exactly the feasibility of the QP.
void validate_limits(const InputLimits& in, const PositionLimits& pos, int H = 1);

}  // namespace uampc
