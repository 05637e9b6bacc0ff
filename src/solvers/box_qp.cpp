#include "solvers/box_qp.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "error.hpp"

namespace uampc {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// n_p'z below this fraction of n_p'G^-1 n_p: n_p lies in the span of the active normals
// (the Schur complement of an independent set is bounded away from zero far above it).
constexpr double kDependenceTolerance = 1e-12;

bool is_lower(QpConstraint::Kind k) {
  return k == QpConstraint::Kind::input_lower || k == QpConstraint::Kind::position_lower;
}
bool is_position(QpConstraint::Kind k) {
  return k == QpConstraint::Kind::position_lower || k == QpConstraint::Kind::position_upper;
}

// The blocks are processed in lanes of kLanes, a compile-time trip count that the compiler
// unrolls and vectorises; lanes beyond H hold S = R (lambda = 0), a valid SPD block, and
// are never read back.
constexpr int kLanes = 2;
static_assert(kMaxHorizon % kLanes == 0);
int padded(int H) { return (H + kLanes - 1) / kLanes * kLanes; }

}  // namespace

// n'U >= b with n = sign * (v (x) e_i): v = e_k for a velocity bound at step k, v = tau
// 1_{m<k} for a position bound after k steps; sign +1 for a lower bound, -1 for an upper.
struct BoxQpSolver::Normal {
  QpConstraint::Kind kind;
  int input;
  int step;
  double sign;
  double b;
  double tau;
};

BoxQpSolver::BoxQpSolver(const Weights& w)
    : dare_(w),
      m_(static_cast<int>(w.R.rows())),
      R_(w.R),
      Q_(w.Q),
      r_diagonal_(w.R.isDiagonal(0.0)),
      q_diagonal_(w.Q.isDiagonal(0.0)) {}

// Q x and R x, as diagonal scalings for the paper's weights (Q = c I, R = I).
Vec6 BoxQpSolver::q_times(const Vec6& x) const {
  if (q_diagonal_) return Q_.diagonal().cwiseProduct(x);
  Vec6 y;
  y.noalias() = Q_.lazyProduct(x);
  return y;
}
template <int M>
VecM<M> BoxQpSolver::r_times(const VecM<M>& x) const {
  const auto& R = sized<M, M>(R_);
  if (r_diagonal_) return R.diagonal().cwiseProduct(x);
  VecM<M> y(x.size());
  y.noalias() = R.lazyProduct(x);
  return y;
}

// C = Gamma'Gamma with Gamma lower triangular of ones, so C^-1 = Gamma^-1 Gamma^-T is the
// tridiagonal (1, 2, .., 2 on the diagonal, -1 beside it). Its eigenvectors are
// x_m = cos((m + 1/2) theta_j) with x_H = 0, theta_j = (2j + 1) pi / (2H + 1), eigenvalue
// 2 - 2 cos theta_j; so C has eigenvalues 1 / (4 sin^2(theta_j / 2)), in closed form.
void BoxQpSolver::set_horizon(int H) {
  if (H == cached_H_) return;
  lambda_pad_.fill(0.0);
  for (auto& row : vrow_) row.fill(0.0);
  V_.resize(H, H);
  lambda_.resize(H);
  for (int j = 0; j < H; ++j) {
    const double theta = (2.0 * j + 1.0) * std::numbers::pi / (2.0 * H + 1.0);
    for (int m = 0; m < H; ++m) V_(m, j) = std::cos((m + 0.5) * theta);
    V_.col(j).normalize();
    const double s = std::sin(0.5 * theta);
    lambda_(j) = 1.0 / (4.0 * s * s);
    lambda_pad_[static_cast<std::size_t>(j)] = lambda_(j);
  }
  for (int m = 0; m < H; ++m)
    for (int a = 0; a < H; ++a)
      vrow_[static_cast<std::size_t>(m)][static_cast<std::size_t>(a)] = V_(m, a);
  Vsum_.resize(H, H);
  Vsum_.row(0) = V_.row(0);
  for (int m = 1; m < H; ++m) Vsum_.row(m) = Vsum_.row(m - 1) + V_.row(m);
  cached_H_ = H;
}

