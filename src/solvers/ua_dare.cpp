#include "solvers/ua_dare.hpp"

#include <cmath>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "angles.hpp"
#include "error.hpp"
#include "solvers/kernels6.hpp"
#include "solvers/transformed_form.hpp"

namespace uampc {

namespace {

// Terminal conditions (eq. 12) in a trace: P(H) = Q, p(H) = 0, c(H) = 0.
void start_trace(RiccatiTrace& trace, int H, const Mat6& Q) {
  const auto last = static_cast<std::size_t>(H);
  trace.H = H;
  trace.P[last] = Q;
  trace.p[last].setZero();
  trace.c[last] = 0.0;
}

using namespace kernels6;

// Symmetry and definiteness are judged relative to the size of the matrix, so that a
// weight of 1e4 written with a few decimals is not rejected for its last digit.
constexpr double kSymmetryTolerance = 1e-10;
constexpr double kDefinitenessTolerance = 1e-12;
// Beyond this condition number R cannot be factored reliably in double precision.
constexpr double kMaxConditionR = 1e12;

template <typename Derived>
void require_finite(const Eigen::MatrixBase<Derived>& m, std::string_view name) {
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      if (std::isfinite(m(i, j))) continue;
      if (m.cols() == 1) {
        throw InputError::about(
            std::string(name),
            fmt::format("has a non-finite entry at row {} ({}); every entry must be a finite number", i + 1, m(i, j)));
      }
      throw InputError::about(
          std::string(name),
          fmt::format("has a non-finite entry at row {}, column {} ({}); every entry must be a finite number",
                      i + 1, j + 1, m(i, j)));
    }
  }
}

template <typename Mat>
void require_symmetric(const Mat& m, std::string_view name, std::string_view kind) {
  const double scale = m.cwiseAbs().maxCoeff();
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = j + 1; i < m.rows(); ++i) {
      if (std::abs(m(i, j) - m(j, i)) > kSymmetryTolerance * scale) {
        throw InputError::about(
            std::string(name),
            fmt::format("must be symmetric {}, but row {}, column {} is {:.6g} while row {}, column {} is {:.6g}",
                        kind, i + 1, j + 1, m(i, j), j + 1, i + 1, m(j, i)));
      }
    }
  }
}

// Smallest and largest eigenvalue of a symmetric matrix.
template <typename Mat>
std::pair<double, double> eigen_range(const Mat& m) {
  Eigen::SelfAdjointEigenSolver<Mat> es(m, Eigen::EigenvaluesOnly);
  return {es.eigenvalues()(0), es.eigenvalues()(m.rows() - 1)};
}

template <typename Mat>
void require_psd(const Mat& m, std::string_view name) {
  require_symmetric(m, name, "positive semidefinite");
  const auto [lo, hi] = eigen_range(m);
  if (lo < -kDefinitenessTolerance * std::max(std::abs(hi), 1e-300)) {
    throw InputError::about(std::string(name),
                            fmt::format("must be symmetric positive semidefinite, but its smallest eigenvalue is "
                                        "{:.6g} (largest {:.6g})",
                                        lo, hi));
  }
}

void require_pd(const MatU& m, std::string_view name) {
  require_symmetric(m, name, "positive definite");
  const auto [lo, hi] = eigen_range(m);
  if (!(lo > 0.0)) {
    throw InputError::about(
        std::string(name),
        fmt::format("must be symmetric positive definite, but its smallest eigenvalue is {:.6g} (largest {:.6g})",
                    lo, hi));
  }
  if (hi > kMaxConditionR * lo) {
    throw InputError::about(std::string(name),
                            fmt::format("must be symmetric positive definite and usable in double precision, but "
                                        "its condition number {:.3g} exceeds {:.0e}",
                                        hi / lo, kMaxConditionR));
  }
}

// d_k = r(k) - r(k+1) - D mu (model.md, "ua-DARE, corrected").
Vec6 mean_step(const Horizon& h, int k) {
  Vec6 d = reference_step(h, k);
  d.head<3>() -= h.human.mu;
  return d;
}

