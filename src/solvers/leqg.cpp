#include "solvers/leqg.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>


#include "solvers/kernels6.hpp"

namespace uampc {

namespace {

using namespace kernels6;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Gamma = I3 - theta A = L diag(dg) L' (A = K'PK symmetric 3x3), written with pivots
// dg_j = 1 - theta s_j, s_j the pivots of A's theta-scaled Schur complements, so that
// log det Gamma stays accurate as theta -> 0; *logterm gets -(1/theta) log det Gamma
// (-> Tr A). Returns the smallest pivot: positive iff Gamma is
// positive definite (the factorisation stops at the first pivot that is not; a NaN pivot
// counts as -1).
double gamma_ldl(Mat3 W, double theta, Mat3& L, Vec3& dg, double* logterm) {
  L.setIdentity();
  double smallest = kInf;
  Vec3 x;  // -theta s_j
  for (int j = 0; j < 3; ++j) {
    const double s = W(j, j);
    x(j) = -theta * s;
    dg(j) = 1.0 + x(j);
    if (!(dg(j) > 0.0)) return std::isnan(dg(j)) ? -1.0 : std::min(smallest, dg(j));
    smallest = std::min(smallest, dg(j));
    const double f = theta / dg(j);
    for (int i = j + 1; i < 3; ++i) {
      L(i, j) = -theta * W(i, j) / dg(j);
      for (int m = j + 1; m <= i; ++m) W(i, m) += f * W(i, j) * W(m, j);
    }
    for (int i = j + 1; i < 3; ++i)
      for (int m = i + 1; m < 3; ++m) W(i, m) = W(m, i);
  }
  if (logterm) {
    // det Gamma - 1 = prod (1 + x_j) - 1, expanded so that no 1 is subtracted: one log1p
    // per stage, accurate as theta -> 0 (every x_j <= 0: A is positive semidefinite).
    const double y = x(0) + x(1) + x(2) + x(0) * x(1) + x(0) * x(2) + x(1) * x(2) + x(0) * x(1) * x(2);
    *logterm = theta == 0.0 ? W.trace() : -std::log1p(y) / theta;  // -> Tr A as theta -> 0
  }
  return smallest;
}

// A = K'PK from P K = P.leftCols<3>() K3.
void noise_gram(const Mat6& P, const Mat63& K, Mat63& PK, Mat3& A) {
  PK.noalias() = P.leftCols<3>().lazyProduct(K.topRows<3>());
  A.noalias() = K.topRows<3>().transpose().lazyProduct(PK.topRows<3>());
}

// The risk update (docs/leqg.md, eq. L2-L3) of a quadratic x'Px + 2x'p with Gamma = L
// diag(dg) L' = I - theta K'PK already factored:
//   Pout = base + P + theta P K Gamma^-1 K'P = base + P + sum_j (theta / dg_j) Y_j Y_j',  Y = P K L^-T,
//   pout = p + theta P K Gamma^-1 K'p = p + sum_j (theta / dg_j) z_j Y_j,                z = L^-1 K'p,
//   *quad = theta p'K Gamma^-1 K'p.
void risk_update(const Mat6& base, const Mat6& P, const Mat63& PK, const Mat63& K, const Mat3& L, const Vec3& dg,
                 double theta, Mat6& Pout, const Vec6* p, Vec6* pout, double* quad) {
  Mat63 Y = PK;  // Y L' = P K, column by column
  for (int j = 1; j < 3; ++j)
    for (int m = 0; m < j; ++m) Y.col(j) -= L(j, m) * Y.col(m);
  Pout = base + P;
  for (int j = 0; j < 3; ++j) {
    const Vec6 yj = (theta / dg(j)) * Y.col(j);
    for (int c = 0; c < 6; ++c) Pout.col(c) += Y(c, j) * yj;
  }
  Pout.triangularView<Eigen::StrictlyUpper>() = Pout.transpose();  // exactly symmetric
  if (!p) return;
  Vec3 z;
  z.noalias() = K.topRows<3>().transpose() * p->head<3>();
  for (int j = 1; j < 3; ++j)
    for (int m = 0; m < j; ++m) z(j) -= L(j, m) * z(m);
  *pout = *p;
  double q = 0.0;
  for (int j = 0; j < 3; ++j) {
    const double a = theta / dg(j) * z(j);
    *pout += a * Y.col(j);
    q += a * z(j);
  }
  *quad = q;
}

// Gamma^-1 b from its factors.
Vec3 gamma_solve(const Mat3& L, const Vec3& dg, Vec3 b) {
  for (int j = 1; j < 3; ++j)
    for (int m = 0; m < j; ++m) b(j) -= L(j, m) * b(m);
  b.array() /= dg.array();
  for (int j = 1; j >= 0; --j)
    for (int m = j + 1; m < 3; ++m) b(j) -= L(m, j) * b(m);
  return b;
}

// What one solve shares between its stages: R^-1 B' = N F', F F' = B R^-1 B' (model.md,
// "A cheaper, equivalent form", through the LQ factor of C = B L^-T as the ua-DARE's
// general form).
struct Factors {
  Mat6 F, Ft;
  Mat96 N;
};

// The ua-DARE's general-form stage on P = P(k+1) without its Q: Pc = P - Y D^-1 Y' =
// (I + P G)^-1 P with [Y; y'] = [P F; g'F] L^-T and W = I + F'PF = L D L'. Row 6 of X
// carries g'F on entry (zero when only P is wanted) and y' on return.
void riccati_stage(const Mat6& P, const Factors& f, Mat86& X, Mat6& W, Vec6& dinv, Mat6& Pc) {
  for (int j = 0; j < 6; ++j) {
    Vec6 t = f.F(j, j) * P.col(j);
    for (int m = j + 1; m < 6; ++m) t += f.F(m, j) * P.col(m);
    X.col(j).head<6>() = t;
  }
  for (int j = 0; j < 6; ++j) {
    Vec6 wj = X(j, j) * f.Ft.col(j);
    for (int m = j + 1; m < 6; ++m) wj += X(m, j) * f.Ft.col(m);
    W.col(j) = wj;
    W(j, j) += 1.0;
  }
  ldlt_solve6(W, X, dinv);
  const auto Y = X.topRows<6>();
  Mat6 Ys;
  Ys.noalias() = Y * dinv.asDiagonal();
  Pc = P;
  Pc.noalias() -= Ys.lazyProduct(Y.transpose());
  Pc.triangularView<Eigen::StrictlyUpper>() = Pc.transpose();  // exactly symmetric
}

// One stage of the P recursion, shared by recurse() and margin() so that both compute the
// same bits: the breakdown check on Gamma = I - theta K'P(k+1)K (its smallest pivot is
// returned), then P(k) = Q + Pc + theta Pc K Gamma_c^-1 K'Pc with Pc the ua-DARE's
// (I + P G)^-1 P and Gamma_c = I - theta K'Pc K >= Gamma (docs/leqg.md, "Computing it").
// Unlike P~, Pc and Gamma_c stay bounded as Gamma becomes singular. Returns -1 when
// Gamma_c is not positive definite (rounding only: Gamma_c >= Gamma).
// With `g` (= P(k+1) d_k + p(k+1), and g'F in row 6 of X) it also forms
// pc = (I + P G)^-1 g, p(k) = pc + theta Pc K Gamma_c^-1 K'pc and *quad = theta pc'K Gamma_c^-1 K'pc.
struct StageWork {
  Mat63 PK, PKc;
  Mat3 L, Lc;
  Vec3 dg, dgc;
  Mat3 A;  // K'P(k+1)K
  Mat6 Pc;
  Vec6 pc;
  double logterm = 0.0;
};
double p_stage(const Mat6& Q, const Mat6& P, const Mat63& K, const Factors& f, double theta, Mat86& X, Mat6& W,
               Vec6& dinv, StageWork& s, Mat6& Pk, const Vec6* g = nullptr, Vec6* pk = nullptr,
               double* quad = nullptr) {
  noise_gram(P, K, s.PK, s.A);
  const double smallest = gamma_ldl(s.A, theta, s.L, s.dg, g ? &s.logterm : nullptr);
  riccati_stage(P, f, X, W, dinv, s.Pc);
  Mat3 A;
  noise_gram(s.Pc, K, s.PKc, A);
  if (!(gamma_ldl(A, theta, s.Lc, s.dgc, nullptr) > 0.0)) return -1.0;
  if (g) {
    s.pc = *g;
    s.pc.noalias() -= X.topRows<6>() * dinv.cwiseProduct(X.row(6).transpose());
  }
  risk_update(Q, s.Pc, s.PKc, K, s.Lc, s.dgc, theta, Pk, g ? &s.pc : nullptr, pk, quad);
  return smallest;
}

Factors factors(const Horizon& h, const Mat9& Linv, bool r_diagonal) {
  Mat69 C;
  Mat96 E;
  Factors f;
  if (r_diagonal) {
    C.noalias() = h.B * Linv.diagonal().asDiagonal();
  } else {
    C.noalias() = h.B.lazyProduct(Linv.transpose());
  }
  gram_factor(C, f.F, E);
  f.Ft = f.F.transpose();
  if (r_diagonal) {
    f.N.noalias() = Linv.diagonal().asDiagonal() * E;
  } else {
    f.N.noalias() = Linv.transpose().lazyProduct(E);
  }
  return f;
}

// d_k = r(k) - r(k+1) - D mu.
Vec6 mean_step(const Horizon& h, int k) {
  Vec6 d = reference_step(h, k);
  d.head<3>() -= h.human.mu;
  return d;
}

// The smallest pivot of the Gammas over every stage (the P half of recurse(), through the
// same p_stage, so that margin > 0 exactly when solve(theta) succeeds). Past a stage that
// breaks down the recursion goes on through Pc, which stays bounded. With `phi`, also
// phi(theta) = min_k 1 / lambda_max(A_k(theta)), A_k = K'P(k+1)K: theta is admissible
// iff theta < phi(theta), and phi(theta) >= theta* for every admissible theta (each A_k
// grows with theta). -1 when the continuation itself fails.
double margin(const Mat6& Q, int H, double theta, const Mat63& K, const Factors& f, double* phi) {
  Mat6 P = Q, W, Pk;
  Vec6 dinv;
  Mat86 X;
  X.bottomRows<2>().setZero();
  StageWork s;
  double smallest = kInf;
  if (phi) *phi = kInf;
  for (int k = H - 1; k >= 0; --k) {
    const double m = p_stage(Q, P, K, f, theta, X, W, dinv, s, Pk);
    if (m == -1.0) return -1.0;
    smallest = std::min(smallest, m);
    if (phi) {
      Eigen::SelfAdjointEigenSolver<Mat3> es;
      es.computeDirect(s.A, Eigen::EigenvaluesOnly);
      const double lambda = es.eigenvalues()(2);
      if (lambda > 0.0) *phi = std::min(*phi, 1.0 / lambda);
    }
    P = Pk;
  }
  return smallest;
}

}  // namespace