void BoxQpSolver::ensure_capacity(int H) {
  const int n = m_ * H;
  if (n <= capacity_) return;
  capacity_ = n;
  const auto nn = static_cast<std::size_t>(n);
  W_.assign((nn + 1) * nn, 0.0);
  L_.assign((nn + 1) * (nn + 1), 0.0);
  work_.assign(6 * nn + 4 * kMaxInput * (nn / static_cast<std::size_t>(m_) + 1), 0.0);
  active_.assign(nn + 1, QpConstraint{});
  rhs_.assign(nn + 1, 0.0);
}

// S_a = L_a L_a' for every block at once, in place, right-looking. The blocks are stored
// entry by entry with the block index a innermost and contiguous, so every operation of the
// factorisation is one elementwise loop over a: the blocks' dependency chains (a square
// root and a division per pivot) run side by side and the loops vectorise. Written out
// because Eigen's general LLT and triangular solves cost several times the arithmetic at
// 9x9. Every S_a is SPD (R > 0, lambda_a > 0, B'QB >= 0), so every pivot is positive.
template <int M>
void BoxQpSolver::prepare_factors(const Horizon& h) {
  const int mi = M == Eigen::Dynamic ? m_ : M;
  const auto& B = sized<6, M>(h.B);
  const auto& R = sized<M, M>(R_);
  const int H = h.H;
  const int Hp = padded(H);
  Mat6M<M> QB;
  if (q_diagonal_) {
    QB.noalias() = Q_.diagonal().asDiagonal() * B;
  } else {
    QB.noalias() = Q_.lazyProduct(B);
  }
  // Lower triangle of S_a = R + lambda_a B'QB (cholesky reads no more): entry (m, c) of
  // B'QB is column m of B against column c of QB.
  const double* lam = lambda_pad_.data();
  for (int c = 0; c < mi; ++c) {
    for (int m = c; m < mi; ++m) {
      double* f = factor_[static_cast<std::size_t>(mi * m + c)].data();
      const double r = R(m, c), mm = B.col(m).dot(QB.col(c));
      for (int a0 = 0; a0 < Hp; a0 += kLanes)
        for (int a = a0; a < a0 + kLanes; ++a) f[a] = r + lam[a] * mm;
    }
  }
  for (int j = 0; j < mi; ++j) {
    double* fjj = factor_[static_cast<std::size_t>((mi + 1) * j)].data();
    double* inv = inv_diag_[static_cast<std::size_t>(j)].data();
    for (int a0 = 0; a0 < Hp; a0 += kLanes)
      for (int a = a0; a < a0 + kLanes; ++a) {
        fjj[a] = std::sqrt(fjj[a]);
        inv[a] = 1.0 / fjj[a];
      }
    for (int m = j + 1; m < mi; ++m) {
      double* fmj = factor_[static_cast<std::size_t>(mi * m + j)].data();
      for (int a0 = 0; a0 < Hp; a0 += kLanes)
        for (int a = a0; a < a0 + kLanes; ++a) fmj[a] *= inv[a];
    }
    for (int c = j + 1; c < mi; ++c) {
      const double* fcj = factor_[static_cast<std::size_t>(mi * c + j)].data();
      for (int m = c; m < mi; ++m) {
        double* fmc = factor_[static_cast<std::size_t>(mi * m + c)].data();
        const double* fmj = factor_[static_cast<std::size_t>(mi * m + j)].data();
        for (int a0 = 0; a0 < Hp; a0 += kLanes)
          for (int a = a0; a < a0 + kLanes; ++a) fmc[a] -= fcj[a] * fmj[a];
      }
    }
  }
  col_ready_.fill(false);
}

