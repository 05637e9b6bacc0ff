// The 6x6 kernels of the ua-DARE's fast form, shared by every solver that works on the
// push-through identity (model.md, "A cheaper, equivalent form"): the LQ factor of
// C = B L^-T, square-root-free LDL' solves with W >= I, a Cholesky factor, a triangular
// inverse and the congruence A' S A. Fixed sizes, no allocation, written out because
// Eigen's general decompositions cost several times the arithmetic at this size.
#pragma once

#include <array>
#include <cmath>

#include "types.hpp"

namespace uampc::kernels6 {

using Mat86 = Eigen::Matrix<double, 8, 6>;  // 6 columns padded to 8 rows (whole SSE2 packets)

// Tr(Sigma D' P D): D = [I3; 0] picks the position block of P.
inline double trace_sigma(const Mat3& sigma, const Mat6& P) {
  return sigma.cwiseProduct(P.topLeftCorner<3, 3>()).sum();
}

// C = [F 0] H' with F 6x6 lower triangular and H orthogonal (Householder reflections
// applied to C from the right, an LQ factorisation), so C C' = F F' = G and C' = E F' with
// E the first six columns of H (orthonormal). Unlike a Cholesky factor of C C' this exists,
// with no tolerance, when B (and so C) is rank deficient. The columns carry two rows of
// zero padding so that every column operation is whole SSE2 packets.
// (M: m at compile time, or Dynamic; m >= 1); E is m x 6.
template <int M>
inline void gram_factor(const Mat6M<M>& C, Mat6& F, MatM6<M>& E) {
  const int m = M == Eigen::Dynamic ? static_cast<int>(C.cols()) : M;
  // At least six columns, so that F is the 6x6 block: a narrower C is padded with zeros.
  constexpr int kCols = M == Eigen::Dynamic ? Eigen::Dynamic : (M < 6 ? 6 : M);
  constexpr int kMaxCols = M == Eigen::Dynamic ? kMaxInput : kCols;
  const int n = m < 6 ? 6 : m;
  Eigen::Matrix<double, 8, kCols, 0, 8, kMaxCols> A(8, n);
  A.setZero();
  A.topLeftCorner(6, m) = C;
  std::array<Eigen::Matrix<double, kCols, 1, 0, kMaxCols, 1>, 6> v;
  std::array<double, 6> beta{};
  for (int i = 0; i < 6; ++i) {
    double sq = 0.0;
    for (int j = i; j < n; ++j) sq += A(i, j) * A(i, j);
    if (sq == 0.0) continue;  // row already zero right of the diagonal: no reflection
    const double sigma = std::sqrt(sq);
    const double x0 = A(i, i);
    const double alpha = x0 >= 0.0 ? -sigma : sigma;
    const auto I = static_cast<std::size_t>(i);
    beta[I] = 1.0 / (sigma * (sigma + std::abs(x0)));  // 2 / ||v||^2
    auto& vi = v[I];
    vi.resize(n);
    vi.head(i).setZero();
    vi.tail(n - i) = A.row(i).tail(n - i).transpose();
    vi(i) = x0 - alpha;
    // Rows above i are zero in columns i.., so reflecting every row leaves them alone.
    Vec8 s = Vec8::Zero();
    for (int j = i; j < n; ++j) s += vi(j) * A.col(j);
    s *= beta[I];
    for (int j = i; j < n; ++j) A.col(j) -= vi(j) * s;
    A(i, i) = alpha;
    for (int j = i + 1; j < n; ++j) A(i, j) = 0.0;
  }
  F = A.template topLeftCorner<6, 6>();
  // E = H_0 H_1 .. H_5 [I; 0]
  Eigen::Matrix<double, kCols, 6, 0, kMaxCols, 6> Ep(n, 6);
  Ep.setZero();
  Ep.template topRows<6>().setIdentity();
  for (int i = 5; i >= 0; --i) {
    const auto I = static_cast<std::size_t>(i);
    if (beta[I] == 0.0) continue;
    Eigen::Matrix<double, 1, 6> t;
    t.noalias() = v[I].transpose().lazyProduct(Ep);
    Ep.noalias() -= (beta[I] * v[I]).lazyProduct(t);
  }
  E = Ep.topRows(m);
}

// W = L D L' (L unit lower triangular; W: 6x6 SPD, destroyed) and X <- X L^-T; dinv gets
// D^-1. Right-looking, so that the factorisation and the solve are column operations, and
// free of square roots, so that the serial chain per pivot is one division. W >= I keeps
// every pivot >= 1. Written out because Eigen's general LLT and triangular solve cost
// several times the arithmetic at this size.
inline void ldlt_solve6(Mat6& W, Mat86& X, Vec6& dinv) {
  for (int j = 0; j < 6; ++j) {
    const double inv = 1.0 / W(j, j);
    dinv(j) = inv;
    for (int c = j + 1; c < 6; ++c) {
      const double l = W(c, j) * inv;  // L(c, j)
      W.col(c) -= l * W.col(j);        // only the lower part is read
      X.col(c) -= l * X.col(j);
    }
  }
}

// a <- W^-1 a from the factors ldlt_solve6 left in W (d_j L(c, j) below the diagonal)
// and dinv.
inline void ldlt_apply6(const Mat6& W, const Vec6& dinv, Vec6& a) {
  for (int j = 0; j < 6; ++j) {
    const double aj = a(j) * dinv(j);
    for (int c = j + 1; c < 6; ++c) a(c) -= W(c, j) * aj;
  }
  a.array() *= dinv.array();
  for (int j = 4; j >= 0; --j) {
    double t = a(j);
    for (int c = j + 1; c < 6; ++c) t -= W(c, j) * dinv(j) * a(c);
    a(j) = t;
  }
}

// G = L L' in place (lower triangle of G; the upper part is not read), right-looking
// like ldlt_solve6. False when a pivot is not positive (G singular or indefinite).
inline bool cholesky6(Mat6& G) {
  for (int j = 0; j < 6; ++j) {
    const double piv = G(j, j);
    if (!(piv > 0.0)) return false;
    const double r = std::sqrt(piv);
    const double inv = 1.0 / r;
    G.col(j) *= inv;  // rows above j are overwritten below by setting them to zero
    for (int c = j + 1; c < 6; ++c) G.col(c) -= G(c, j) * G.col(j);
  }
  G.triangularView<Eigen::StrictlyUpper>().setZero();
  return true;
}

// Finv = F^-1 for F lower triangular with a nonzero diagonal (rows, forward substitution).
inline void lower_inverse6(const Mat6& F, Mat6& Finv) {
  Finv.setZero();
  for (int i = 0; i < 6; ++i) {
    // row i of Finv: (e_i' - sum_{m<i} F(i, m) Finv.row(m)) / F(i, i)
    Eigen::Matrix<double, 1, 6> r = Eigen::Matrix<double, 1, 6>::Unit(i);
    for (int m = 0; m < i; ++m) r -= F(i, m) * Finv.row(m);
    Finv.row(i) = r / F(i, i);
  }
}

// The general form's stage on P = P(k+1) (model.md, "A cheaper, equivalent form"): with
// T = P F and W = I + F'T = L D L', X <- [T; g'F] L^-T (row 6 of X carries g'F on entry,
// row 7 is zero padding), dinv <- D^-1 and Ys <- Y D^-1 with Y the top six rows of X. Then
//   (I + P G)^-1 P = P - Ys Y',  (I + P G)^-1 g = g - Ys y,  g'G(I + P G)^-1 g = y'D^-1 y,
// with y row 6 of X, and W keeps its factors for ldlt_apply6. W >= I for any PSD P and G.
inline void general_stage(const Mat6& P, const Mat6& F, const Mat6& Ft, Mat86& X, Mat6& W, Vec6& dinv, Mat6& Ys) {
  // T = P F, F lower triangular: column j needs columns j.. of P.
  for (int j = 0; j < 6; ++j) {
    Vec6 t = F(j, j) * P.col(j);
    for (int m = j + 1; m < 6; ++m) t += F(m, j) * P.col(m);
    X.col(j).head<6>() = t;
  }
  // Lower part of W = I + F' T: column j (rows j..) needs rows j.. of T only.
  for (int j = 0; j < 6; ++j) {
    Vec6 wj = X(j, j) * Ft.col(j);
    for (int m = j + 1; m < 6; ++m) wj += X(m, j) * Ft.col(m);
    W.col(j) = wj;
    W(j, j) += 1.0;
  }
  ldlt_solve6(W, X, dinv);
  Ys.noalias() = X.topRows<6>() * dinv.asDiagonal();
}

// The transformed form's stage on S = S(k+1) = F'P(k+1)F and gt = S dt + pt: with
// W = I + S = L D L',
//   Z = S - S W^-1 S = S W^-1 (exactly symmetric),  zt = gt - S W^-1 gt = W^-1 gt,
// and the return value gt'W^-1 gt. X and Xs are scratch whose row 7 is zero.
inline double transformed_stage(const Mat6& S, const Vec6& gt, Mat86& X, Mat86& Xs, Mat6& Z, Vec6& zt) {
  X.topRows<6>() = S;
  X.row(6) = gt.transpose();
  Mat6 W = S;
  W.diagonal().array() += 1.0;
  Vec6 dinv;
  ldlt_solve6(W, X, dinv);
  for (int m = 0; m < 6; ++m) Xs.col(m) = dinv(m) * X.col(m);
  // Column j of [S; gt'] W^-1 [S; gt']' = X D^-1 X': S W^-1 S for j < 6, then
  // [S W^-1 gt; gt' W^-1 gt] for j = 6.
  for (int j = 0; j < 6; ++j) {
    Vec8 t = X(j, 0) * Xs.col(0);
    for (int m = 1; m < 6; ++m) t += X(j, m) * Xs.col(m);
    Z.col(j) = S.col(j) - t.head<6>();
  }
  Z.triangularView<Eigen::StrictlyUpper>() = Z.transpose();  // exactly symmetric
  Vec8 t = X(6, 0) * Xs.col(0);
  for (int m = 1; m < 6; ++m) t += X(6, m) * Xs.col(m);
  zt = gt - t.head<6>();
  return t(6);
}

// A' S A for A lower triangular and S symmetric, exactly symmetric. Column j of S A needs
// columns j.. of S; entry (i, j) of A'(S A), i >= j, needs rows i.. of S A.
inline void congruence_lower(const Mat6& A, const Mat6& S, Mat6& out) {
  Mat6 SA;
  for (int j = 0; j < 6; ++j) {
    Vec6 t = A(j, j) * S.col(j);
    for (int m = j + 1; m < 6; ++m) t += A(m, j) * S.col(m);
    SA.col(j) = t;
  }
  const Mat6 At = A.transpose();
  for (int j = 0; j < 6; ++j) {
    Vec6 t = SA(j, j) * At.col(j);
    for (int m = j + 1; m < 6; ++m) t += SA(m, j) * At.col(m);
    out.col(j) = t;
  }
  out.triangularView<Eigen::StrictlyUpper>() = out.transpose();
}

}  // namespace uampc::kernels6