// Beyond this Frobenius condition number kappa_F(F) = ||F||_F ||F^-1||_F the transformed
// form is not used: P(k) = F^-T S(k) F^-1 carries rounding of S amplified by up to
// kappa(F)^2, and the tests hold P to 1e-12 of its size (null space of Q, agreement with
// the textbook recursion). kappa_2 <= kappa_F <= 1e2 bounds eps kappa^2 by 2.2e-12; on
// the test instances that take this form the largest difference is 4-6 % of its bound
// (tests/test_ua_dare.cpp, "both paths"). Rank-deficient B and badly scaled R fall back
// to the general form.
constexpr double kMaxFactorCondition = 1e2;
// The transformed form needs Q positive definite, and not nearly singular.
constexpr double kMaxConditionQTransformed = 1e6;

double plan_cost(const Vec6& e0, const Plan& out) {
  return e0.dot(out.P0 * e0) + 2.0 * e0.dot(out.p0) + out.c0;
}

}  // namespace

void validate_weights(const Weights& w) {
  require_finite(w.Q, "Q");
  require_finite(w.R, "R");
  require_psd(w.Q, "Q");
  require_pd(w.R, "R");
}

void validate_belief(const HumanBelief& b) {
  require_finite(b.mu, "mu");
  require_finite(b.sigma, "Sigma");
  require_psd(b.sigma, "Sigma");
}

void validate_horizon(const Horizon& h, std::string_view where) {
  if (h.H < 1 || h.H > kMaxHorizon) {
    throw usage_error("{}.H must be an integer in [1, {}], got {}", where, kMaxHorizon, h.H);
  }
  require_finite(h.B, fmt::format("{}.B", where));
  for (int k = 0; k <= h.H; ++k) {
    require_finite(h.ref[static_cast<std::size_t>(k)], fmt::format("{}.ref({})", where, k));
  }
  require_finite(h.e0, fmt::format("{}.e0", where));
}

Vec6 reference_step(const Horizon& h, int k) {
  const auto i = static_cast<std::size_t>(k);
  Vec6 d = h.ref[i] - h.ref[i + 1];
  for (int j = 3; j < 6; ++j) d(j) = wrap_angle(d(j));
  return d;
}

UaDareSolver::UaDareSolver(const Weights& w, bool fallback)
    : w_(w), m_(static_cast<int>(w.R.rows())), fallback_(fallback) {
  validate_weights(w_);
  if (m_ < 1 || m_ > kMaxInput || w_.R.cols() != m_) {
    throw usage_error("R must be m x m with 1 <= m <= {}, got {} x {}", kMaxInput, w_.R.rows(), w_.R.cols());
  }
  input_shape(m_, fallback_, [&](auto shape) {
    constexpr int M = decltype(shape)::value;
    const Eigen::LLT<MatMM<M>> llt(sized<M, M>(w_.R));
    Linv_ = llt.matrixL().solve(MatMM<M>::Identity(m_, m_));
  });
  r_diagonal_ = w_.R.isDiagonal(0.0);
  if (r_diagonal_) Linv_ = MatU(Linv_.diagonal().asDiagonal());
  const auto [qlo, qhi] = eigen_range(w_.Q);
  q_definite_ = qlo > 0.0 && qhi <= kMaxConditionQTransformed * qlo;
}

void UaDareSolver::solve(const Horizon& h, Plan& out, RiccatiTrace* trace) const {
  solve_path(h, out, trace, FormChoice::automatic);
}

double UaDareSolver::predicted_cost(const Horizon& h, Plan& scratch) const {
  solve_path(h, scratch, nullptr, FormChoice::automatic, true);
  return scratch.cost;
}