Mat63 noise_factor(const Mat3& sigma) {
  // Cholesky with diagonal pivoting, written out (Eigen's LDLT costs several times this at
  // 3x3): a pivot at rounding level of the trace ends the factor (Sigma of lower rank).
  Mat3 S = sigma;
  Mat63 K = Mat63::Zero();
  std::array<int, 3> order{0, 1, 2};
  const double tol = 1e-14 * std::max(sigma.trace(), 0.0);
  for (int j = 0; j < 3; ++j) {
    int best = j;
    for (int i = j + 1; i < 3; ++i)
      if (S(order[static_cast<std::size_t>(i)], order[static_cast<std::size_t>(i)]) >
          S(order[static_cast<std::size_t>(best)], order[static_cast<std::size_t>(best)]))
        best = i;
    std::swap(order[static_cast<std::size_t>(j)], order[static_cast<std::size_t>(best)]);
    const int pj = order[static_cast<std::size_t>(j)];
    const double piv = S(pj, pj);
    if (!(piv > tol)) break;
    const double l = std::sqrt(piv);
    K(pj, j) = l;
    for (int i = j + 1; i < 3; ++i) {
      const int pi = order[static_cast<std::size_t>(i)];
      K(pi, j) = S(pi, pj) / l;
    }
    for (int i = j + 1; i < 3; ++i) {
      const int pi = order[static_cast<std::size_t>(i)];
      for (int m = j + 1; m < 3; ++m) {
        const int pm = order[static_cast<std::size_t>(m)];
        S(pi, pm) -= K(pi, j) * K(pm, j);
      }
    }
  }
  return K;
}

