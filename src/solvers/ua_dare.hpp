// The uncertainty-aware Riccati recursion of one MPC horizon (paper Theorem 1, as
// corrected in model.md).
#pragma once

#include <array>
#include <string_view>

#include "solvers/horizon.hpp"
#include "types.hpp"

namespace uampc {

// The whole recursion of one solve, for tests, diagnostics and variants that need more
// than the plan (pose selection by cost, risk-sensitive criteria). Filled only on request,
// so the closed loop does not pay for it.
struct RiccatiTrace {
  int H = 0;
  std::array<Mat6, kMaxHorizon + 1> P{};  // P(0..H), P(H) = Q
  std::array<Vec6, kMaxHorizon + 1> p{};  // p(0..H), p(H) = 0
  std::array<double, kMaxHorizon + 1> c{};  // c(0..H), c(H) = 0
  std::array<Vec6, kMaxHorizon> d{};      // d_k = r(k) - r(k+1) - D mu, orientation wrapped
  std::array<Vec6, kMaxHorizon + 1> e{};  // mean error trajectory e(0..H) under u*
};

// Each throws an InputError (error.hpp) whose subject is the offending input, "Q" or "R",
// "mu" or "Sigma", with a message such as "Q must be symmetric positive semidefinite, ...";
// the caller maps the subject to its own name for the input.
// Q not symmetric PSD, R not symmetric PD, non-finite entries.
void validate_weights(const Weights& w);
// Sigma not symmetric PSD, non-finite mu or Sigma.
void validate_belief(const HumanBelief& b);
// Throws a usage Error; `where` names the horizon in the message ("horizon.B has ...").
// H < 1 or H > kMaxHorizon, non-finite B, ref(0..H) or e0.
void validate_horizon(const Horizon& h, std::string_view where = "horizon");

// r(k) - r(k+1) with the orientation rows (3..5) wrapped to (-pi, pi], so a reference
// that crosses +-pi in roll, pitch or yaw gives a small step, not a 2 pi jump.
Vec6 reference_step(const Horizon& h, int k);

// What every stage of one solve shares (model.md, "A cheaper, equivalent form"): a 6x6
// factor F with F F' = G = B R^-1 B' and N with R^-1 B' = N F'.
//   transformed: F is the Cholesky factor of G and Finv = F^-1; the stages run on
//     S = F'PF, pt = F'p, dt = F^-1 d (chosen when F is invertible and well conditioned
//     and Q is definite; see UaDareSolver::fast_form).
//   general: F comes from the LQ factor of C = B L^-T, so it exists for a rank-deficient B;
//     the stages run on P itself and Finv is not set. Ft = F' is set in this form only.
// Filled by UaDareSolver::fast_form (left uninitialised before: it is built once per solve).
// M: the input count of the instantiation (Eigen::Dynamic: bounded by kMaxInput).
template <int M>
struct FastFormT {
  bool transformed = false;
  Mat6 F, Ft, Finv;  // Ft = F' in the general form only
  MatM6<M> N;        // m x 6
};
using FastForm = FastFormT<Eigen::Dynamic>;

// Which recursion a solve runs. automatic: the transformed form when F is well
// conditioned (kappa_F(F) <= 1e2) and Q definite, the general form otherwise. The forced
// choices exist for tests; transformed falls back to general when F is singular.
enum class FormChoice { automatic, general, transformed };

// The ua-DARE solver. Construction validates and factors the weights; solve() is
// allocation free and does not re-validate (call validate_horizon at the edges).
//
// Sizes: m = R's size; a horizon's B must be 6 x m. The arithmetic runs in the
// instantiation for m (input_shape, types.hpp), chosen at construction: one switch on a
// constant per solve, fixed-size types inside; `fallback` forces the bounded-dynamic one.
//
// Fast form: B is constant over the horizon, so with R = L L' and C = B L^-T every stage
// is written through a 6x6 factor F with F F' = C C' = B R^-1 B' (from a QR of C', so it
// exists for a rank-deficient B) and the SPD matrix W = I + F' P F (SPD for any PSD P).
// This is the push-through identity of model.md without ever inverting P or G.
class UaDareSolver {
 public:
  explicit UaDareSolver(const Weights& w, bool fallback = false);
  int inputs() const { return m_; }
  bool fallback() const { return fallback_; }
  void solve(const Horizon& h, Plan& out) const { solve(h, out, nullptr); }
  // As above; fills *trace as well when trace is not null.
  void solve(const Horizon& h, Plan& out, RiccatiTrace* trace) const;
  // J* = e0'P(0)e0 + 2 e0'p(0) + c(0) alone: the backward half of solve(), without the
  // controls, for callers that only rank horizons by their predicted cost (pose choice).
  // The same bits as solve()'s Plan::cost; `scratch` receives P0, p0, c0 and cost only.
  double predicted_cost(const Horizon& h, Plan& scratch) const;
  // The factors a solve of a horizon with this B uses, and which form it runs (shared with
  // the solvers built on the same stages, such as the LEQG solver).
  void fast_form(const Mat6U& B, FastForm& f, FormChoice choice = FormChoice::automatic) const {
    fast_form_m<Eigen::Dynamic>(B, f, choice);
  }
  // The same in the instantiation for M inputs (M = inputs(), or Dynamic).
  template <int M>
  void fast_form_m(const Mat6U& B, FastFormT<M>& f, FormChoice choice = FormChoice::automatic) const;
  const Weights& weights() const { return w_; }

 private:
  // Returns true when the transformed form ran. With cost_only, only out.P0, p0, c0 and
  // cost are set.
  bool solve_path(const Horizon& h, Plan& out, RiccatiTrace* trace, FormChoice choice, bool cost_only = false) const;
  template <int M>
  bool solve_path_m(const Horizon& h, Plan& out, RiccatiTrace* trace, FormChoice choice, bool cost_only) const;
  template <int M>
  void solve_general(const Horizon& h, const FastFormT<M>& f, Plan& out, RiccatiTrace* trace, bool cost_only) const;
  template <int M>
  void solve_transformed(const Horizon& h, const FastFormT<M>& f, Plan& out, RiccatiTrace* trace,
                         bool cost_only) const;
  friend struct UaDareSolverTestAccess;

  Weights w_;
  int m_ = 9;
  bool fallback_ = false;
  MatU Linv_;               // L^-1 (lower triangular) with R = L L'
  bool r_diagonal_ = false;  // R diagonal (the paper's R = I): C = B L^-T costs 54 products
  // Q positive definite with cond(Q) <= 1e6: P(k) >= Q keeps P(k) = F^-T S(k) F^-1 away
  // from the rounding that the transformed form spreads over it. Otherwise (zero rows of Q
  // and its exact null space in P) only the general form runs.
  bool q_definite_ = false;
};

// Reference implementation: the textbook 9x9 recursion of model.md, used by tests and
// benchmarks as the dense truth beside the fast path.
void solve_textbook(const Weights& w, const Horizon& h, Plan& out, RiccatiTrace* trace = nullptr);

}  // namespace uampc