// Column i of every block inverse, S_a^-1 e_i = L_a^-T L_a^-1 e_i, on first use in a
// solve; the forward solve starts at row i. Same layout as the factors.
template <int M>
void BoxQpSolver::ensure_column(int i) {
  const int mi = M == Eigen::Dynamic ? m_ : M;
  const auto I = static_cast<std::size_t>(i);
  if (col_ready_[I]) return;
  const int Hp = padded(cached_H_);
  auto& x = column_[I];  // x[m][a]
  for (int m = 0; m < mi; ++m) std::fill_n(x[static_cast<std::size_t>(m)].data(), Hp, 0.0);
  std::copy_n(inv_diag_[I].data(), Hp, x[I].data());
  for (int j = i; j < mi; ++j) {
    double* xj = x[static_cast<std::size_t>(j)].data();
    if (j > i) {
      const double* inv = inv_diag_[static_cast<std::size_t>(j)].data();
      for (int a0 = 0; a0 < Hp; a0 += kLanes)
        for (int a = a0; a < a0 + kLanes; ++a) xj[a] *= inv[a];
    }
    for (int m = j + 1; m < mi; ++m) {
      double* xm = x[static_cast<std::size_t>(m)].data();
      const double* fmj = factor_[static_cast<std::size_t>(mi * m + j)].data();
      for (int a0 = 0; a0 < Hp; a0 += kLanes)
        for (int a = a0; a < a0 + kLanes; ++a) xm[a] -= fmj[a] * xj[a];
    }
  }
  for (int j = mi - 1; j >= 0; --j) {
    double* xj = x[static_cast<std::size_t>(j)].data();
    for (int m = j + 1; m < mi; ++m) {
      const double* xm = x[static_cast<std::size_t>(m)].data();
      const double* fmj = factor_[static_cast<std::size_t>(mi * m + j)].data();
      for (int a0 = 0; a0 < Hp; a0 += kLanes)
        for (int a = a0; a < a0 + kLanes; ++a) xj[a] -= fmj[a] * xm[a];
    }
    const double* inv = inv_diag_[static_cast<std::size_t>(j)].data();
    for (int a0 = 0; a0 < Hp; a0 += kLanes)
      for (int a = a0; a < a0 + kLanes; ++a) xj[a] *= inv[a];
  }
  col_ready_[I] = true;
}

// w = G^-1 n = (V (x) I) blockdiag(S_a^-1) (V'v (x) e_i): entry m of block k of w is
// sum_a V(k, a) (V'v)_a (S_a^-1 e_i)_m.
template <int M>
void BoxQpSolver::apply_inverse(const Normal& n, double* w) {
  const int mi = M == Eigen::Dynamic ? m_ : M;
  const int H = cached_H_;
  ensure_column<M>(n.input);
  const bool position = is_position(n.kind);
  const double s = position ? n.sign * n.tau : n.sign;
  std::array<double, kMaxHorizon> c{};  // zero in the padding lanes
  for (int a = 0; a < H; ++a)
    c[static_cast<std::size_t>(a)] = s * (position ? Vsum_(n.step - 1, a) : V_(n.step, a));
  const auto& x = column_[static_cast<std::size_t>(n.input)];
  std::array<VecM<M>, kMaxHorizon> t;  // t_a = (V'v)_a S_a^-1 e_i
  for (int a = 0; a < H; ++a) {
    const auto A = static_cast<std::size_t>(a);
    t[A].resize(mi);
    for (int m = 0; m < mi; ++m) t[A](m) = c[A] * x[static_cast<std::size_t>(m)][A];
  }
  for (int k = 0; k < H; ++k) {
    const double* v = vrow_[static_cast<std::size_t>(k)].data();
    VecM<M> acc = v[0] * t[0];
    for (int a = 1; a < H; ++a) acc += v[a] * t[static_cast<std::size_t>(a)];
    Eigen::Map<VecM<M>>(w + mi * k, mi) = acc;
  }
}

double BoxQpSolver::dot_normal(const Normal& n, const double* x) const {
  if (!is_position(n.kind)) return n.sign * x[m_ * n.step + n.input];
  double sum = 0.0;
  for (int m = 0; m < n.step; ++m) sum += x[m_ * m + n.input];
  return n.sign * n.tau * sum;
}

double BoxQpSolver::slack(const Normal& n, const double* U) const { return dot_normal(n, U) - n.b; }

QpStats BoxQpSolver::solve(const Horizon& h, const InputLimits& in, const PositionLimits& pos, Plan& out) {
  if (in.lower.size() != m_ || in.upper.size() != m_ || pos.position.size() != m_ || pos.lower.size() != m_ ||
      pos.upper.size() != m_ || h.B.cols() != m_) {
    throw run_error("box_qp: the limits and B must have {} inputs (R's size)", m_);
  }
  return input_shape(m_, dare_.fallback(), [&](auto shape) { return solve_m<decltype(shape)::value>(h, in, pos, out); });
}