template <int M>
void UaDareSolver::fast_form_m(const Mat6U& B_in, FastFormT<M>& f, FormChoice choice) const {
  const auto& B = sized<6, M>(B_in);
  const auto& Linv = sized<M, M>(Linv_);
  const int m = M == Eigen::Dynamic ? m_ : M;
  // Once per solve: C = B L^-T.
  Mat6M<M> C(6, m);
  if (r_diagonal_) {
    C.noalias() = B * Linv.diagonal().asDiagonal();
  } else {
    C.noalias() = B.lazyProduct(Linv.transpose());
  }

  // Transformed form, when F is invertible and well conditioned: F is the Cholesky factor
  // of G = C C' (any F with F F' = G serves), accurate because kappa(F) is small, and
  // R^-1 B' = N F' with N = L^-T C' F^-T.
  if (choice == FormChoice::transformed || (choice == FormChoice::automatic && q_definite_)) {
    Mat6& Fc = f.F;  // G = C C', lower part
    for (int j = 0; j < 6; ++j) {
      Vec6 t = C(j, 0) * C.col(0);
      for (int k = 1; k < m; ++k) t += C(j, k) * C.col(k);
      Fc.col(j) = t;
    }
    if (cholesky6(Fc)) {
      lower_inverse6(Fc, f.Finv);
      const double kappa = Fc.norm() * f.Finv.norm();
      if (std::isfinite(kappa) && (choice == FormChoice::transformed || kappa <= kMaxFactorCondition)) {
        Mat6M<M> FC(6, m);  // F^-1 C
        FC.noalias() = f.Finv.lazyProduct(C);
        if (r_diagonal_) {
          f.N.noalias() = Linv.diagonal().asDiagonal() * FC.transpose();
        } else {
          f.N.noalias() = Linv.transpose().lazyProduct(FC.transpose());
        }
        f.transformed = true;
        return;
      }
    }
  }

  // General form: C = [F 0] H', G = B R^-1 B' = F F', R^-1 B' = N F' with N = L^-T E.
  f.transformed = false;
  MatM6<M> E(m, 6);
  gram_factor<M>(C, f.F, E);
  f.Ft = f.F.transpose();
  if (r_diagonal_) {
    f.N.noalias() = Linv.diagonal().asDiagonal() * E;
  } else {
    f.N.noalias() = Linv.transpose().lazyProduct(E);
  }
}

// Flattened, as one function per instantiation was before there were several: every
// kernel of the recursion inlined into the solve (the same instructions for the Fetch).
[[gnu::flatten]] bool UaDareSolver::solve_path(const Horizon& h, Plan& out, RiccatiTrace* trace, FormChoice choice,
                                               bool cost_only) const {
  return input_shape(m_, fallback_, [&](auto shape) {
    return solve_path_m<decltype(shape)::value>(h, out, trace, choice, cost_only);
  });
}

template <int M>
bool UaDareSolver::solve_path_m(const Horizon& h, Plan& out, RiccatiTrace* trace, FormChoice choice,
                                                 bool cost_only) const {
  FastFormT<M> f;
  fast_form_m<M>(h.B, f, choice);
  if (f.transformed) {
    solve_transformed<M>(h, f, out, trace, cost_only);
  } else {
    solve_general<M>(h, f, out, trace, cost_only);
  }
  return f.transformed;
}

template <int M>
void UaDareSolver::solve_general(const Horizon& h, const FastFormT<M>& f, Plan& out, RiccatiTrace* trace,
                                 bool cost_only) const {
  const int H = h.H;
  const Mat6& Q = w_.Q;
  const Mat3& sigma = h.human.sigma;
  const Mat6& F = f.F;

  // Per stage the recursion needs (I + P G)^-1 applied to P and to g. With T = P F and
  // W = I + F' P F = L D L', Woodbury gives (I + P G)^-1 = I - T W^-1 F'; so with
  // [Y; y'] = [T; g'F] L^-T (kernels6::general_stage):
  //   P(k) = Q + P - Y D^-1 Y'                         (eq. 9: Q + P - P B M P)
  //   p(k) = (I + P G)^-1 g = g - Y D^-1 y             (eq. 10, corrected)
  //   g' B M g = g' G (I + P G)^-1 g = y' D^-1 y       (eq. 11, corrected)
  // W >= I whatever P (singular when Q has zero rows) and G (singular with B).
  std::array<Mat6, kMaxHorizon + 1> P;  // P(0..H)
  std::array<Mat6, kMaxHorizon> Wf;     // factors of W(k) = I + F' P(k+1) F
  std::array<Vec6, kMaxHorizon> Dinv;
  std::array<Vec6, kMaxHorizon> g;  // P(k+1) d_k + p(k+1)
  std::array<Vec6, kMaxHorizon> d;
  const auto last = static_cast<std::size_t>(H);
  P[last] = Q;
  Vec6 p = Vec6::Zero();
  double c = 0.0;
  if (trace) start_trace(*trace, H, Q);
  Mat86 X;
  X.row(7).setZero();
  Mat6 Ys;
  for (int k = H - 1; k >= 0; --k) {
    const auto i = static_cast<std::size_t>(k);
    const Mat6& Pn = P[i + 1];
    d[i] = mean_step(h, k);
    Vec6 Pd;
    Pd.noalias() = Pn.lazyProduct(d[i]);
    g[i] = Pd + p;
    X.row(6).noalias() = g[i].transpose().lazyProduct(F);
    general_stage(Pn, F, f.Ft, X, Wf[i], Dinv[i], Ys);
    const auto Y = X.topRows<6>();
    const auto y = X.row(6).transpose();
    // eq. 11 corrected: d'P d + 2 d'p - g'BMg + Tr(Sigma D'P D)
    c += d[i].dot(Pd + 2.0 * p) - y.dot(Dinv[i].cwiseProduct(y)) + trace_sigma(sigma, Pn);
    p = g[i];
    p.noalias() -= Ys.lazyProduct(y);
    Mat6& Pk = P[i];
    Pk.noalias() = Q + Pn;
    Pk.noalias() -= Ys.lazyProduct(Y.transpose());
    Pk.triangularView<Eigen::StrictlyUpper>() = Pk.transpose();  // exactly symmetric
    if (trace) {
      trace->P[i] = Pk;
      trace->p[i] = p;
      trace->c[i] = c;
      trace->d[i] = d[i];
    }
  }

  out.H = H;
  out.P0 = P[0];
  out.p0 = p;
  out.c0 = c;
  out.cost = plan_cost(h.e0, out);
  if (cost_only) return;

  // Forward along the mean trajectory (eq. 13): u*(k) = -M v with v = P(k+1) e(k) + g_k.
  // By push-through M = R^-1 B' (I + P G)^-1 = N F' (I + P F F')^-1 = N W^-1 F', and
  // B u*(k) = -G (I + P G)^-1 v = -F W^-1 F' v. No difference of large terms is formed, so
  // u keeps its relative accuracy when cheap inputs make P G large.
  Vec6 e = h.e0;
  if (trace) trace->e[0] = e;
  for (int k = 0; k < H; ++k) {
    const auto i = static_cast<std::size_t>(k);
    Vec6 v = g[i];
    v.noalias() += P[i + 1].lazyProduct(e);
    Vec6 s;
    s.noalias() = f.Ft.lazyProduct(v);
    ldlt_apply6(Wf[i], Dinv[i], s);
    store_input(k, f.N, s, out.u[i]);
    e += d[i];
    e.noalias() -= F.lazyProduct(s);
    if (trace) trace->e[i + 1] = e;
  }
}

