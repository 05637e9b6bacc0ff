#include "solvers/leqg.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <limits>

#include <Eigen/Eigenvalues>


#include "solvers/kernels6.hpp"
#include "solvers/transformed_form.hpp"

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

// PK = P K and A = K'PK. K is D K3 (zero below row 3) in the general form, so only P's
// first three columns are read; in the transformed form K = F^-1 D K3 is full (Full).
template <bool Full>
void noise_gram(const Mat6& P, const Mat63& K, Mat63& PK, Mat3& A) {
  if constexpr (Full) {
    PK.noalias() = P.lazyProduct(K);
    A.noalias() = K.transpose().lazyProduct(PK);
  } else {
    PK.noalias() = P.leftCols<3>().lazyProduct(K.topRows<3>());
    A.noalias() = K.topRows<3>().transpose().lazyProduct(PK.topRows<3>());
  }
}

// The risk update (docs/leqg.md, eq. L2-L3) of a quadratic x'Px + 2x'p with Gamma = L
// diag(dg) L' = I - theta K'PK already factored:
//   Pout = base + P + theta P K Gamma^-1 K'P = base + P + sum_j (theta / dg_j) Y_j Y_j',  Y = P K L^-T,
// (without base when it is null; Full as for noise_gram)
//   pout = p + theta P K Gamma^-1 K'p = p + sum_j (theta / dg_j) z_j Y_j,                z = L^-1 K'p,
//   *quad = theta p'K Gamma^-1 K'p.
template <bool Full>
void risk_update(const Mat6* base, const Mat6& P, const Mat63& PK, const Mat63& K, const Mat3& L, const Vec3& dg,
                 double theta, Mat6& Pout, const Vec6* p, Vec6* pout, double* quad) {
  Mat63 Y = PK;  // Y L' = P K, column by column
  for (int j = 1; j < 3; ++j)
    for (int m = 0; m < j; ++m) Y.col(j) -= L(j, m) * Y.col(m);
  if (base) {
    Pout = *base + P;
  } else {
    Pout = P;
  }
  for (int j = 0; j < 3; ++j) {
    const Vec6 yj = (theta / dg(j)) * Y.col(j);
    for (int c = 0; c < 6; ++c) Pout.col(c) += Y(c, j) * yj;
  }
  Pout.triangularView<Eigen::StrictlyUpper>() = Pout.transpose();  // exactly symmetric
  if (!p) return;
  Vec3 z;
  if constexpr (Full) {
    z.noalias() = K.transpose() * *p;
  } else {
    z.noalias() = K.topRows<3>().transpose() * p->head<3>();
  }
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

// What a stage leaves for the caller (and the trace).
struct StageWork {
  Mat63 PK, PKc;
  Mat3 L, Lc;
  Vec3 dg, dgc;
  Mat3 A;  // K'P(k+1)K
  Mat6 Pc;
  Vec6 pc;
  double logterm = 0.0;
};

// One stage of the P recursion in the general form, shared by recurse() and margin() so
// that both compute the same bits: the breakdown check on Gamma = I - theta K'P(k+1)K (its
// smallest pivot is returned), then P(k) = Q + Pc + theta Pc K Gamma_c^-1 K'Pc with Pc the
// ua-DARE's (I + P G)^-1 P and Gamma_c = I - theta K'Pc K >= Gamma (docs/leqg.md,
// "Computing it"). Unlike P~, Pc and Gamma_c stay bounded as Gamma becomes singular.
// Returns -1 when Gamma_c is not positive definite (rounding only: Gamma_c >= Gamma).
// With `g` (= P(k+1) d_k + p(k+1), and g'F in row 6 of X) it also forms
// pc = (I + P G)^-1 g, p(k) = pc + theta Pc K Gamma_c^-1 K'pc and *quad = theta pc'K Gamma_c^-1 K'pc.
template <class Form>
double p_stage(const Mat6& Q, const Mat6& P, const Mat63& K, const Form& f, double theta, Mat86& X, Mat6& W,
               Vec6& dinv, StageWork& s, Mat6& Pk, const Vec6* g = nullptr, Vec6* pk = nullptr,
               double* quad = nullptr) {
  noise_gram<false>(P, K, s.PK, s.A);
  const double smallest = gamma_ldl(s.A, theta, s.L, s.dg, g ? &s.logterm : nullptr);
  Mat6 Ys;
  general_stage(P, f.F, f.Ft, X, W, dinv, Ys);
  s.Pc = P;
  s.Pc.noalias() -= Ys.lazyProduct(X.topRows<6>().transpose());
  s.Pc.triangularView<Eigen::StrictlyUpper>() = s.Pc.transpose();  // exactly symmetric
  Mat3 A;
  noise_gram<false>(s.Pc, K, s.PKc, A);
  if (!(gamma_ldl(A, theta, s.Lc, s.dgc, nullptr) > 0.0)) return -1.0;
  if (g) {
    s.pc = *g;
    s.pc.noalias() -= X.topRows<6>() * dinv.cwiseProduct(X.row(6).transpose());
  }
  risk_update<false>(&Q, s.Pc, s.PKc, K, s.Lc, s.dgc, theta, Pk, g ? &s.pc : nullptr, pk, quad);
  return smallest;
}

// The same stage in the transformed form (S = F'PF, pt = F'p, Kt = F^-1 K; the ua-DARE's
// kernels6::transformed_stage): Z = S W^-1 is the transformed Pc, Gamma = I - theta Kt'S Kt
// and Gamma_c = I - theta Kt'Z Kt are the general form's Gammas (Kt'S Kt = K'PK), and
//   Zc = Z + theta Z Kt Gamma_c^-1 Kt'Z = S(k) - Qt,
//   pt(k) = zt + theta Z Kt Gamma_c^-1 Kt'zt,  zt = W^-1 gt,
// *gWg = gt'W^-1 gt and *quad = theta zt'Kt Gamma_c^-1 Kt'zt. Zc is also what the forward
// pass needs: u*(k) = -N (Zc et + pt(k)), as in the ua-DARE (docs/leqg.md, "Computing it").
// Zc does not depend on gt, so margin() (gt = 0) and recurse() compute the same S(k).
double p_stage_transformed(const Mat6& S, const Vec6& gt, const Mat63& Kt, double theta, Mat86& X, Mat86& Xs,
                           StageWork& s, Mat6& Zc, Vec6* ptk = nullptr, double* gWg = nullptr,
                           double* quad = nullptr) {
  noise_gram<true>(S, Kt, s.PK, s.A);
  const double smallest = gamma_ldl(s.A, theta, s.L, s.dg, ptk ? &s.logterm : nullptr);
  const double gw = transformed_stage(S, gt, X, Xs, s.Pc, s.pc);
  Mat3 A;
  noise_gram<true>(s.Pc, Kt, s.PKc, A);
  if (!(gamma_ldl(A, theta, s.Lc, s.dgc, nullptr) > 0.0)) return -1.0;
  risk_update<true>(nullptr, s.Pc, s.PKc, Kt, s.Lc, s.dgc, theta, Zc, ptk ? &s.pc : nullptr, ptk, quad);
  if (gWg) *gWg = gw;
  return smallest;
}

// d_k = r(k) - r(k+1) - D mu.
Vec6 mean_step(const Horizon& h, int k) {
  Vec6 d = reference_step(h, k);
  d.head<3>() -= h.human.mu;
  return d;
}

// The noise factor in the coordinates of the form: K = D K3 (general) or F^-1 D K3
// (transformed); and the terminal matrix there, Q or Qt = F'QF.
struct NoiseForm {
  Mat63 K;
  Mat6 Qf;
};
template <class Form>
NoiseForm noise_form(const Mat6& Q, const Mat3& sigma, const Form& f) {
  NoiseForm n;
  n.K = noise_factor(sigma);
  if (f.transformed) {
    const Mat63 K = n.K;
    n.K.noalias() = f.Finv.template leftCols<3>().lazyProduct(K.topRows<3>());
    congruence_lower(f.F, Q, n.Qf);
  } else {
    n.Qf = Q;
  }
  return n;
}

// The smallest pivot of the Gammas over every stage (the P half of recurse(), through the
// same stage functions, so that margin > 0 exactly when solve(theta) succeeds). Past a
// stage that breaks down the recursion goes on through Pc, which stays bounded. With `phi`,
// also phi(theta) = min_k 1 / lambda_max(A_k(theta)), A_k = K'P(k+1)K: theta is admissible
// iff theta < phi(theta), and phi(theta) >= theta* for every admissible theta (each A_k
// grows with theta). -1 when the continuation itself fails.
template <class Form>
double margin(const NoiseForm& n, int H, double theta, const Form& f, double* phi) {
  Mat6 P = n.Qf, W, Pk;
  Vec6 dinv;
  Mat86 X, Xs;
  X.bottomRows<2>().setZero();
  const Vec6 zero = Vec6::Zero();
  StageWork s;
  double smallest = kInf;
  if (phi) *phi = kInf;
  for (int k = H - 1; k >= 0; --k) {
    double m;
    if (f.transformed) {
      m = p_stage_transformed(P, zero, n.K, theta, X, Xs, s, Pk);
      Pk += n.Qf;
    } else {
      m = p_stage(n.Qf, P, n.K, f, theta, X, W, dinv, s, Pk);
    }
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

// Terminal conditions of a trace: P(H) = Q, p(H) = 0, c(H) = 0.
void start_trace(LeqgTrace& t, int H, double theta, const Mat6& Q) {
  const auto last = static_cast<std::size_t>(H);
  t.H = H;
  t.theta = theta;
  t.P[last] = Q;
  t.p[last].setZero();
  t.c[last] = 0.0;
}

// Stage k of a trace, in the general coordinates whatever form ran: P(k), p(k), c(k), d_k,
// and P~, p~ of the criterion's own form (eq. L2, L3) from P(k+1), p(k+1), for the tests'
// policy. K = D K3.
void trace_stage(LeqgTrace& t, int k, const Mat63& K, const Mat6& Pn, const Vec6& pn, const Mat6& Pk, const Vec6& pk,
                 double c, const Vec6& d) {
  const auto i = static_cast<std::size_t>(k);
  Mat63 PK;
  Mat3 A, L;
  Vec3 dg;
  noise_gram<false>(Pn, K, PK, A);
  gamma_ldl(A, t.theta, L, dg, nullptr);
  double unused = 0.0;
  risk_update<false>(nullptr, Pn, PK, K, L, dg, t.theta, t.Pt[i], &pn, &t.pt[i], &unused);
  t.P[i] = Pk;
  t.p[i] = pk;
  t.c[i] = c;
  t.d[i] = d;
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

LeqgSolver::LeqgSolver(const Weights& w) : ua_(w) {}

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

bool LeqgSolver::recurse(const Horizon& h, double theta, Plan& out, LeqgTrace* trace, int* broken_stage,
                         FormChoice choice) const {
  // The instantiation for the robot's input count (types.hpp, input_shape), as the ua-DARE's.
  return input_shape(ua_.inputs(), ua_.fallback(), [&](auto shape) {
    constexpr int M = decltype(shape)::value;
    FastFormT<M> f;
    ua_.fast_form_m<M>(h.B, f, choice);
    if (f.transformed) return recurse_transformed(h, theta, f, out, trace, broken_stage);
    return recurse_general(h, theta, f, out, trace, broken_stage);
  });
}

template <class Form>
bool LeqgSolver::recurse_general(const Horizon& h, double theta, const Form& f, Plan& out, LeqgTrace* trace,
                                 int* broken_stage) const {
  const int H = h.H;
  const Mat6& Q = ua_.weights().Q;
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
  if (trace) start_trace(*trace, H, theta, Q);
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
    if (trace) trace_stage(*trace, k, K, Pn, p, P[i], pk, c, d[i]);
    p = pk;
    PK[i] = s.PK;
    Lc[i] = s.Lc;
    dgc[i] = s.dgc;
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
    store_input(k, f.N, s1, out.u[i]);
    e += d[i];
    e.noalias() -= f.F.lazyProduct(s1);
    if (trace) trace->e[i + 1] = e;
  }
  return true;
}

template <class Form>
[[gnu::flatten]] bool LeqgSolver::recurse_transformed(const Horizon& h, double theta, const Form& f, Plan& out, LeqgTrace* trace,
                                     int* broken_stage) const {
  const int H = h.H;
  const Mat6& Q = ua_.weights().Q;
  const Mat6& Finv = f.Finv;
  const NoiseForm n = noise_form(Q, h.human.sigma, f);
  const Mat6& Qt = n.Qf;
  const Mat63 K = trace ? noise_factor(h.human.sigma) : Mat63::Zero();  // D K3, for the trace

  std::array<Mat6, kMaxHorizon + 1> S;  // S(0..H) = F'P(k)F
  std::array<Mat6, kMaxHorizon> Zc;     // S(k) - Qt
  std::array<Vec6, kMaxHorizon> ptk;    // pt(k) = F'p(k)
  std::array<Vec6, kMaxHorizon> dt;     // F^-1 d_k
  const auto last = static_cast<std::size_t>(H);
  S[last] = Qt;
  Vec6 pt = Vec6::Zero();
  double c = 0.0;
  if (trace) start_trace(*trace, H, theta, Q);
  Mat86 X, Xs;
  X.row(7).setZero();
  StageWork s;
  for (int k = H - 1; k >= 0; --k) {
    const auto i = static_cast<std::size_t>(k);
    const Mat6& Sn = S[i + 1];
    const Vec6 d = mean_step(h, k);
    dt[i].noalias() = Finv.lazyProduct(d);
    Vec6 Sd;
    Sd.noalias() = Sn.lazyProduct(dt[i]);
    const Vec6 gt = Sd + pt;
    double gWg = 0.0, quad = 0.0;
    if (!(p_stage_transformed(Sn, gt, n.K, theta, X, Xs, s, Zc[i], &ptk[i], &gWg, &quad) > 0.0)) {
      if (broken_stage) *broken_stage = k;
      return false;
    }
    // As the general form's constant: dt'S dt + 2 dt'pt = d'P d + 2 d'p.
    c += dt[i].dot(Sd + 2.0 * pt) - gWg + quad + s.logterm;
    S[i] = Qt + Zc[i];
    if (trace) {
      Mat6 Pk;
      congruence_lower(Finv, S[i], Pk);
      const Vec6 pk = Finv.transpose() * ptk[i];
      trace_stage(*trace, k, K, trace->P[i + 1], trace->p[i + 1], Pk, pk, c, d);
    }
    pt = ptk[i];
  }

  out.H = H;
  transformed_form::finish(f, S[0], pt, c, h.e0, trace ? &trace->P[0] : nullptr, trace ? &trace->p[0] : nullptr, out);
  // Zc_k et + pt(k) is W~^-1 F'(P~ (e + d_k) + p~) with W~ = I + F'P~F: the ua-DARE's
  // forward pass with its Z replaced by Zc.
  transformed_form::forward(f, H, h.e0, Zc, ptk, dt, out, trace ? &trace->e : nullptr);
  return true;
}

double LeqgSolver::breakdown(const Horizon& h) const {
  if (h.human.sigma.isZero(0.0)) return kInf;
  FastForm f;
  ua_.fast_form(h.B, f);
  const NoiseForm n = noise_form(ua_.weights().Q, h.human.sigma, f);
  // theta* solves theta = phi(theta) (docs/leqg.md, "Breakdown"), and psi = phi - theta
  // falls with slope about -1 (phi moves slowly): regula falsi (Illinois) on psi, each
  // point classified by the solver's own test (margin > 0), with a bisection whenever the
  // bracket fails to halve over two steps. Bracket: [0, phi(0)], since phi(0) >= theta*.
  double phi = kInf;
  margin(n, h.H, 0.0, f, &phi);
  if (!std::isfinite(phi)) return kInf;  // no stage sees the noise
  double lo = 0.0, psi_lo = phi;
  double hi = phi;
  double phi_hi = kInf;
  if (margin(n, h.H, hi, f, &phi_hi) > 0.0) return hi;  // rounding at the bound itself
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
    const double m = margin(n, h.H, t, f, &phi_t);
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