template <int M>
QpStats BoxQpSolver::solve_m(const Horizon& h, const InputLimits& in_limits, const PositionLimits& pos, Plan& out) {
  const int mi = M == Eigen::Dynamic ? m_ : M;
  const auto& in_lower = sized<M, 1>(in_limits.lower);
  const auto& in_upper = sized<M, 1>(in_limits.upper);
  const auto& pos_position = sized<M, 1>(pos.position);
  const auto& pos_lower = sized<M, 1>(pos.lower);
  const auto& pos_upper = sized<M, 1>(pos.upper);
  const auto& B = sized<6, M>(h.B);
  const int H = h.H;
  const int n = mi * H;
  QpStats stats;
  dare_.solve(h, out);
  ensure_capacity(H);
  n_active_ = 0;

  double* x = work_.data();  // U, stacked time-major like Plan::u
  double* z = x + n;         // primal step
  double* wp = nullptr;      // G^-1 n_p, the slot after the active ones
  double* r = z + n;         // dual step of the active multipliers
  double* q = r + n;         // N_A' G^-1 n_p
  for (int k = 0; k < H; ++k) std::copy_n(out.u[static_cast<std::size_t>(k)].data(), mi, x + mi * k);

  // Every constraint with a finite right-hand side, as a normal.
  auto make = [&](QpConstraint::Kind kind, int i, int k) {
    Normal nm{kind, i, k, is_lower(kind) ? 1.0 : -1.0, 0.0, pos.tau};
    switch (kind) {
      case QpConstraint::Kind::input_lower:
        nm.b = in_lower(i);
        break;
      case QpConstraint::Kind::input_upper:
        nm.b = -in_upper(i);
        break;
      case QpConstraint::Kind::position_lower:
        nm.b = pos_lower(i) - pos_position(i);
        break;
      case QpConstraint::Kind::position_upper:
        nm.b = pos_position(i) - pos_upper(i);
        break;
    }
    return nm;
  };
  auto is_active = [&](const Normal& nm) {
    for (int j = 0; j < n_active_; ++j) {
      const auto& a = active_[static_cast<std::size_t>(j)];
      if (a.kind == nm.kind && a.input == nm.input && a.step == nm.step) return true;
    }
    return false;
  };
  auto normal_of = [&](const QpConstraint& c) { return make(c.kind, c.input, c.step); };

  // The most violated constraint (slack scaled by |n|_2) not in the active set. Slacks are
  // formed inline; a Normal is built only for a violated constraint. Position bounds as
  // moved >= blo and -moved >= bhi, moved = tau sum_{m<k} u(m); -inf where not limited.
  const VecM<M> lo_abs = in_lower.cwiseAbs(), hi_abs = in_upper.cwiseAbs();
  VecM<M> blo = VecM<M>::Constant(mi, -kInf), bhi = VecM<M>::Constant(mi, -kInf);
  bool any_position = false;
  for (int i = 0; i < mi; ++i) {
    if (!pos.limited[static_cast<std::size_t>(i)]) continue;
    blo(i) = pos_lower(i) - pos_position(i);
    bhi(i) = pos_position(i) - pos_upper(i);
    any_position = true;
  }
  const VecM<M> blo_abs = blo.cwiseAbs(), bhi_abs = bhi.cwiseAbs();
  auto most_violated = [&](Normal& best) {
    double umax = 0.0;
    for (int j = 0; j < n; ++j) umax = std::max(umax, std::abs(x[j]));
    const double tol = kFeasibilityTolerance;
    double worst = 0.0;
    bool found = false;
    auto consider = [&](QpConstraint::Kind kind, int i, int k, double s, double inv_norm) {
      const double scaled = s * inv_norm;
      if (!(scaled < worst)) return;
      const Normal nm = make(kind, i, k);
      if (is_active(nm)) return;
      worst = scaled;
      best = nm;
      found = true;
    };
    // Whole 9-vectors per step: an absent bound is +-inf, whose slack is +inf and whose
    // threshold is -inf, so it never counts, with no branch.
    using K = QpConstraint::Kind;
    const VecM<M> thr_lo = -tol * (lo_abs + VecM<M>::Constant(mi, umax));
    const VecM<M> thr_hi = -tol * (hi_abs + VecM<M>::Constant(mi, umax));
    VecM<M> sum = VecM<M>::Zero(mi);
    for (int k = 0; k < H; ++k) {
      const Eigen::Map<const VecM<M>> u(x + mi * k, mi);
      const VecM<M> s_lo = u - in_lower, s_hi = in_upper - u;
      if ((s_lo.array() < thr_lo.array()).any() || (s_hi.array() < thr_hi.array()).any()) {
        for (int i = 0; i < mi; ++i) {
          if (s_lo(i) < thr_lo(i)) consider(K::input_lower, i, k, s_lo(i), 1.0);
          if (s_hi(i) < thr_hi(i)) consider(K::input_upper, i, k, s_hi(i), 1.0);
        }
      }
      if (!any_position) continue;
      sum += u;
      const VecM<M> moved = pos.tau * sum;
      const double n1 = pos.tau * (k + 1) * umax;
      const VecM<M> p_lo = moved - blo, p_hi = -moved - bhi;
      const VecM<M> tp_lo = -tol * (blo_abs + VecM<M>::Constant(mi, n1));
      const VecM<M> tp_hi = -tol * (bhi_abs + VecM<M>::Constant(mi, n1));
      if ((p_lo.array() < tp_lo.array()).any() || (p_hi.array() < tp_hi.array()).any()) {
        const double inv = 1.0 / (pos.tau * std::sqrt(static_cast<double>(k + 1)));
        for (int i = 0; i < mi; ++i) {
          if (p_lo(i) < tp_lo(i)) consider(K::position_lower, i, k + 1, p_lo(i), inv);
          if (p_hi(i) < tp_hi(i)) consider(K::position_upper, i, k + 1, p_hi(i), inv);
        }
      }
    }
    return found;
  };

  // Cholesky factor L (lower, row stride ld) of N_A' G^-1 N_A, rebuilt after a drop.
  const int ld = n + 1;
  double* L = L_.data();
  auto w_slot = [&](int j) {
    return W_.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(n);
  };
  auto solve_lower = [&](double* v) {  // v <- L^-1 v
    for (int a = 0; a < n_active_; ++a) {
      double t = v[a];
      for (int b = 0; b < a; ++b) t -= L[a * ld + b] * v[b];
      v[a] = t / L[a * ld + a];
    }
  };
  auto solve_upper = [&](double* v) {  // v <- L^-T v
    for (int a = n_active_ - 1; a >= 0; --a) {
      double t = v[a];
      for (int b = a + 1; b < n_active_; ++b) t -= L[b * ld + a] * v[b];
      v[a] = t / L[a * ld + a];
    }
  };
  auto append_row = [&](const double* col, double diag) {  // col = N_A' G^-1 n_new
    const int m = n_active_;
    double sq = diag;
    for (int a = 0; a < m; ++a) {
      double t = col[a];
      for (int b = 0; b < a; ++b) t -= L[m * ld + b] * L[a * ld + b];
      L[m * ld + a] = t / L[a * ld + a];
      sq -= L[m * ld + a] * L[m * ld + a];
    }
    L[m * ld + m] = std::sqrt(std::max(sq, 0.0));
  };
  auto drop = [&](int k) {
    for (int j = k; j + 1 < n_active_; ++j) {
      active_[static_cast<std::size_t>(j)] = active_[static_cast<std::size_t>(j + 1)];
      std::copy_n(w_slot(j + 1), n, w_slot(j));
    }
    --n_active_;
    const int m = n_active_;
    n_active_ = 0;
    for (int j = 0; j < m; ++j) {
      const Normal nj = normal_of(active_[static_cast<std::size_t>(j)]);
      for (int a = 0; a < j; ++a)
        q[a] = dot_normal(normal_of(active_[static_cast<std::size_t>(a)]), w_slot(j));
      append_row(q, dot_normal(nj, w_slot(j)));
      ++n_active_;
    }
  };

  const int max_iterations = 10 * (4 * n + 8);
  Normal p{};
  bool factors_ready = false;
  while (most_violated(p)) {
    stats.constrained = true;
    if (!factors_ready) {
      set_horizon(H);
      prepare_factors<M>(h);
      factors_ready = true;
    }
    double mu_p = 0.0;  // multiplier of p (in the 1/2 U'GU + g'U convention)
    wp = w_slot(n_active_);
    apply_inverse<M>(p, wp);
    const double npwp = dot_normal(p, wp);
    for (;;) {
      if (++stats.iterations > max_iterations) {
        throw run_error("box_qp: no convergence after {} active-set steps (H = {})", max_iterations,
                        H);
      }
      wp = w_slot(n_active_);
      // r = (N_A' G^-1 N_A)^-1 N_A' G^-1 n_p, z = G^-1 (n_p - N_A r)
      for (int a = 0; a < n_active_; ++a)
        q[a] = dot_normal(normal_of(active_[static_cast<std::size_t>(a)]), wp);
      std::copy_n(q, n_active_, r);
      solve_lower(r);
      solve_upper(r);
      std::copy_n(wp, n, z);
      for (int a = 0; a < n_active_; ++a) {
        const double* wa = w_slot(a);
        for (int j = 0; j < n; ++j) z[j] -= r[a] * wa[j];
      }
      const double nz = dot_normal(p, z);
      const bool dependent = !(nz > kDependenceTolerance * npwp);
      double t1 = kInf;
      int k_drop = -1;
      for (int a = 0; a < n_active_; ++a) {
        if (r[a] > 0.0) {
          const double t = active_[static_cast<std::size_t>(a)].multiplier / r[a];
          if (t < t1) {
            t1 = t;
            k_drop = a;
          }
        }
      }
      const double sp = slack(p, x);
      const double t2 = dependent ? kInf : std::max(-sp, 0.0) / nz;
      const double t = std::min(t1, t2);
      if (t == kInf) {
        throw run_error(
            "box_qp: the constraints are infeasible (input {}, step {}); validate_limits with the "
            "horizon names the conflict",
            p.input, p.step);
      }
      if (!dependent) {
        for (int j = 0; j < n; ++j) x[j] += t * z[j];
      }
      for (int a = 0; a < n_active_; ++a)
        active_[static_cast<std::size_t>(a)].multiplier -= t * r[a];
      mu_p += t;
      if (t2 <= t1) {
        // Full step: p joins the active set.
        append_row(q, npwp);
        auto& c = active_[static_cast<std::size_t>(n_active_)];
        c.kind = p.kind;
        c.input = p.input;
        c.step = p.step;
        c.multiplier = mu_p;
        ++n_active_;
        break;
      }
      // Partial step: the blocking constraint leaves; p stays pending. Its G^-1 column
      // moves with the slots, so keep a copy past the end.
      active_[static_cast<std::size_t>(k_drop)].multiplier = 0.0;
      std::copy_n(wp, n, z);
      drop(k_drop);
      ++stats.dropped;
      if (dependent) ++stats.dependent;
      std::copy_n(z, n, w_slot(n_active_));
    }
  }

  // Results: the plan, its multipliers for J (twice those of 1/2 U'GU + g'U) and cost.
  if (stats.constrained) {
    for (int k = 0; k < H; ++k)
      std::copy_n(x + mi * k, mi, out.u[static_cast<std::size_t>(k)].data());
  }
  for (int a = 0; a < n_active_; ++a) active_[static_cast<std::size_t>(a)].multiplier *= 2.0;
  stats.active = n_active_;

  // Mean trajectory, cost, and the half gradient G U + g = R u(m) + B' sum_{k>m} Q e(k),
  // with the same sums in absolute values (|e| bounded by |e0| + sum |B||u| + |d|) as the
  // scale of what cancels in it.
  std::array<Vec6, kMaxHorizon + 1> Qe, Qe_abs;
  Vec6 e = h.e0;
  Vec6 e_abs = h.e0.cwiseAbs();
  const Mat6M<M> B_abs = B.cwiseAbs();
  const Mat6 Q_abs = Q_.cwiseAbs();
  std::array<VecM<M>, kMaxHorizon> Ru;
  double J = e.dot(q_times(e));
  for (int k = 0; k < H; ++k) {
    const auto K = static_cast<std::size_t>(k);
    Vec6 d = reference_step(h, k);
    d.head<3>() -= h.human.mu;
    const auto& uK = sized<M, 1>(out.u[K]);
    e += B.lazyProduct(uK) + d;
    Qe[K + 1] = q_times(e);
    if (stats.constrained) {
      e_abs += B_abs.lazyProduct(uK.cwiseAbs()) + d.cwiseAbs();
      Qe_abs[K + 1].noalias() = Q_abs.lazyProduct(e_abs);
    }
    Ru[K] = r_times<M>(uK);
    J += e.dot(Qe[K + 1]) + uK.dot(Ru[K]);
  }
  stats.sigma_constant =
      0.5 * H * (H + 1) * h.human.sigma.cwiseProduct(Q_.topLeftCorner<3, 3>()).sum();
  out.cost = J + stats.sigma_constant;

  if (stats.constrained) {
    Vec6 tail = Vec6::Zero(), tail_abs = Vec6::Zero();
    const MatMM<M> R_abs = sized<M, M>(R_).cwiseAbs();
    double res = 0.0, scale = 0.0;
    for (int m = H - 1; m >= 0; --m) {
      const auto Mi = static_cast<std::size_t>(m);
      tail += Qe[Mi + 1];
      tail_abs += Qe_abs[Mi + 1];
      VecM<M> g = Ru[Mi] + B.transpose().lazyProduct(tail);
      VecM<M> g_abs;
      if (r_diagonal_) {
        g_abs = R_abs.diagonal().cwiseProduct(sized<M, 1>(out.u[Mi]).cwiseAbs());
      } else {
        g_abs.noalias() = R_abs.lazyProduct(sized<M, 1>(out.u[Mi]).cwiseAbs());
      }
      g_abs.noalias() += B_abs.transpose().lazyProduct(tail_abs);
      scale = std::max(scale, g_abs.maxCoeff());
      for (int j = 0; j < n_active_; ++j) {
        const auto& c = active_[static_cast<std::size_t>(j)];
        const bool touches = is_position(c.kind) ? m < c.step : m == c.step;
        if (touches) {
          g(c.input) -= 0.5 * c.multiplier * (is_lower(c.kind) ? 1.0 : -1.0) *
                        (is_position(c.kind) ? pos.tau : 1.0);
        }
      }
      res = std::max(res, g.cwiseAbs().maxCoeff());
    }
    stats.kkt_residual = scale > 0.0 ? res / scale : res;
  }
  return stats;
}