LeqgSolver::LeqgSolver(const Weights& w) : ua_(w) {
  const Eigen::LLT<Mat9> llt(ua_.weights().R);
  Linv_ = llt.matrixL().solve(Mat9::Identity());
  r_diagonal_ = ua_.weights().R.isDiagonal(0.0);
  if (r_diagonal_) Linv_ = Mat9(Linv_.diagonal().asDiagonal());
}

bool LeqgSolver::solve(const Horizon& h, double theta, Plan& out, LeqgTrace* trace, int* broken_stage) const {
  if (theta == 0.0 || h.human.sigma.isZero(0.0)) {
    // The criterion is the expected cost: the ua-DARE, on its own path.
    RiccatiTrace* rt = nullptr;
    RiccatiTrace local;
    if (trace) rt = &local;
    ua_.solve(h, out, rt);
    if (trace) {
      trace->H = h.H;
      trace->theta = theta;
      for (int k = 0; k <= h.H; ++k) {
        const auto i = static_cast<std::size_t>(k);
        trace->P[i] = local.P[i];
        trace->p[i] = local.p[i];
        trace->c[i] = local.c[i];
        trace->e[i] = local.e[i];
        if (k < h.H) {
          trace->Pt[i] = local.P[i + 1];
          trace->pt[i] = local.p[i + 1];
          trace->d[i] = local.d[i];
        }
      }
    }
    return true;
  }
  return recurse(h, theta, out, trace, broken_stage);
}