template <int M>
void UaDareSolver::solve_transformed(const Horizon& h, const FastFormT<M>& f, Plan& out, RiccatiTrace* trace,
                                     bool cost_only) const {
  const int H = h.H;
  const Mat6& Q = w_.Q;
  const Mat3& sigma = h.human.sigma;
  const Mat6& F = f.F;
  const Mat6& Finv = f.Finv;
  const auto last = static_cast<std::size_t>(H);

  // With S = F' P F, pt = F' p, dt_k = F^-1 d_k and Qt = F' Q F the stage reads
  // (W = I + S = L D L'; kernels6::transformed_stage)
  //   S(k) = Qt + S - S W^-1 S,  pt(k) = W^-1 (S dt + pt) = gt - S W^-1 gt,
  //   c(k) = c + dt'S dt + 2 dt'pt - gt'W^-1 gt + Tr(Sigma K'S K),  K = F^-1 D,
  // the general stage without its two 6x6 products with F.
  // Once per solve: Qt = F' Q F, and Tr(Sigma D'P D) = <K Sigma K', S> with K = F^-1 D.
  std::array<Mat6, kMaxHorizon + 1> S;  // S(0..H)
  congruence_lower(F, Q, S[last]);
  const Mat6& Qt = S[last];
  const bool has_sigma = !sigma.isZero(0.0);
  Mat6 Ms;
  if (has_sigma) {
    const Mat63 K = Finv.leftCols<3>();
    const Mat63 KS = K.lazyProduct(sigma);
    Ms.noalias() = KS.lazyProduct(K.transpose());
  }
  std::array<Mat6, kMaxHorizon> Z;    // S(k+1) W^-1 = W^-1 S(k+1) = S(k) - Qt
  std::array<Vec6, kMaxHorizon> ptk;  // pt(k) = W^-1 gt_k
  std::array<Vec6, kMaxHorizon> dt;   // F^-1 d_k
  Vec6 pt = Vec6::Zero();
  double c = 0.0;
  if (trace) start_trace(*trace, H, Q);
  Mat86 X;  // [S; gt'] L^-T, padded to whole packets
  Mat86 Xs;  // X D^-1
  X.row(7).setZero();
  for (int k = H - 1; k >= 0; --k) {
    const auto i = static_cast<std::size_t>(k);
    const Mat6& Sn = S[i + 1];
    const Vec6 d = mean_step(h, k);
    dt[i].noalias() = Finv.lazyProduct(d);
    Vec6 Sd;
    Sd.noalias() = Sn.lazyProduct(dt[i]);
    const Vec6 gt = Sd + pt;
    Mat6& Zk = Z[i];
    Vec6 zt;
    const double gWg = transformed_stage(Sn, gt, X, Xs, Zk, zt);
    // eq. 11 corrected: dt'S dt + 2 dt'pt - gt'W^-1 gt + Tr(Sigma K'S K)
    c += dt[i].dot(Sd + 2.0 * pt) - gWg;
    if (has_sigma) c += Ms.cwiseProduct(Sn).sum();
    pt = zt;
    ptk[i] = pt;
    Mat6& Sk = S[i];
    Sk = Qt + Zk;
    if (trace) {
      congruence_lower(Finv, Sk, trace->P[i]);
      trace->p[i].noalias() = Finv.transpose() * pt;
      trace->c[i] = c;
      trace->d[i] = d;
    }
  }

  // P0 = F^-T S(0) F^-1, p0 = F^-T pt(0): the trace (when filled) holds the same numbers.
  out.H = H;
  transformed_form::finish(f, S[0], pt, c, h.e0, trace ? &trace->P[0] : nullptr, trace ? &trace->p[0] : nullptr, out);
  if (cost_only) return;
  transformed_form::forward(f, H, h.e0, Z, ptk, dt, out, trace ? &trace->e : nullptr);
}