void validate_limits(const InputLimits& in, const PositionLimits& pos, int H) {
  if (!(std::isfinite(pos.tau) && pos.tau > 0.0)) {
    throw usage_error("limits: tau must be a finite number > 0, got {}", pos.tau);
  }
  for (int i = 0; i < in.lower.size(); ++i) {
    const double lo = in.lower(i), hi = in.upper(i);
    if (std::isnan(lo) || std::isnan(hi)) {
      throw usage_error("input {}: velocity bounds must be numbers or +-infinity, got [{}, {}]", i,
                        lo, hi);
    }
    if (lo == kInf || hi == -kInf) {
      throw usage_error(
          "input {}: velocity range [{}, {}] is empty; the lower bound must be < +inf "
          "and the upper > -inf",
          i, lo, hi);
    }
    if (lo > hi) {
      throw usage_error("input {}: velocity lower bound {} exceeds the upper bound {}", i, lo, hi);
    }
    if (lo == hi) {
      throw usage_error("input {}: velocity range [{}, {}] has zero width; lower must be < upper",
                        i, lo, hi);
    }
  }
  for (int i = 0; i < in.lower.size(); ++i) {
    if (!pos.limited[static_cast<std::size_t>(i)]) continue;
    const double p = pos.position(i), lo = pos.lower(i), hi = pos.upper(i);
    if (!std::isfinite(p) || !std::isfinite(lo) || !std::isfinite(hi)) {
      throw usage_error(
          "input {}: position {} and its range [{}, {}] must be finite for a limited joint", i, p,
          lo, hi);
    }
    if (lo > hi) {
      throw usage_error("input {}: position lower limit {} exceeds the upper limit {}", i, lo, hi);
    }
    if (lo == hi) {
      throw usage_error("input {}: position range [{}, {}] has zero width; lower must be < upper",
                        i, lo, hi);
    }
    const double vlo = pos.tau * in.lower(i), vhi = pos.tau * in.upper(i);
    if (p + vhi < lo) {
      throw usage_error(
          "input {}: position {} is below its range [{}, {}] and cannot be brought back in one "
          "step "
          "(position + tau * upper = {})",
          i, p, lo, hi, p + vhi);
    }
    if (p + vlo > hi) {
      throw usage_error(
          "input {}: position {} is above its range [{}, {}] and cannot be brought back in one "
          "step "
          "(position + tau * lower = {})",
          i, p, lo, hi, p + vlo);
    }
    // Reachable positions after k steps: an interval, intersected with the range each step.
    double a = p, b = p;
    for (int k = 1; k <= H; ++k) {
      a = std::max(a + vlo, lo);
      b = std::min(b + vhi, hi);
      if (a > b) {
        throw usage_error(
            "input {}: velocity bounds [{}, {}] force the position out of its range [{}, {}] by "
            "step {} "
            "of {}",
            i, in.lower(i), in.upper(i), lo, hi, k, H);
      }
    }
  }
}

}  // namespace uampc