bool LeqgSolver::recurse(const Horizon& h, double theta, Plan& out, LeqgTrace* trace, int* broken_stage) const {
  const int H = h.H;
  const Mat6& Q = ua_.weights().Q;
  const Factors f = factors(h, Linv_, r_diagonal_);
  const Mat63 K = noise_factor(h.human.sigma);

  std::array<Mat6, kMaxHorizon + 1> P;  // P(0..H)
  std::array<Mat6, kMaxHorizon> Wf;     // factors of W(k) = I + F'P(k+1)F
  std::array<Vec6, kMaxHorizon> Dinv;
  std::array<Vec6, kMaxHorizon> g;      // P(k+1) d_k + p(k+1)
  std::array<Vec6, kMaxHorizon> d;
  std::array<Mat63, kMaxHorizon> PK;    // P(k+1) K
  std::array<Mat3, kMaxHorizon> Lc;     // Gamma_c = Lc diag(dgc) Lc'
  std::array<Vec3, kMaxHorizon> dgc;
  const auto last = static_cast<std::size_t>(H);
  P[last] = Q;
  Vec6 p = Vec6::Zero();
  double c = 0.0;
  if (trace) {
    trace->H = H;
    trace->theta = theta;
    trace->P[last] = Q;
    trace->p[last].setZero();
    trace->c[last] = 0.0;
  }
  Mat86 X;
  X.row(7).setZero();
  StageWork s;
  for (int k = H - 1; k >= 0; --k) {
    const auto i = static_cast<std::size_t>(k);
    const Mat6& Pn = P[i + 1];
    d[i] = mean_step(h, k);
    Vec6 Pd;
    Pd.noalias() = Pn.lazyProduct(d[i]);
    g[i] = Pd + p;
    X.row(6).noalias() = g[i].transpose().lazyProduct(f.F);
    Vec6 pk;
    double quad = 0.0;
    if (!(p_stage(Q, Pn, K, f, theta, X, Wf[i], Dinv[i], s, P[i], &g[i], &pk, &quad) > 0.0)) {
      if (broken_stage) *broken_stage = k;
      return false;
    }
    const auto y = X.row(6).transpose();
    // The ua-DARE's constant without its trace term (eq. 11 corrected), then the risk
    // terms: theta pc'K Gamma_c^-1 K'pc - (1/theta) log det Gamma (docs/leqg.md, eq. L5).
    c += d[i].dot(Pd + 2.0 * p) - y.dot(Dinv[i].cwiseProduct(y)) + quad + s.logterm;
    if (trace) {
      // P~, p~ of the criterion's own form (eq. L2, L3), for the tests' policy.
      double unused = 0.0;
      risk_update(Mat6::Zero(), Pn, s.PK, K, s.L, s.dg, theta, trace->Pt[i], &p, &trace->pt[i], &unused);
    }
    p = pk;
    PK[i] = s.PK;
    Lc[i] = s.Lc;
    dgc[i] = s.dgc;
    if (trace) {
      trace->P[i] = P[i];
      trace->p[i] = p;
      trace->c[i] = c;
      trace->d[i] = d[i];
    }
  }

  out.H = H;
  out.P0 = P[0];
  out.p0 = p;
  out.c0 = c;
  out.cost = h.e0.dot(P[0] * h.e0) + 2.0 * h.e0.dot(p) + c;
  // Forward along the mean trajectory: with v = P(k+1)(e + d_k) + p(k+1),
  // u*(k) = -R^-1 B'(I + P (G - theta K K'))^-1 v = -N W^-1 F' v' (eq. L6), where
  // v' = v + theta P K Gamma_c^-1 K' vc and vc = (I + P G)^-1 v = v - P F W^-1 F' v.
  Vec6 e = h.e0;
  if (trace) trace->e[0] = e;
  for (int k = 0; k < H; ++k) {
    const auto i = static_cast<std::size_t>(k);
    Vec6 v = g[i];
    v.noalias() += P[i + 1].lazyProduct(e);
    Vec6 s0;
    s0.noalias() = f.Ft.lazyProduct(v);
    ldlt_apply6(Wf[i], Dinv[i], s0);
    Vec6 vc = v;
    Vec6 Fs;
    Fs.noalias() = f.F.lazyProduct(s0);
    vc.noalias() -= P[i + 1].lazyProduct(Fs);
    const Vec3 t = gamma_solve(Lc[i], dgc[i], K.topRows<3>().transpose() * vc.head<3>());
    v.noalias() += theta * (PK[i] * t);
    Vec6 s1;
    s1.noalias() = f.Ft.lazyProduct(v);
    ldlt_apply6(Wf[i], Dinv[i], s1);
    out.u[i].noalias() = -f.N.lazyProduct(s1);
    e += d[i];
    e.noalias() -= f.F.lazyProduct(s1);
    if (trace) trace->e[i + 1] = e;
  }
  return true;
}