void solve_textbook(const Weights& w, const Horizon& h, Plan& out, RiccatiTrace* trace) {
  const int H = h.H;
  const Mat6& Q = w.Q;
  const Mat6U& B = h.B;
  std::array<MatU6, kMaxHorizon> M;
  std::array<Mat6, kMaxHorizon + 1> P;
  std::array<Vec6, kMaxHorizon + 1> p;
  std::array<Vec6, kMaxHorizon> d;
  const auto last = static_cast<std::size_t>(H);
  P[last] = Q;
  p[last].setZero();
  double c = 0.0;
  if (trace) start_trace(*trace, H, Q);
  for (int k = H - 1; k >= 0; --k) {
    const auto i = static_cast<std::size_t>(k);
    const Mat6& Pn = P[i + 1];
    const Vec6& pn = p[i + 1];
    d[i] = mean_step(h, k);
    const MatU S = w.R + B.transpose() * Pn * B;  // m x m, positive definite
    M[i] = Eigen::LLT<MatU>(S).solve(B.transpose());
    const Mat6 PBM = Pn * B * M[i];
    const Vec6 g = Pn * d[i] + pn;
    Mat6 Pk = Q + Pn - PBM * Pn;  // eq. 9
    P[i] = 0.5 * (Pk + Pk.transpose());
    p[i] = g - PBM * g;  // eq. 10, corrected
    c += d[i].dot(Pn * d[i]) + 2.0 * d[i].dot(pn) - g.dot(B * (M[i] * g)) +
         trace_sigma(h.human.sigma, Pn);  // eq. 11, corrected
    if (trace) {
      trace->P[i] = P[i];
      trace->p[i] = p[i];
      trace->c[i] = c;
      trace->d[i] = d[i];
    }
  }
  out.H = H;
  out.P0 = P[0];
  out.p0 = p[0];
  out.c0 = c;
  out.cost = plan_cost(h.e0, out);
  Vec6 e = h.e0;
  if (trace) trace->e[0] = e;
  for (int k = 0; k < H; ++k) {
    const auto i = static_cast<std::size_t>(k);
    out.u[i] = -M[i] * (P[i + 1] * (e + d[i]) + p[i + 1]);  // eq. 13
    e += B * out.u[i] + d[i];
    if (trace) trace->e[i + 1] = e;
  }
}

// The instantiations the solvers use (fast_form_m is public: the LEQG solver builds on it).
#define UAMPC_FAST_FORM(M) template void UaDareSolver::fast_form_m<M>(const Mat6U&, FastFormT<M>&, FormChoice) const;
UAMPC_FAST_FORM(9)
UAMPC_FAST_FORM(7)
UAMPC_FAST_FORM(6)
UAMPC_FAST_FORM(10)
UAMPC_FAST_FORM(Eigen::Dynamic)
#undef UAMPC_FAST_FORM

}  // namespace uampc