double LeqgSolver::breakdown(const Horizon& h) const {
  if (h.human.sigma.isZero(0.0)) return kInf;
  const Mat6& Q = ua_.weights().Q;
  const Factors f = factors(h, Linv_, r_diagonal_);
  const Mat63 K = noise_factor(h.human.sigma);
  // theta* solves theta = phi(theta) (docs/leqg.md, "Breakdown"), and psi = phi - theta
  // falls with slope about -1 (phi moves slowly): regula falsi (Illinois) on psi, each
  // point classified by the solver's own test (margin > 0), with a bisection whenever the
  // bracket fails to halve over two steps. Bracket: [0, phi(0)], since phi(0) >= theta*.
  double phi = kInf;
  margin(Q, h.H, 0.0, K, f, &phi);
  if (!std::isfinite(phi)) return kInf;  // no stage sees the noise
  double lo = 0.0, psi_lo = phi;
  double hi = phi;
  double phi_hi = kInf;
  if (margin(Q, h.H, hi, K, f, &phi_hi) > 0.0) return hi;  // rounding at the bound itself
  double psi_hi = std::isfinite(phi_hi) ? std::min(phi_hi - hi, -0.0) : -hi;
  int side = 0;
  double width = hi - lo;
  for (int it = 0; it < 100 && hi - lo > 1e-12 * hi; ++it) {
    double t = (psi_lo - psi_hi) > 0.0 ? lo + psi_lo * (hi - lo) / (psi_lo - psi_hi) : 0.5 * (lo + hi);
    if (it % 2 == 1) {
      if (hi - lo > 0.5 * width) t = 0.5 * (lo + hi);
      width = hi - lo;
    }
    if (!(t > lo && t < hi)) t = 0.5 * (lo + hi);
    double phi_t = kInf;
    const double m = margin(Q, h.H, t, K, f, &phi_t);
    if (m > 0.0) {
      lo = t;
      psi_lo = std::max(phi_t - t, 0.0);
      hi = std::min(hi, phi_t);  // an upper bound from every admissible point
      if (side == -1) psi_hi *= 0.5;
      side = -1;
    } else {
      hi = t;
      psi_hi = (m == -1.0 || !std::isfinite(phi_t)) ? -(t - lo) : std::min(phi_t - t, -0.0);
      if (side == 1) psi_lo *= 0.5;
      side = 1;
    }
  }
  return hi;
}

}  // namespace uampc
