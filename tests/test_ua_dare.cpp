// The ua-DARE solver against independent truths: the dense stacked least-squares solve
// of the same horizon (in long double), Monte Carlo of the feedback policy on the linear
// model, the textbook 9x9 recursion, plain LQ tracking written in pose coordinates, and
// the H = 1 closed form. Every property runs over seeded random instances, including
// badly scaled R, Q with zero rows and rank-deficient B; a failure prints the seed.
//
// UAMPC_TEST_SEED and UAMPC_TEST_INSTANCES override the base seed and the count.
#include <catch2/catch.hpp>

#include "randomizer.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include "error.hpp"
#include "fetch_sizes.hpp"
#include "world/random.hpp"
#include "solvers/leqg.hpp"
#include "solvers/ua_dare.hpp"
#include "controllers/online_belief.hpp"
#include "controllers/registry.hpp"
#include "controllers/pose.hpp"
#include "controllers/preview.hpp"
#include "experiment/experiment.hpp"
#include <Eigen/SVD>

#include "alloc_counter.hpp"  // heap allocations counted (this executable's one copy)

namespace {

using namespace uampc;
using LD = long double;
using MatL = Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic>;
using VecL = Eigen::Matrix<LD, Eigen::Dynamic, 1>;
constexpr double kPi = std::numbers::pi;

using uampc::testing::env_or;
using uampc::testing::instance_count;
using uampc::testing::Random;
std::uint64_t base_seed() { return env_or("UAMPC_TEST_SEED", 20240611); }


// The test's own wrap to (-pi, pi], by another route than the solver's.
double wrap(double a) { return uampc::testing::independent_wrap(a); }

struct Instance {
  std::uint64_t seed = 0;
  Weights w;
  Horizon h;
  Eigen::MatrixXd null_Q;  // orthonormal basis of the null space of Q (may have 0 columns)
  std::string kind;
};

std::string describe(const Instance& in) {
  std::ostringstream s;
  s << "seed " << in.seed << " (" << in.kind << ", H = " << in.h.H << ")";
  return s.str();
}

struct InstanceOptions {
  int max_H = 12;
  bool orientation_crossing = true;  // orientation samples wrapped, so steps may jump 2 pi
  double mu_scale = 0.01;
  int q_kind = -1;  // -1: drawn; else 0 pd, 1 zero rows, 2 rotated psd, 3 c I
  int r_kind = -1;  // -1: drawn; else 0 identity, 1 badly scaled diagonal, 2 rotated
  int b_kind = -1;  // -1: drawn; else 0 full, 1 rank deficient, 2 dead joints
};

int pick(Random& r, int forced, int hi) {
  const int drawn = r.integer(0, hi);
  return forced >= 0 ? forced : drawn;
}

Instance random_instance(std::uint64_t seed, const InstanceOptions& opt = {}) {
  Random r(seed);
  Instance in;
  in.seed = seed;
  std::string q_kind, r_kind, b_kind;

  // Q: positive definite, zero rows, rotated semidefinite, or the paper's c I.
  const Mat6 V = r.orthogonal<6>();
  Vec6 lam;
  for (int i = 0; i < 6; ++i) lam(i) = r.log_uniform(-1, 4);
  switch (pick(r, opt.q_kind, 3)) {
    case 0:
      in.w.Q = V * lam.asDiagonal() * V.transpose();
      in.w.Q = 0.5 * (in.w.Q + in.w.Q.transpose()).eval();
      in.null_Q.resize(6, 0);
      q_kind = "Q pd";
      break;
    case 1: {
      Vec6 mask = Vec6::Ones();
      const int zeros = r.integer(1, 5);
      for (int z = 0; z < zeros;) {
        const int i = r.integer(0, 5);
        if (mask(i) == 1.0) {
          mask(i) = 0.0;
          ++z;
        }
      }
      const Mat6 full = V * lam.asDiagonal() * V.transpose();
      in.w.Q = mask.asDiagonal() * (0.5 * (full + full.transpose())) * mask.asDiagonal();
      in.null_Q.resize(6, zeros);
      int col = 0;
      for (int i = 0; i < 6; ++i) {
        if (mask(i) == 0.0) in.null_Q.col(col++) = Vec6::Unit(i);
      }
      q_kind = "Q zero rows";
      break;
    }
    case 2: {
      const int zeros = r.integer(1, 4);
      lam.head(zeros).setZero();
      in.w.Q = V * lam.asDiagonal() * V.transpose();
      in.w.Q = 0.5 * (in.w.Q + in.w.Q.transpose()).eval();
      in.null_Q = V.leftCols(zeros);
      q_kind = "Q rotated psd";
      break;
    }
    default:
      in.w.Q = (r.uniform() < 0.5 ? 5000.0 : 10000.0) * Mat6::Identity();
      in.null_Q.resize(6, 0);
      q_kind = "Q paper";
  }

  // R: identity, badly scaled diagonal, badly scaled rotated.
  Vec9 rho;
  for (int i = 0; i < 9; ++i) rho(i) = r.log_uniform(-2.5, 2.5);
  switch (pick(r, opt.r_kind, 2)) {
    case 0:
      in.w.R = Mat9::Identity();
      r_kind = "R identity";
      break;
    case 1:
      in.w.R = rho.asDiagonal();
      r_kind = "R diag, cond <= 1e5";
      break;
    default: {
      const Mat9 U = r.orthogonal<9>();
      in.w.R = U * rho.asDiagonal() * U.transpose();
      in.w.R = 0.5 * (in.w.R + in.w.R.transpose()).eval();
      r_kind = "R rotated, cond <= 1e5";
    }
  }

  // B = tau J: full rank, rank deficient (a singular Jacobian), or with dead joints.
  switch (pick(r, opt.b_kind, 2)) {
    case 0:
      in.h.B = 0.1 * r.gaussian<6, 9>();
      b_kind = "B full";
      break;
    case 1: {
      const int rank = r.integer(1, 5);
      in.h.B = 0.1 / std::sqrt(rank) * r.gaussian(6, rank) * r.gaussian(rank, 9);
      b_kind = "B rank " + std::to_string(rank);
      break;
    }
    default: {
      in.h.B = 0.1 * r.gaussian<6, 9>();
      const int dead = r.integer(1, 3);
      for (int z = 0; z < dead; ++z) in.h.B.col(r.integer(0, 8)).setZero();
      b_kind = "B dead joints";
    }
  }

  Horizon& h = in.h;
  h.H = r.integer(1, opt.max_H);
  for (int i = 0; i < 3; ++i) h.ref[0](i) = 0.5 * r.normal();
  for (int i = 3; i < 6; ++i) {
    h.ref[0](i) = opt.orientation_crossing ? kPi * (2.0 * r.uniform() - 1.0) : 0.3 * r.normal();
  }
  for (int k = 1; k <= h.H; ++k) {
    const auto K = static_cast<std::size_t>(k);
    for (int i = 0; i < 3; ++i) h.ref[K](i) = h.ref[K - 1](i) + 0.02 * r.normal();
    for (int i = 3; i < 6; ++i) {
      const double next = h.ref[K - 1](i) + 0.05 * r.normal();
      h.ref[K](i) = opt.orientation_crossing ? wrap(next) : next;
    }
  }
  for (int i = 0; i < 3; ++i) h.human.mu(i) = opt.mu_scale * r.normal();
  const int sigma_rank = r.integer(0, 3);
  Eigen::MatrixXd A = r.gaussian(3, sigma_rank);
  h.human.sigma = 1e-4 * A * A.transpose();
  for (int i = 0; i < 6; ++i) h.e0(i) = 0.05 * r.normal();
  in.kind = q_kind + ", " + r_kind + ", " + b_kind + ", Sigma rank " + std::to_string(sigma_rank);
  return in;
}

std::uint64_t instance_seed(std::uint64_t test, int i) {
  return derive_seed(base_seed(), test, static_cast<std::uint64_t>(i));
}

// d_k = r(k) - r(k+1) - D mu, computed here with the test's own wrap.
Vec6 independent_mean_step(const Horizon& h, int k) {
  const auto i = static_cast<std::size_t>(k);
  Vec6 d = h.ref[i] - h.ref[i + 1];
  for (int j = 3; j < 6; ++j) d(j) = wrap(d(j));
  d.head<3>() -= h.human.mu;
  return d;
}

// The dense problem: the quadratic in the stacked U = [u(0); ..; u(H-1)] of
//   sum_{k=0..H} ||e(k)||_Q^2 + sum_{k<H} ||u(k)||_R^2,  e(k+1) = e(k) + B u(k) + d_k,
// built term by term (e(k) = a(k) + Gamma_k U) in long double: hess U = -grad. grad_abs
// is grad with every term taken in absolute value, the size of what cancels in it.
struct DenseProblem {
  MatL hess;
  VecL grad, grad_abs;
};
DenseProblem dense_problem(const Weights& w, const Horizon& h) {
  const int H = h.H;
  const int n = 9 * H;
  const Eigen::Matrix<LD, 6, 9> B = h.B.cast<LD>();
  const Eigen::Matrix<LD, 6, 6> Q = w.Q.cast<LD>();
  const Eigen::Matrix<LD, 9, 9> BQB = B.transpose() * Q * B;
  DenseProblem d{MatL::Zero(n, n), VecL::Zero(n), VecL::Zero(n)};
  Eigen::Matrix<LD, 6, 1> a = h.e0.cast<LD>(), a_abs = a.cwiseAbs();
  for (int k = 1; k <= H; ++k) {
    const Eigen::Matrix<LD, 6, 1> step = independent_mean_step(h, k - 1).cast<LD>();
    a += step;  // a(k) = e0 + sum_{j<k} d_j
    a_abs += step.cwiseAbs();
    // Gamma_k = [B, .., B (k blocks), 0, ..]
    for (int i = 0; i < k; ++i) {
      d.grad.segment<9>(9 * i) += B.transpose() * (Q * a);
      d.grad_abs.segment<9>(9 * i) += B.cwiseAbs().transpose() * (Q.cwiseAbs() * a_abs);
      for (int j = 0; j < k; ++j) d.hess.block<9, 9>(9 * i, 9 * j) += BQB;
    }
  }
  for (int i = 0; i < H; ++i) d.hess.block<9, 9>(9 * i, 9 * i) += w.R.cast<LD>();
  return d;
}
std::vector<Vec9> dense_controls(const Weights& w, const Horizon& h) {
  const DenseProblem d = dense_problem(w, h);
  const VecL U = -d.hess.ldlt().solve(d.grad);
  std::vector<Vec9> u(static_cast<std::size_t>(h.H));
  for (int i = 0; i < h.H; ++i) u[static_cast<std::size_t>(i)] = U.segment<9>(9 * i).cast<double>();
  return u;
}


// ||u - v|| / ||v|| over the stacked sequence.
double relative_error(const std::vector<Vec9>& u, const std::vector<Vec9>& truth) {
  double num = 0.0, den = 0.0;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    num += (u[k] - truth[k]).squaredNorm();
    den += truth[k].squaredNorm();
  }
  return std::sqrt(num / den);
}
double relative_error(const Plan& plan, const std::vector<Vec9>& truth) {
  return relative_error(std::vector<Vec9>(plan.u.begin(), plan.u.begin() + plan.H), truth);
}

// What "agrees with the dense truth" means: within 1e-9 relative, or, where the instance
// amplifies rounding beyond that, within the first-order perturbation bound for relative
// errors of eps in the data, eps kappa(hess) (1 + |grad_abs| / |grad|): kappa for an
// ill-conditioned stacked Hessian, the ratio for controls that are a small difference of
// large terms. Over 60 seeds the worst error reached 4% of that bound.
double dense_bound(const Weights& w, const Horizon& h, double err) {
  constexpr double kRelative = 1e-9;
  if (err <= kRelative) return kRelative;
  const DenseProblem d = dense_problem(w, h);
  const Eigen::VectorXd ev =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(d.hess.cast<double>(), Eigen::EigenvaluesOnly).eigenvalues();
  const double kappa = ev(ev.size() - 1) / ev(0);
  const double cancel = static_cast<double>(d.grad_abs.norm() / d.grad.norm());
  const double eps = std::numeric_limits<double>::epsilon();
  return std::max(kRelative, eps * kappa * (1.0 + cancel));
}

// J* = e0'P0 e0 + 2 e0'p0 + c0, and c0 sums terms of both signs: a cost is judged against
// the size of those terms, as p and c are in the textbook comparison.
double cost_scale(const Plan& plan, const Horizon& h) {
  const double e = 1.0 + h.e0.norm();
  return std::abs(plan.cost) + plan.P0.norm() * e * e + plan.p0.norm() * e;
}

void check_dense(const Plan& plan, const Weights& w, const Horizon& h, const std::vector<Vec9>& truth) {
  const double err = relative_error(plan, truth);
  const double bound = dense_bound(w, h, err);
  INFO("relative error against the dense truth " << err << ", bound " << bound);
  CHECK(err <= bound);
}

double min_eigenvalue(const Eigen::MatrixXd& m) {
  if (m.rows() == 0) return 0.0;
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m, Eigen::EigenvaluesOnly).eigenvalues()(0);
}

// The feedback gain of eq. 13 at stage k from the recursion's P(k+1), p(k+1):
// u = -M (P(k+1)(e + d_k) + p(k+1)), M = (R + B' P(k+1) B)^-1 B'.
struct StagePolicy {
  Mat96 gain;   // M P(k+1)
  Vec9 offset;  // M (P(k+1) d_k + p(k+1))
};

StagePolicy stage_policy(const Weights& w, const Horizon& h, const Mat6& Pn, const Vec6& pn,
                         const Vec6& d) {
  const Mat9 S = w.R + h.B.transpose() * Pn * h.B;
  const Mat96 M = S.ldlt().solve(h.B.transpose());
  return {M * Pn, M * (Pn * d + pn)};
}

}  // namespace

TEST_CASE("u* equals the dense stacked least-squares minimiser", "[ua_dare][dense]") {
  double worst = 0.0;
  for (int i = 0; i < instance_count(); ++i) {
    const Instance in = random_instance(instance_seed(1, i));
    INFO(describe(in));
    const UaDareSolver solver(in.w);
    Plan plan;
    solver.solve(in.h, plan);
    REQUIRE(plan.H == in.h.H);
    const auto truth = dense_controls(in.w, in.h);
    const double err = relative_error(plan, truth);
    worst = std::max(worst, err);
    check_dense(plan, in.w, in.h, truth);
  }
  WARN("largest relative error against the dense solve: " << worst);
}

TEST_CASE("J*(e0) equals the Monte Carlo mean cost of the feedback policy", "[ua_dare][monte_carlo]") {
  constexpr int kSamples = 200000;
  const Mat63 D = human_map();
  // (Q, R, B) kinds: zero rows with a rotated badly scaled R; c I with a rank-deficient B;
  // positive definite with a badly scaled diagonal R; c I with dead joints.
  const int kinds[4][3] = {{1, 2, 0}, {3, 0, 1}, {0, 1, 0}, {3, 2, 2}};
  for (int i = 0; i < 4; ++i) {
    InstanceOptions opt;
    opt.max_H = 8;
    opt.mu_scale = 0.05;
    opt.q_kind = kinds[i][0];
    opt.r_kind = kinds[i][1];
    opt.b_kind = kinds[i][2];
    Instance in = random_instance(instance_seed(2, i), opt);
    // A visible covariance, so that Tr(Sigma D'PD) matters against the sampling error.
    Random r(derive_seed(in.seed, 7));
    const Mat3 A = r.gaussian<3, 3>();
    in.h.human.sigma = 2.5e-3 * A * A.transpose();
    INFO(describe(in));

    const UaDareSolver solver(in.w);
    Plan plan;
    RiccatiTrace trace;
    solver.solve(in.h, plan, &trace);
    const int H = in.h.H;
    std::vector<StagePolicy> policy;
    std::vector<Vec6> step;  // r(k) - r(k+1), wrapped
    for (int k = 0; k < H; ++k) {
      const auto K = static_cast<std::size_t>(k);
      const Vec6 d = independent_mean_step(in.h, k);
      policy.push_back(stage_policy(in.w, in.h, trace.P[K + 1], trace.p[K + 1], d));
      step.push_back(d + D * in.h.human.mu);
    }
    const Mat3 L = Eigen::LLT<Mat3>(in.h.human.sigma).matrixL();

    NormalSampler normal(derive_seed(in.seed, 8));
    double mean = 0.0, m2 = 0.0;
    for (int s = 1; s <= kSamples; ++s) {
      Vec6 e = in.h.e0;
      double cost = e.dot(in.w.Q * e);
      for (int k = 0; k < H; ++k) {
        const auto& pk = policy[static_cast<std::size_t>(k)];
        const Vec9 u = -(pk.gain * e + pk.offset);
        const Vec3 n(normal(), normal(), normal());
        const Vec3 wk = in.h.human.mu + L * n;
        e += in.h.B * u + step[static_cast<std::size_t>(k)] - D * wk;
        cost += u.dot(in.w.R * u) + e.dot(in.w.Q * e);
      }
      const double delta = cost - mean;
      mean += delta / s;
      m2 += delta * (cost - mean);
    }
    const double se = std::sqrt(m2 / (kSamples - 1) / kSamples);
    INFO("J* = " << plan.cost << ", Monte Carlo " << mean << " +- " << se);
    CHECK(plan.cost == Approx(plan.P0.cwiseProduct(Mat6(in.h.e0 * in.h.e0.transpose())).sum() +
                              2.0 * in.h.e0.dot(plan.p0) + plan.c0));
    // When the noise only moves directions that Q ignores, every sample costs the same
    // and se is 0: the mean then equals J* to rounding of the sums.
    CHECK(std::abs(plan.cost - mean) <= 4.0 * se + 1e-12 * std::abs(plan.cost));

    // Power, where Q = c I makes both terms large against the sampling error: the paper's
    // printed eq. 11 (without mu'D'P D mu per stage) and a recursion without
    // Tr(Sigma D'P D) are both rejected by the same samples.
    if (opt.q_kind != 3) continue;
    double mu_terms = 0.0, sigma_terms = 0.0;
    for (int k = 0; k < H; ++k) {
      const Mat6& Pn = trace.P[static_cast<std::size_t>(k + 1)];
      mu_terms += (D * in.h.human.mu).dot(Pn * (D * in.h.human.mu));
      sigma_terms += (in.h.human.sigma * (D.transpose() * Pn * D)).trace();
    }
    CHECK(std::abs(plan.cost - mu_terms - mean) > 4.0 * se);
    CHECK(std::abs(plan.cost - sigma_terms - mean) > 4.0 * se);
  }
}

TEST_CASE("certainty equivalence: Sigma changes only c0, by sum Tr(Sigma D'P(k+1)D)", "[ua_dare]") {
  const Mat63 D = human_map();
  for (int i = 0; i < instance_count(); ++i) {
    Instance in = random_instance(instance_seed(3, i));
    INFO(describe(in));
    Random r(derive_seed(in.seed, 3));
    const Mat3 A = r.gaussian<3, 3>();
    const UaDareSolver solver(in.w);
    Plan with, without;
    RiccatiTrace trace;
    in.h.human.sigma = r.log_uniform(-6, -1) * A * A.transpose();
    solver.solve(in.h, with, &trace);
    const Mat3 sigma = in.h.human.sigma;
    in.h.human.sigma.setZero();
    solver.solve(in.h, without);
    bool same_u = true;
    for (int k = 0; k < in.h.H; ++k) same_u = same_u && with.u[static_cast<std::size_t>(k)] == without.u[static_cast<std::size_t>(k)];
    CHECK(same_u);
    CHECK(with.P0 == without.P0);
    CHECK(with.p0 == without.p0);
    double expected = 0.0, scale = std::abs(without.c0);
    for (int k = 0; k < in.h.H; ++k) {
      const double t = (sigma * (D.transpose() * trace.P[static_cast<std::size_t>(k + 1)] * D)).trace();
      expected += t;
      scale += std::abs(t);
    }
    REQUIRE(expected >= 0.0);  // 0 when Q weighs no position row
    CHECK(std::abs((with.c0 - without.c0) - expected) <= 1e-12 * scale);
  }
}

TEST_CASE("mu = 0, Sigma = 0 is plain finite-horizon LQ tracking", "[ua_dare]") {
  // The tracker written in pose coordinates, s(k+1) = s(k) + B u(k), cost
  // sum ||s(k) - r(k)||_Q^2 + sum ||u(k)||_R^2, value s'P s - 2 v's + w (textbook LQ
  // tracking), in long double. It shares nothing with the error form but the model.
  InstanceOptions opt;
  opt.orientation_crossing = false;  // pose coordinates see the raw reference
  double worst_u = 0.0, worst_cost = 0.0;
  for (int i = 0; i < instance_count(); ++i) {
    Instance in = random_instance(instance_seed(4, i), opt);
    in.h.human = HumanBelief{};
    INFO(describe(in));
    const int H = in.h.H;
    using M6 = Eigen::Matrix<LD, 6, 6>;
    using V6 = Eigen::Matrix<LD, 6, 1>;
    using M9 = Eigen::Matrix<LD, 9, 9>;
    using M69 = Eigen::Matrix<LD, 6, 9>;
    const M6 Q = in.w.Q.cast<LD>();
    const M9 R = in.w.R.cast<LD>();
    const M69 B = in.h.B.cast<LD>();
    auto r = [&](int k) -> V6 { return in.h.ref[static_cast<std::size_t>(k)].cast<LD>(); };
    std::vector<M6> P(static_cast<std::size_t>(H + 1));
    std::vector<V6> v(static_cast<std::size_t>(H + 1));
    std::vector<LD> wv(static_cast<std::size_t>(H + 1));
    P[static_cast<std::size_t>(H)] = Q;
    v[static_cast<std::size_t>(H)] = Q * r(H);
    wv[static_cast<std::size_t>(H)] = r(H).dot(Q * r(H));
    std::vector<Eigen::Matrix<LD, 9, 6>> M(static_cast<std::size_t>(H));
    for (int k = H - 1; k >= 0; --k) {
      const auto K = static_cast<std::size_t>(k);
      const M9 S = R + B.transpose() * P[K + 1] * B;
      M[K] = S.ldlt().solve(B.transpose());
      const M6 BM = B * M[K];
      P[K] = Q + P[K + 1] - P[K + 1] * BM * P[K + 1];
      v[K] = Q * r(k) + v[K + 1] - P[K + 1] * BM * v[K + 1];
      wv[K] = r(k).dot(Q * r(k)) + wv[K + 1] - v[K + 1].dot(BM * v[K + 1]);
    }
    V6 s = in.h.e0.cast<LD>() + r(0);
    const LD cost = s.dot(P[0] * s) - 2 * v[0].dot(s) + wv[0];
    std::vector<Vec9> truth;
    for (int k = 0; k < H; ++k) {
      const auto K = static_cast<std::size_t>(k);
      const Eigen::Matrix<LD, 9, 1> u = -M[K] * (P[K + 1] * s - v[K + 1]);
      truth.push_back(u.cast<double>());
      s += B * u;
    }
    const UaDareSolver solver(in.w);
    Plan plan;
    solver.solve(in.h, plan);
    const double eu = relative_error(plan, truth);
    const double ec = std::abs(plan.cost - static_cast<double>(cost)) / static_cast<double>(cost);
    worst_u = std::max(worst_u, eu);
    worst_cost = std::max(worst_cost, ec);
    CHECK(eu <= dense_bound(in.w, in.h, eu));
    CHECK(ec <= 1e-9);
  }
  WARN("plain LQ tracking: largest relative error of u " << worst_u << ", of J* " << worst_cost);
}

TEST_CASE("H = 1 matches the closed form", "[ua_dare]") {
  const Mat63 D = human_map();
  for (int i = 0; i < instance_count(); ++i) {
    InstanceOptions opt;
    opt.max_H = 1;
    Instance in = random_instance(instance_seed(5, i), opt);
    INFO(describe(in));
    const bool zero_belief = i % 2 == 0;  // half plain LQ tracking, half with a belief
    if (zero_belief) in.h.human = HumanBelief{};
    const Mat6& Q = in.w.Q;
    const Mat69& B = in.h.B;
    // x = e0 + r(0) - r(1) - D mu; u*(0) = -(R + B'QB)^-1 B'Q x;
    // J* = e0'Q e0 + x'(Q - Q B (R + B'QB)^-1 B'Q) x + Tr(Sigma D'Q D).
    const Vec6 x = in.h.e0 + independent_mean_step(in.h, 0);
    const Mat9 S = in.w.R + B.transpose() * Q * B;
    const Eigen::LDLT<Mat9> ldlt(S);
    // u*(0) in long double: the closed form in double can itself be off by more than
    // 1e-9 relative (see dense_bound).
    const Eigen::Matrix<LD, 9, 9> SL =
        in.w.R.cast<LD>() + B.cast<LD>().transpose() * Q.cast<LD>() * B.cast<LD>();
    const Vec9 u = (-SL.ldlt().solve(B.cast<LD>().transpose() * (Q.cast<LD>() * x.cast<LD>())))
                       .cast<double>();
    const double cost = in.h.e0.dot(Q * in.h.e0) + x.dot(Q * x) -
                        (B.transpose() * Q * x).dot(ldlt.solve(B.transpose() * (Q * x))) +
                        (in.h.human.sigma * (D.transpose() * Q * D)).trace();
    const UaDareSolver solver(in.w);
    Plan plan;
    solver.solve(in.h, plan);
    const double rel = (plan.first() - u).norm() / u.norm();
    CHECK(rel <= dense_bound(in.w, in.h, rel));
    CHECK(std::abs(plan.cost - cost) <= 1e-9 * std::abs(cost));
  }
}

TEST_CASE("every P(k) is symmetric, P(k) >= P(k+1) >= Q, and P(k) shares the null space of Q",
          "[ua_dare]") {
  // What holds, and what is tested: with A = I a component of e that Q does not weigh
  // (a zero row of Q, or any null vector) never reaches the cost, so P(k) n = 0 for every
  // k and null vector n of Q: P(k) is positive definite exactly when Q is. In general
  // P(k) is symmetric, P(k) - Q and P(k) - P(k+1) are positive semidefinite (one more
  // stage can only add cost), and on the complement of null(Q) P(k) is positive definite
  // with smallest eigenvalue at least that of Q there.
  for (int i = 0; i < instance_count(); ++i) {
    const Instance in = random_instance(instance_seed(6, i));
    INFO(describe(in));
    const UaDareSolver solver(in.w);
    Plan plan;
    RiccatiTrace trace;
    solver.solve(in.h, plan, &trace);
    REQUIRE(trace.H == in.h.H);
    CHECK(trace.P[static_cast<std::size_t>(in.h.H)] == in.w.Q);
    CHECK(trace.P[0] == plan.P0);
    // Complement of null(Q): orthonormal basis from the full QR of the null basis.
    const int z = static_cast<int>(in.null_Q.cols());
    Eigen::MatrixXd range_Q;
    if (z == 0) {
      range_Q = Eigen::MatrixXd::Identity(6, 6);
    } else {
      const Eigen::HouseholderQR<Eigen::MatrixXd> qr(in.null_Q);
      const Eigen::MatrixXd full = qr.householderQ() * Eigen::MatrixXd::Identity(6, 6);
      range_Q = full.rightCols(6 - z);
    }
    const double q_floor = min_eigenvalue(range_Q.transpose() * in.w.Q * range_Q);
    REQUIRE(q_floor > 0.0);
    for (int k = 0; k <= in.h.H; ++k) {
      INFO("k = " << k);
      const Mat6& P = trace.P[static_cast<std::size_t>(k)];
      const double scale = P.norm();
      CHECK(P == P.transpose());
      CHECK(min_eigenvalue(P - in.w.Q) >= -1e-12 * scale);
      if (k < in.h.H) CHECK(min_eigenvalue(P - trace.P[static_cast<std::size_t>(k + 1)]) >= -1e-12 * scale);
      if (z > 0) CHECK((P * in.null_Q).norm() <= 1e-12 * scale);
      CHECK(min_eigenvalue(range_Q.transpose() * P * range_Q) >= q_floor * (1.0 - 1e-9));
      if (z == 0) CHECK(min_eigenvalue(P) > 0.0);
    }
  }
}

// uampc's plan and trace against the textbook 9x9 recursion's on one instance.
struct TextbookComparison {
  Plan book;
  RiccatiTrace trace;
  double u = 0.0, P = 0.0, p = 0.0, c = 0.0;  // relative differences
  std::vector<Vec9> truth;                     // the dense truth
  double book_error = 0.0;                     // the textbook's u against it
  // On some ill-conditioned instances (PSD Q, rank-deficient B, cond(R) near 1e5) the
  // textbook's 9x9 solve is itself off the long-double truth by more than 1e-8; the
  // bound on u then widens by the textbook's own error.
  double u_bound() const { return 1e-8 + book_error; }
};

TextbookComparison compare_with_textbook(const Instance& in, const Plan& fast, const RiccatiTrace& tf) {
  TextbookComparison t;
  solve_textbook(in.w, in.h, t.book, &t.trace);
  const RiccatiTrace& tb = t.trace;
  double eu = 0.0, nu = 0.0;
  for (int k = 0; k < in.h.H; ++k) {
    const auto K = static_cast<std::size_t>(k);
    eu += (fast.u[K] - t.book.u[K]).squaredNorm();
    nu += t.book.u[K].squaredNorm();
  }
  t.u = std::sqrt(eu / nu);
  for (int k = 0; k <= in.h.H; ++k) {
    const auto K = static_cast<std::size_t>(k);
    t.P = std::max(t.P, (tf.P[K] - tb.P[K]).norm() / tb.P[K].norm());
    // p and c are sums of terms of both signs: judged against the size of those terms.
    const double pscale = tb.P[K].norm() * (1.0 + tb.e[0].norm()) + tb.p[K].norm();
    t.p = std::max(t.p, (tf.p[K] - tb.p[K]).norm() / pscale);
    t.c = std::max(t.c, std::abs(tf.c[K] - tb.c[K]) / (std::abs(tb.c[K]) + pscale));
  }
  t.truth = dense_controls(in.w, in.h);
  t.book_error = relative_error(t.book, t.truth);
  return t;
}

// The bounds of "agrees with the textbook recursion to rounding"; returns the largest
// ratio of a difference to its bound.
double check_textbook_bounds(const TextbookComparison& t, const Instance& in, const Plan& fast) {
  CHECK(t.u <= t.u_bound());
  CHECK(t.P <= 1e-11);
  CHECK(t.p <= 1e-12);
  CHECK(t.c <= 1e-12);
  const double cost_bound = 1e-10 * cost_scale(t.book, in.h);
  INFO(std::setprecision(17) << "J* " << fast.cost << ", textbook " << t.book.cost << ", term scale "
                             << cost_scale(t.book, in.h));
  CHECK(std::abs(fast.cost - t.book.cost) <= cost_bound);
  return std::max({t.u / t.u_bound(), t.P / 1e-11, t.p / 1e-12, t.c / 1e-12,
                   std::abs(fast.cost - t.book.cost) / cost_bound});
}

TEST_CASE("the 6x6 fast form agrees with the textbook 9x9 recursion to rounding", "[ua_dare]") {
  double worst_u = 0.0, worst_P = 0.0, worst_p = 0.0, worst_c = 0.0;
  int textbook_off = 0;  // instances where the textbook misses the truth by > 1e-8
  for (int i = 0; i < instance_count(); ++i) {
    const Instance in = random_instance(instance_seed(7, i));
    INFO(describe(in));
    const UaDareSolver solver(in.w);
    Plan fast;
    RiccatiTrace tf;
    solver.solve(in.h, fast, &tf);
    const TextbookComparison t = compare_with_textbook(in, fast, tf);
    worst_u = std::max(worst_u, t.u);
    worst_P = std::max(worst_P, t.P);
    worst_p = std::max(worst_p, t.p);
    worst_c = std::max(worst_c, t.c);
    check_textbook_bounds(t, in, fast);
    // Where the textbook is off the truth, the fast form must be the closer of the two.
    if (t.book_error > 1e-8) {
      ++textbook_off;
      CHECK(relative_error(fast, t.truth) <= t.book_error);
    }
  }
  WARN("fast vs textbook, largest relative differences: u " << worst_u << ", P " << worst_P
                                                            << ", p " << worst_p << ", c " << worst_c
                                                            << "; textbook off the truth by > 1e-8 on "
                                                            << textbook_off << " instances");
}

TEST_CASE("orientation differences are wrapped across +-pi, positions are not", "[ua_dare]") {
  SECTION("reference_step") {
    Horizon h;
    h.H = 1;
    h.ref[0] << 7.5, 0.0, 0.0, 3.1, -3.1, kPi;
    h.ref[1] << 0.5, 0.0, 0.0, -3.1, 3.1, 0.0;
    const Vec6 d = reference_step(h, 0);
    CHECK(d(0) == 7.0);  // a position difference above 2 pi stays as it is
    CHECK(d(3) == Approx(6.2 - 2 * kPi).margin(1e-15));
    CHECK(d(4) == Approx(2 * kPi - 6.2).margin(1e-15));
    CHECK(d(5) == kPi);  // exactly pi stays pi
    h.ref[0](5) = 0.0;
    h.ref[1](5) = kPi;
    CHECK(reference_step(h, 0)(5) == kPi);  // -pi maps to pi: the interval is (-pi, pi]
    h.ref[1](5) = 4 * kPi + 0.25;
    CHECK(reference_step(h, 0)(5) == Approx(-0.25).margin(1e-14));
  }
  SECTION("a plan does not see which 2 pi representative the reference uses") {
    for (int i = 0; i < instance_count(); ++i) {
      Instance in = random_instance(instance_seed(8, i));
      INFO(describe(in));
      Random r(derive_seed(in.seed, 8));
      // Roll and yaw cross +-pi within the horizon.
      in.h.ref[0](3) = kPi - 0.03;
      in.h.ref[0](5) = -kPi + 0.02;
      for (int k = 1; k <= in.h.H; ++k) {
        const auto K = static_cast<std::size_t>(k);
        in.h.ref[K](3) = in.h.ref[K - 1](3) + 0.04;
        in.h.ref[K](5) = in.h.ref[K - 1](5) - 0.03;
      }
      Horizon wrapped = in.h, shifted = in.h;
      for (int k = 0; k <= in.h.H; ++k) {
        const auto K = static_cast<std::size_t>(k);
        for (int j = 3; j < 6; ++j) {
          wrapped.ref[K](j) = wrap(in.h.ref[K](j));
          shifted.ref[K](j) = in.h.ref[K](j) + 2 * kPi * r.integer(-3, 3);
        }
      }
      const UaDareSolver solver(in.w);
      Plan a, b, c;
      solver.solve(in.h, a);  // continuous, beyond pi
      solver.solve(wrapped, b);
      solver.solve(shifted, c);
      const auto truth = dense_controls(in.w, in.h);
      check_dense(a, in.w, in.h, truth);
      check_dense(b, in.w, in.h, truth);
      check_dense(c, in.w, in.h, truth);
      CHECK(std::abs(b.cost - a.cost) <= 1e-9 * std::abs(a.cost));
      CHECK(std::abs(c.cost - a.cost) <= 1e-9 * std::abs(a.cost));
    }
  }
}

TEST_CASE("N-BHU is the same solve with a zero belief", "[ua_dare]") {
  // One code path: a zero belief gives exactly the mu = 0 recursion, and the belief moves
  // the plan through mu (d_k = r(k) - r(k+1) - D mu) and nothing else.
  for (int i = 0; i < instance_count(); ++i) {
    Instance in = random_instance(instance_seed(9, i));
    INFO(describe(in));
    const UaDareSolver solver(in.w);
    Plan bhu, nbhu, shifted;
    solver.solve(in.h, bhu);
    Horizon h0 = in.h;
    h0.human = HumanBelief{};
    solver.solve(h0, nbhu);
    // Moving the reference by D mu per step is the same as a mean human drift mu.
    Horizon moved = h0;
    for (int k = 0; k <= in.h.H; ++k) {
      moved.ref[static_cast<std::size_t>(k)].head<3>() += k * in.h.human.mu;
    }
    solver.solve(moved, shifted);
    const auto truth = dense_controls(in.w, in.h);
    check_dense(bhu, in.w, in.h, truth);
    check_dense(shifted, in.w, in.h, truth);
    check_dense(nbhu, in.w, h0, dense_controls(in.w, h0));
  }
}

TEST_CASE("a solve does not allocate", "[ua_dare]") {
  const Instance in = random_instance(instance_seed(10, 0));
  const UaDareSolver solver(in.w);
  Plan plan;
  RiccatiTrace trace;
  Horizon h = in.h;
  for (int H : {1, 5, kMaxHorizon}) {
    h.H = H;
    uampc::testing::AllocationCounter counter;
    solver.solve(h, plan);
    solver.solve(h, plan, &trace);
    solve_textbook(in.w, h, plan);
    const long allocations = counter.stop();
    INFO("H = " << H);
    CHECK(allocations == 0);
  }
  // The counter works (called through a volatile pointer so that it cannot be elided),
  // for malloc and for an Eigen matrix of dynamic size.
  void* (*volatile allocate)(std::size_t) = std::malloc;
  uampc::testing::AllocationCounter counter;
  void* block = allocate(64);
  const long one = counter.stop();
  std::free(block);
  CHECK(one == 1);
  uampc::testing::AllocationCounter eigen_counter;
  volatile int rows = 4;
  Eigen::MatrixXd m(rows, 3);
  m.setZero();
  const long eigen_one = eigen_counter.stop();
  CHECK(eigen_one == 1);
  CHECK(m.sum() == 0.0);
}

TEST_CASE("an online belief's update does not allocate", "[ua_dare][online]") {
  // The whole history exists before the loop (as in the closed loop); each step the
  // tracker takes in one more offset and plans with the new posterior.
  std::vector<Vec3> h(401, Vec3::Zero());
  NormalSampler normal(4);
  for (std::size_t t = 1; t < h.size(); ++t) h[t] = h[t - 1] + Vec3(0.005 + 0.01 * normal(), 0.02 * normal(), 0.001);
  const RobotState state;
  const Vec6 pose = Vec6::Zero();
  const Mat69 jacobian = Mat69::Zero();
  Trajectory nominal;
  nominal.poses.assign(2, Vec6::Zero());
  ControllerContext c;
  BeliefSpec spec{BeliefSpec::Source::online, {}};
  spec.online.forgetting = 0.99;
  for (auto process : {HumanProcess::random_walk, HumanProcess::offset}) {
    c.process = process;
    BeliefTracker tracker(spec, c);
    tracker.reset();
    double sum = 0.0;
    uampc::testing::AllocationCounter counter;
    for (std::size_t t = 0; t < h.size(); ++t) {
      const Observation o{static_cast<int>(t), 0.1, state, pose, jacobian, h[t], std::span<const Vec3>(h).first(t + 1),
                          nominal, pose};
      sum += tracker.update(o).mu(0);
    }
    CHECK(counter.stop() == 0);
    CHECK(std::isfinite(sum));
    CHECK(tracker.estimate().samples() == (process == HumanProcess::random_walk ? 400 : 401));
  }
}

namespace {

// The message of the usage Error thrown by f, or "" when nothing is thrown.
template <typename F>
std::string usage_message(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    CHECK(e.kind() == Error::Kind::usage);
    CHECK(e.exit_status() == 2);
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("validation names what is wrong", "[ua_dare][validation]") {
  using Catch::Matchers::Contains;
  using Catch::Matchers::Equals;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  SECTION("valid input passes") {
    const Instance in = random_instance(instance_seed(11, 0));
    CHECK(usage_message([&] { validate_weights(in.w); }).empty());
    CHECK(usage_message([&] { validate_belief(in.h.human); }).empty());
    CHECK(usage_message([&] { validate_horizon(in.h); }).empty());
    Weights w;
    w.Q.setZero();  // Q = 0 is positive semidefinite
    CHECK(usage_message([&] { UaDareSolver s(w); }).empty());
  }
  SECTION("Q") {
    Weights w;
    w.Q(0, 1) = 0.5;
    CHECK_THAT(usage_message([&] { validate_weights(w); }),
               Equals("Q must be symmetric positive semidefinite, but row 2, column 1 "
                      "is 0 while row 1, column 2 is 0.5"));
    w = Weights{};
    w.Q(2, 2) = -0.25;
    CHECK_THAT(usage_message([&] { validate_weights(w); }),
               Equals("Q must be symmetric positive semidefinite, but its smallest "
                      "eigenvalue is -0.25 (largest 1)"));
    w.Q = 1e4 * Mat6::Identity();
    w.Q(0, 1) = w.Q(1, 0) = 2e4;  // symmetric, indefinite
    CHECK_THAT(usage_message([&] { UaDareSolver s(w); }),
               Contains("Q must be symmetric positive semidefinite, but its smallest "
                        "eigenvalue is -10000"));
    w = Weights{};
    w.Q(2, 3) = nan;
    CHECK_THAT(usage_message([&] { validate_weights(w); }),
               Equals("Q has a non-finite entry at row 3, column 4 (nan); every entry must be "
                      "a finite number"));
  }
  SECTION("R") {
    Weights w;
    w.R(4, 4) = -1.0;
    CHECK_THAT(usage_message([&] { validate_weights(w); }),
               Equals("R must be symmetric positive definite, but its smallest "
                      "eigenvalue is -1 (largest 1)"));
    w.R(4, 4) = 0.0;
    CHECK_THAT(usage_message([&] { UaDareSolver s(w); }),
               Contains("R must be symmetric positive definite"));
    w = Weights{};
    w.R(8, 0) = 0.1;
    CHECK_THAT(usage_message([&] { validate_weights(w); }),
               Equals("R must be symmetric positive definite, but row 9, column 1 is "
                      "0.1 while row 1, column 9 is 0"));
    w = Weights{};
    w.R(0, 0) = 1e-13;
    CHECK_THAT(usage_message([&] { validate_weights(w); }),
               Contains("R must be symmetric positive definite and usable in double "
                        "precision, but its condition number 1e+13 exceeds 1e+12"));
    w = Weights{};
    w.R(1, 1) = inf;
    CHECK_THAT(usage_message([&] { validate_weights(w); }),
               Equals("R has a non-finite entry at row 2, column 2 (inf); every entry "
                      "must be a finite number"));
  }
  SECTION("Sigma and mu") {
    HumanBelief b;
    b.sigma = Mat3::Identity();
    b.sigma(0, 2) = 0.1;
    CHECK_THAT(usage_message([&] { validate_belief(b); }),
               Equals("Sigma must be symmetric positive semidefinite, but row 3, column 1 "
                      "is 0 while row 1, column 3 is 0.1"));
    b.sigma = Mat3::Identity();
    b.sigma(0, 1) = b.sigma(1, 0) = 2.0;
    CHECK_THAT(usage_message([&] { validate_belief(b); }),
               Equals("Sigma must be symmetric positive semidefinite, but its smallest "
                      "eigenvalue is -1 (largest 3)"));
    b = HumanBelief{};
    b.mu(1) = nan;
    CHECK_THAT(usage_message([&] { validate_belief(b); }),
               Equals("mu has a non-finite entry at row 2 (nan); every entry must be a finite "
                      "number"));
    b = HumanBelief{};
    b.sigma(2, 2) = -inf;
    CHECK_THAT(usage_message([&] { validate_belief(b); }),
               Equals("Sigma has a non-finite entry at row 3, column 3 (-inf); every entry "
                      "must be a finite number"));
  }
  SECTION("the error names the input in a field of its own") {
    Weights w;
    w.R(4, 4) = -1.0;
    try {
      validate_weights(w);
      FAIL("no error");
    } catch (const InputError& e) {
      CHECK(e.subject() == "R");
      CHECK(e.problem() == "must be symmetric positive definite, but its smallest eigenvalue is -1 (largest 1)");
      CHECK(e.kind() == Error::Kind::usage);
    }
    HumanBelief b;
    b.sigma(0, 0) = -1.0;
    try {
      validate_belief(b);
      FAIL("no error");
    } catch (const InputError& e) {
      CHECK(e.subject() == "Sigma");
    }
  }
  SECTION("horizon") {
    Horizon h;
    h.H = 0;
    CHECK_THAT(usage_message([&] { validate_horizon(h); }),
               Equals("horizon.H must be an integer in [1, 64], got 0"));
    h.H = kMaxHorizon + 1;
    CHECK_THAT(usage_message([&] { validate_horizon(h, "mpc.horizon"); }),
               Equals("mpc.horizon.H must be an integer in [1, 64], got 65"));
    h.H = kMaxHorizon;
    CHECK(usage_message([&] { validate_horizon(h); }).empty());
    h.H = 3;
    h.B(5, 8) = nan;
    CHECK_THAT(usage_message([&] { validate_horizon(h); }),
               Equals("horizon.B has a non-finite entry at row 6, column 9 (nan); every entry "
                      "must be a finite number"));
    h.B(5, 8) = 0.0;
    h.ref[3](4) = inf;
    CHECK_THAT(usage_message([&] { validate_horizon(h); }),
               Equals("horizon.ref(3) has a non-finite entry at row 5 (inf); every entry must be "
                      "a finite number"));
    h.H = 2;  // ref(3) lies beyond the horizon and is not read
    CHECK(usage_message([&] { validate_horizon(h); }).empty());
    h.e0(0) = nan;
    CHECK_THAT(usage_message([&] { validate_horizon(h); }),
               Equals("horizon.e0 has a non-finite entry at row 1 (nan); every entry must be a "
                      "finite number"));
  }
}

namespace uampc {
// Reaches the solver's forced paths, so that both recursions are tested on purpose.
struct UaDareSolverTestAccess {
  static bool forced(const UaDareSolver& s, const Horizon& h, Plan& out, FormChoice choice) {
    return s.solve_path(h, out, nullptr, choice);
  }
  static bool general(const UaDareSolver& s, const Horizon& h, Plan& out, RiccatiTrace* t) {
    return s.solve_path(h, out, t, FormChoice::general);
  }
  static bool transformed(const UaDareSolver& s, const Horizon& h, Plan& out, RiccatiTrace* t) {
    return s.solve_path(h, out, t, FormChoice::transformed);
  }
  static bool automatic(const UaDareSolver& s, const Horizon& h, Plan& out, RiccatiTrace* t) {
    return s.solve_path(h, out, t, FormChoice::automatic);
  }
};
}  // namespace uampc

namespace {

// The bounds of "the 6x6 fast form agrees with the textbook 9x9 recursion to rounding" and
// of the dense truth, for one plan and trace.
// Returns the largest ratio of a difference to its bound.
double check_against_truths(const Instance& in, const Plan& fast, const RiccatiTrace& tf) {
  const TextbookComparison t = compare_with_textbook(in, fast, tf);
  const RiccatiTrace& tb = t.trace;
  double drift = 0.0;
  for (int k = 0; k <= in.h.H; ++k) {
    const auto K = static_cast<std::size_t>(k);
    CHECK(tf.P[K] == tf.P[K].transpose());
    // The mean errors differ by what the controls' differences explain,
    // e_f(k) - e_b(k) = sum_{j<k} B (u_f(j) - u_b(j)), and by rounding.
    CHECK((tf.e[K] - tb.e[K]).norm() <= 1e-8 * (1.0 + tb.e[K].norm()) + drift);
    if (k < in.h.H) drift += (in.h.B * (fast.u[K] - t.book.u[K])).norm();
  }
  const double textbook_ratio = check_textbook_bounds(t, in, fast);
  CHECK(fast.P0 == tf.P[0]);
  CHECK(fast.p0 == tf.p[0]);
  // The dense bound does not widen with the textbook's error.
  const double ed = relative_error(fast, t.truth);
  const double d_bound = dense_bound(in.w, in.h, ed);
  CHECK(ed <= d_bound);
  return std::max(textbook_ratio, ed / d_bound);
}

}  // namespace

TEST_CASE("both paths: transformed S = F'PF and general, each against textbook and dense truth",
          "[ua_dare][paths]") {
  using Access = UaDareSolverTestAccess;
  int transformed_runs = 0, general_runs = 0;
  double worst_transformed = 0.0, worst_general = 0.0;
  for (int i = 0; i < instance_count(); ++i) {
    const Instance in = random_instance(instance_seed(7, i));  // the textbook test's instances
    INFO(describe(in));
    const UaDareSolver solver(in.w);
    Plan plan, plain;
    RiccatiTrace trace;
    // The automatic choice, with and without the trace: the same numbers either way.
    const bool fast = Access::automatic(solver, in.h, plan, &trace);
    CHECK(Access::automatic(solver, in.h, plain, nullptr) == fast);
    bool same = plan.P0 == plain.P0 && plan.p0 == plain.p0 && plan.c0 == plain.c0;
    for (int k = 0; k < in.h.H; ++k) same = same && plan.u[static_cast<std::size_t>(k)] == plain.u[static_cast<std::size_t>(k)];
    CHECK(same);
    (fast ? transformed_runs : general_runs) += 1;
    const double m = check_against_truths(in, plan, trace);
    (fast ? worst_transformed : worst_general) = std::max(fast ? worst_transformed : worst_general, m);
    // The general path, forced, on every instance.
    {
      INFO("forced general");
      Plan g;
      RiccatiTrace tg;
      CHECK_FALSE(Access::general(solver, in.h, g, &tg));
      check_against_truths(in, g, tg);
    }
  }
  WARN("automatic choice: " << transformed_runs << " transformed, " << general_runs
                              << " general; largest difference / bound: transformed "
                              << worst_transformed << ", general " << worst_general);
  CHECK(transformed_runs > 0);
  CHECK(general_runs > 0);
}

TEST_CASE("transformed path, forced, on well-conditioned B, and rank-deficient B falls back", "[ua_dare][paths]") {
  using Access = UaDareSolverTestAccess;
  for (int i = 0; i < instance_count(); ++i) {
    InstanceOptions opt;
    opt.r_kind = i % 2 == 0 ? 0 : -1;
    opt.q_kind = i % 4 < 2 ? 0 : 3;  // definite Q
    opt.b_kind = 0;
    opt.max_H = 20;
    const Instance in = random_instance(instance_seed(13, i), opt);
    INFO(describe(in));
    const UaDareSolver solver(in.w);
    Plan plan;
    RiccatiTrace trace;
    if (opt.r_kind == 0) {
      // R = I: G = B B' = F F', so kappa_F(F) = sqrt(sum sigma^2 sum sigma^-2) over the
      // singular values of B. B = 0.1 x Gaussian is usually well conditioned; the
      // automatic choice takes the transformed form exactly when kappa_F <= 1e2 (Q is
      // definite and well conditioned in these instances).
      const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(in.h.B).singularValues();
      const double kappa_f = std::sqrt(sv.squaredNorm() * sv.cwiseInverse().squaredNorm());
      INFO("kappa_F(F) = " << kappa_f);
      Plan a;
      if (std::abs(kappa_f - 1e2) > 1e-6) CHECK(Access::automatic(solver, in.h, a, nullptr) == (kappa_f < 1e2));
    }
    REQUIRE(Access::transformed(solver, in.h, plan, &trace));
    if (opt.r_kind == 0) {
      check_against_truths(in, plan, trace);
    } else {
      CHECK(plan.P0.allFinite());
      CHECK(std::isfinite(plan.cost));
    }
  }
  for (int i = 0; i < 50; ++i) {
    InstanceOptions opt;
    opt.b_kind = 1;  // rank deficient: F singular
    const Instance in = random_instance(instance_seed(14, i), opt);
    INFO(describe(in));
    const UaDareSolver solver(in.w);
    Plan plan;
    RiccatiTrace trace;
    CHECK_FALSE(Access::automatic(solver, in.h, plan, &trace));
    check_against_truths(in, plan, trace);
  }
}

// ---------------------------------------------------------------------------------------
// The risk-sensitive (LEQG) solver: its theta -> 0 limit is the ua-DARE, its first-order
// change is the tangent of the recursion, H = 1 has a closed form, and the predicted
// criterion (2/theta) log E exp((theta/2) C) is checked against Monte Carlo.

namespace uampc {
struct LeqgSolverTestAccess {
  // The LEQG recursion itself, also at theta = 0 (solve() hands theta = 0 to the ua-DARE).
  static bool recurse(const LeqgSolver& s, const Horizon& h, double theta, Plan& out, LeqgTrace* t) {
    return s.recurse(h, theta, out, t, nullptr);
  }
  static bool recurse(const LeqgSolver& s, const Horizon& h, double theta, Plan& out, LeqgTrace* t,
                      FormChoice choice) {
    return s.recurse(h, theta, out, t, nullptr, choice);
  }
};
}  // namespace uampc

namespace {

// Fewer instances than the ua-DARE's properties: each LEQG property needs a breakdown
// search and several solves per instance.
int leqg_instances() { return std::max(1, instance_count() / 5); }

// An instance whose covariance reaches the cost: Sigma of full rank, scaled like the
// paper's (standard deviations of a few centimetres, q up to 4).
Instance leqg_instance(std::uint64_t seed, const InstanceOptions& opt = {}) {
  Instance in = random_instance(seed, opt);
  Random r(derive_seed(seed, 11));
  const Mat3 A = r.gaussian<3, 3>();
  in.h.human.sigma = r.log_uniform(-4, -2.5) * (A * A.transpose() + 0.1 * Mat3::Identity());
  return in;
}

// The policy the solver plans with at stage k, from its P~ and p~:
// u = -M~ (P~ (e + d_k) + p~), M~ = (R + B'P~B)^-1 B'.
StagePolicy leqg_policy(const Weights& w, const Horizon& h, const LeqgTrace& t, int k) {
  const auto i = static_cast<std::size_t>(k);
  return stage_policy(w, h, t.Pt[i], t.pt[i], t.d[i]);
}

}  // namespace

TEST_CASE("leqg: theta = 0 is the ua-DARE, bit for bit, and its own recursion at 0 agrees to rounding", "[leqg]") {
  for (int i = 0; i < leqg_instances(); ++i) {
    const Instance in = random_instance(instance_seed(40, i));
    INFO(describe(in));
    const UaDareSolver ua(in.w);
    const LeqgSolver leqg(in.w);
    Plan a, b, c;
    ua.solve(in.h, a);
    REQUIRE(leqg.solve(in.h, 0.0, b));
    bool same = a.cost == b.cost && a.P0 == b.P0 && a.p0 == b.p0 && a.c0 == b.c0;
    for (int k = 0; k < in.h.H; ++k) same = same && a.u[static_cast<std::size_t>(k)] == b.u[static_cast<std::size_t>(k)];
    CHECK(same);
    // The recursion with theta = 0 in the risk step: the expected cost and the dense truth.
    REQUIRE(LeqgSolverTestAccess::recurse(leqg, in.h, 0.0, c, nullptr));
    check_dense(c, in.w, in.h, dense_controls(in.w, in.h));
    CHECK(std::abs(c.cost - a.cost) <= 1e-10 * cost_scale(a, in.h));
    CHECK((c.P0 - a.P0).norm() <= 1e-10 * (a.P0.norm() + in.w.Q.norm()));
  }
}

TEST_CASE("leqg: the transformed form and the general form agree, and the automatic choice takes both",
          "[leqg][paths]") {
  // The LEQG stage runs in the ua-DARE's two forms (docs/leqg.md, "Computing it"); where the
  // transformed one is admissible (definite Q, well-conditioned F) both must give the same
  // plan, criterion and trace to rounding, from well inside the admissible interval to
  // close to its end.
  int transformed_runs = 0, general_runs = 0;
  double worst = 0.0;
  for (int i = 0; i < leqg_instances(); ++i) {
    InstanceOptions opt;
    opt.q_kind = i % 2 == 0 ? 3 : 0;  // definite Q
    opt.r_kind = i % 3 == 0 ? -1 : 0;
    opt.b_kind = 0;
    opt.max_H = 12;
    const Instance in = leqg_instance(instance_seed(46, i), opt);
    INFO(describe(in));
    const LeqgSolver solver(in.w);
    const double star = solver.breakdown(in.h);
    REQUIRE(std::isfinite(star));
    for (const double f : {0.1, 0.5, 0.9}) {
      INFO("theta = " << f << " theta*");
      const double theta = f * star;
      Plan t, g, a;
      LeqgTrace tt, tg;
      REQUIRE(LeqgSolverTestAccess::recurse(solver, in.h, theta, t, &tt, FormChoice::transformed));
      REQUIRE(LeqgSolverTestAccess::recurse(solver, in.h, theta, g, &tg, FormChoice::general));
      REQUIRE(solver.solve(in.h, theta, a));
      const UaDareSolver ua(in.w);
      FastForm form;
      ua.fast_form(in.h.B, form);
      (form.transformed ? transformed_runs : general_runs) += 1;
      const Plan& same = form.transformed ? t : g;  // what solve() must have run, bit for bit
      CHECK(a.cost == same.cost);
      CHECK(a.P0 == same.P0);
      CHECK(a.first() == same.first());
      if (!form.transformed) continue;  // forced onto a badly conditioned F: not a fair comparison
      // Rounding of the transformed form grows with kappa(F)^2 (ua_dare.cpp,
      // kMaxFactorCondition) and with the distance to breakdown, 1 / (1 - theta / theta*).
      const double tol = 1e-10 / (1.0 - f);
      double e = 0.0;
      for (int k = 0; k < in.h.H; ++k) {
        const auto K = static_cast<std::size_t>(k);
        e = std::max(e, (t.u[K] - g.u[K]).norm() / (g.u[K].norm() + 1e-300));
        e = std::max(e, (tt.Pt[K] - tg.Pt[K]).norm() / tg.Pt[K].norm());
        e = std::max(e, (tt.P[K] - tg.P[K]).norm() / tg.P[K].norm());
      }
      e = std::max(e, std::abs(t.cost - g.cost) / cost_scale(g, in.h));
      e = std::max(e, (t.P0 - g.P0).norm() / g.P0.norm());
      worst = std::max(worst, e / tol);
      CHECK(e <= tol);
    }
  }
  WARN("leqg forms: automatic choice " << transformed_runs << " transformed, " << general_runs
                                       << " general; largest difference / bound " << worst);
  CHECK(transformed_runs > 0);
  CHECK(general_runs > 0);
}

TEST_CASE("leqg: the control is continuous in theta, its derivative at 0 the tangent of the recursion",
          "[leqg]") {
  const Mat63 D = human_map();
  double worst = 0.0;
  for (int i = 0; i < leqg_instances(); ++i) {
    InstanceOptions opt;
    opt.b_kind = 0;  // a Jacobian of full rank: P(k) stays bounded up to the breakdown
    opt.max_H = 8;
    const Instance in = leqg_instance(instance_seed(41, i), opt);
    INFO(describe(in));
    const LeqgSolver solver(in.w);
    const double star = solver.breakdown(in.h);
    if (!std::isfinite(star)) continue;  // Q weighs no position the noise moves
    const Weights& w = in.w;
    const Mat69& B = in.h.B;
    const Mat6 DSD = D * in.h.human.sigma * D.transpose();
    // Tangent of the recursion at theta = 0 (docs/leqg.md, "First order in theta"):
    //   dP~ = dP + P DSD' P,  dp~ = dp + P DSD' p,  A = I - B M P,
    //   dP(k) = A' dP~ A,     dp(k) = A' (dP~ d + dp~ - dP~ B M g),
    //   du(0) = -M (dP~ e(1) + dp~),  e(1) = e0 + d_0 + B u(0).
    LeqgTrace t;
    Plan u0;
    REQUIRE(solver.solve(in.h, 0.0, u0, &t));
    Mat6 dP = Mat6::Zero();
    Vec6 dp = Vec6::Zero();
    Mat6 dPt;
    Vec6 dpt;
    Mat96 M0;
    for (int k = in.h.H - 1; k >= 0; --k) {
      const auto K = static_cast<std::size_t>(k);
      const Mat6& P = t.P[K + 1];
      const Vec6& p = t.p[K + 1];
      dPt = dP + P * DSD * P;
      dpt = dp + P * DSD * p;
      const Mat96 M = (w.R + B.transpose() * P * B).ldlt().solve(B.transpose());
      const Mat6 A = Mat6::Identity() - B * M * P;
      const Vec6 g = P * t.d[K] + p;
      dP = A.transpose() * dPt * A;
      dp = A.transpose() * (dPt * t.d[K] + dpt - dPt * (B * (M * g)));
      M0 = M;
    }
    const Vec6 e1 = in.h.e0 + t.d[0] + B * u0.first();
    const Vec9 analytic = -M0 * (dPt * e1 + dpt);

    // Richardson-extrapolated forward differences D(h) = (u(h) - u(0)) / h: with
    // R(h) = 2 D(h) - D(2h), (4 R(h) - R(2h)) / 3 = u'(0) + O(h^3). The differences are taken
    // along one code path: solve() hands theta = 0 to the ua-DARE, whose rounding differs
    // from the recursion's by more than h u'(0) allows.
    const double step = 1e-3 * star;
    REQUIRE(LeqgSolverTestAccess::recurse(solver, in.h, 0.0, u0, nullptr));
    Plan a, b, c4;
    REQUIRE(solver.solve(in.h, step, a));
    REQUIRE(solver.solve(in.h, 2.0 * step, b));
    REQUIRE(solver.solve(in.h, 4.0 * step, c4));
    const Vec9 d1 = (a.first() - u0.first()) / step, d2 = (b.first() - u0.first()) / (2.0 * step),
               d4 = (c4.first() - u0.first()) / (4.0 * step);
    const Vec9 r1 = 2.0 * d1 - d2, r2 = 2.0 * d2 - d4;
    const Vec9 fd = (4.0 * r1 - r2) / 3.0;
    // Rounding in u(theta) - u(0) is about eps |u| / step; the change it is measured
    // against is |u'| theta*, here floored at 1e-3 |u(0)|.
    // The rounding of u itself: the disagreement of the two code paths at theta = 0 (the
    // recursion and the ua-DARE), or eps kappa |u| with kappa the condition number of the
    // stacked problem, whichever is larger; the combination above amplifies it by up to
    // 8 / step, and the solves at theta > 0 round as well: 32 / step is allowed.
    Plan ua;
    REQUIRE(solver.solve(in.h, 0.0, ua));
    const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(
                                   dense_problem(in.w, in.h).hess.cast<double>(), Eigen::EigenvaluesOnly)
                                   .eigenvalues();
    const double eps_kappa = std::numeric_limits<double>::epsilon() * ev(ev.size() - 1) / ev(0);
    const double noise = std::max((ua.first() - u0.first()).norm(), eps_kappa * u0.first().norm());
    const double scale = analytic.norm() + 1e-3 * u0.first().norm() / star;
    const double err = (fd - analytic).norm() / (scale + 1e6 * 32.0 * noise / step);
    worst = std::max(worst, err);
    INFO("theta* " << star << ", |u'(0)| " << analytic.norm() << ", |u(0)| " << u0.first().norm()
                   << ", rounding of u " << noise);
    CHECK(err <= 1e-6);
    // The one-sided difference is off by O(h): the derivative is not matched by accident.
    CHECK((d1 - analytic).norm() <= 1e-2 * scale);
    // Continuity: the change of the plan shrinks with theta.
    CHECK((a.first() - u0.first()).norm() <= 1.5 * step * analytic.norm() + 1e-9 * u0.first().norm());
  }
  WARN("leqg: largest error of the finite-difference derivative at theta = 0: " << worst);
}

TEST_CASE("leqg: H = 1 matches the closed form", "[leqg]") {
  // P~ = (Q^-1 - theta D Sigma D')^-1 (the inverse form, by another route than the solver's
  // rank-3 update); u*(0) = -(R + B'P~B)^-1 B'P~ x with x = e0 + r(0) - r(1) - D mu;
  // J = e0'Q e0 + x'(P~ - P~B (R + B'P~B)^-1 B'P~) x - (1/theta) log det(I - theta Sigma D'QD),
  // in long double.
  using M6 = Eigen::Matrix<LD, 6, 6>;
  using M9 = Eigen::Matrix<LD, 9, 9>;
  using M3 = Eigen::Matrix<LD, 3, 3>;
  const Mat63 D = human_map();
  double worst_u = 0.0, worst_cost = 0.0;
  for (int i = 0; i < leqg_instances(); ++i) {
    InstanceOptions opt;
    opt.max_H = 1;
    opt.q_kind = i % 2 == 0 ? 3 : 0;  // the paper's c I, or positive definite
    opt.r_kind = 0;  // R = I: the double solve itself is then good to 1e-12 (a badly scaled
                     // R alone amplifies rounding past it, see dense_bound)
    opt.b_kind = 0;
    const Instance in = leqg_instance(instance_seed(42, i), opt);
    INFO(describe(in));
    const LeqgSolver solver(in.w);
    const double star = solver.breakdown(in.h);
    REQUIRE(std::isfinite(star));
    const double theta = (0.1 + 0.8 * (i % 5) / 4.0) * star;
    const M6 Q = in.w.Q.cast<LD>();
    const M6 Pt = (M6(Q.inverse()) - LD(theta) * (D * in.h.human.sigma * D.transpose()).cast<LD>()).inverse();
    const Eigen::Matrix<LD, 6, 9> B = in.h.B.cast<LD>();
    const M9 S = in.w.R.cast<LD>() + B.transpose() * Pt * B;
    const Eigen::Matrix<LD, 6, 1> x = (in.h.e0 + independent_mean_step(in.h, 0)).cast<LD>();
    const Eigen::Matrix<LD, 9, 1> u = -S.ldlt().solve(B.transpose() * (Pt * x));
    const M3 G = M3::Identity() - LD(theta) * in.h.human.sigma.cast<LD>() * Q.topLeftCorner<3, 3>();
    const LD e0Qe0 = in.h.e0.cast<LD>().dot(Q * in.h.e0.cast<LD>());
    const LD J = e0Qe0 + x.dot(Pt * x) + (B.transpose() * (Pt * x)).dot(u) - std::log(G.determinant()) / LD(theta);
    Plan plan;
    LeqgTrace trace;
    REQUIRE(solver.solve(in.h, theta, plan, &trace));
    const double eu = (plan.first() - u.cast<double>()).norm() / static_cast<double>(u.norm());
    const double ec = std::abs(plan.cost - static_cast<double>(J)) / static_cast<double>(std::abs(J));
    worst_u = std::max(worst_u, eu);
    worst_cost = std::max(worst_cost, ec);
    INFO("theta = " << theta / star << " theta*");
    CHECK(eu <= 1e-12);
    CHECK(ec <= 1e-12);
    CHECK((trace.Pt[0] - Pt.cast<double>()).norm() <= 1e-12 * static_cast<double>(Pt.norm()));
    // The last stage of a horizon breaks down where theta lambda_max(K'QK) = 1.
    const Mat63 K = noise_factor(in.h.human.sigma);
    const Mat3 A = K.transpose() * in.w.Q * K;
    const double lambda = Eigen::SelfAdjointEigenSolver<Mat3>(A).eigenvalues()(2);
    CHECK(std::abs(star * lambda - 1.0) <= 1e-12);
  }
  WARN("leqg H = 1: largest relative error of u " << worst_u << ", of the criterion " << worst_cost);
}

TEST_CASE("leqg: the breakdown value separates admissible from inadmissible theta", "[leqg]") {
  for (int i = 0; i < leqg_instances(); ++i) {
    const Instance in = leqg_instance(instance_seed(43, i));
    INFO(describe(in));
    const LeqgSolver solver(in.w);
    const double star = solver.breakdown(in.h);
    if (!std::isfinite(star)) {
      // No position row of Q: the covariance never reaches the cost.
      CHECK(in.w.Q.topLeftCorner<3, 3>().isZero(0.0));
      continue;
    }
    Plan plan;
    int stage = -2;
    CHECK(solver.solve(in.h, star * (1.0 - 1e-9), plan));
    CHECK(std::isfinite(plan.cost));
    CHECK_FALSE(solver.solve(in.h, star * (1.0 + 1e-9), plan, nullptr, &stage));
    CHECK((stage >= 0 && stage < in.h.H));
    // The last H stages of a longer horizon are this horizon's: theta* can only fall with H.
    if (in.h.H < kMaxHorizon) {
      Horizon longer = in.h;
      longer.H = in.h.H + 1;
      longer.ref[static_cast<std::size_t>(longer.H)] = in.h.ref[static_cast<std::size_t>(in.h.H)];
      CHECK(solver.breakdown(longer) <= star * (1.0 + 1e-12));
    }
    // Only theta Sigma enters: theta*(c Sigma) = theta*(Sigma) / c, the same plan.
    Horizon scaled = in.h;
    scaled.human.sigma *= 4.0;
    CHECK(solver.breakdown(scaled) == Approx(star / 4.0).epsilon(1e-11));
    // P~, p~ and so P, p and u* see theta Sigma only (the constant does not: its
    // log-determinant is divided by theta).
    Plan p1, p2;
    REQUIRE(solver.solve(in.h, 0.5 * star, p1));
    REQUIRE(solver.solve(scaled, 0.125 * star, p2));
    CHECK((p1.first() - p2.first()).norm() <= 1e-9 * p1.first().norm());
    CHECK((p1.P0 - p2.P0).norm() <= 1e-9 * p1.P0.norm());
    // The criterion grows with theta (it is E C + theta Var C / 4 + ...).
    Plan lo, hi;
    REQUIRE(solver.solve(in.h, 0.2 * star, lo));
    REQUIRE(solver.solve(in.h, 0.6 * star, hi));
    CHECK(hi.cost >= lo.cost - 1e-12 * cost_scale(lo, in.h));
  }
  // No covariance: nothing breaks down, and any theta is the ua-DARE.
  Instance in = random_instance(instance_seed(43, 0));
  in.h.human.sigma.setZero();
  const LeqgSolver solver(in.w);
  CHECK(std::isinf(solver.breakdown(in.h)));
}

TEST_CASE("leqg: Sigma moves the gain (no certainty equivalence)", "[leqg]") {
  // The ua-DARE's test "certainty equivalence" asserts that P, p and u ignore Sigma; here
  // the same change of Sigma moves P~, the gain M~ P~ and u*(0).
  int moved = 0, tried = 0;
  for (int i = 0; i < leqg_instances(); ++i) {
    InstanceOptions opt;
    opt.q_kind = i % 2 == 0 ? 3 : 0;  // Q weighs the positions
    opt.b_kind = 0;
    Instance in = leqg_instance(instance_seed(44, i), opt);
    INFO(describe(in));
    const LeqgSolver solver(in.w);
    const double star = solver.breakdown(in.h);
    REQUIRE(std::isfinite(star));
    const double theta = 0.5 * star;
    Plan with, without;
    LeqgTrace tw, to;
    REQUIRE(solver.solve(in.h, theta, with, &tw));
    const Mat3 sigma = in.h.human.sigma;
    in.h.human.sigma = 0.5 * sigma;  // theta stays admissible: theta*(Sigma / 2) = 2 theta*
    REQUIRE(solver.solve(in.h, theta, without, &to));
    ++tried;
    const StagePolicy a = leqg_policy(in.w, in.h, tw, 0), b = leqg_policy(in.w, in.h, to, 0);
    const double gain_change = (a.gain - b.gain).norm() / a.gain.norm();
    const double p_change = (with.P0 - without.P0).norm() / with.P0.norm();
    const double u_change = (with.first() - without.first()).norm() / with.first().norm();
    INFO("relative change of the gain " << gain_change << ", of P0 " << p_change << ", of u*(0) " << u_change);
    CHECK(p_change > 1e-9);
    CHECK(gain_change > 1e-9);
    CHECK(u_change > 1e-9);
    moved += gain_change > 1e-9;
  }
  CHECK(moved == tried);
}

TEST_CASE("leqg: the predicted criterion equals Monte Carlo of (2/theta) log E exp((theta/2) C)",
          "[leqg][monte_carlo]") {
  constexpr int kSamples = 100000;
  const Mat63 D = human_map();
  const int kinds[4][3] = {{3, 0, 0}, {0, 1, 0}, {3, 2, 2}, {2, 2, 0}};
  int rejected_mean = 0;
  for (int i = 0; i < 4; ++i) {
    InstanceOptions opt;
    opt.max_H = 6;
    opt.mu_scale = 0.05;
    opt.q_kind = kinds[i][0];
    opt.r_kind = kinds[i][1];
    opt.b_kind = kinds[i][2];
    Instance in = leqg_instance(instance_seed(45, i), opt);
    Random r(derive_seed(in.seed, 7));
    const Mat3 A = r.gaussian<3, 3>();
    in.h.human.sigma = 2.5e-3 * (A * A.transpose() + 0.1 * Mat3::Identity());
    INFO(describe(in));
    const LeqgSolver solver(in.w);
    const double star = solver.breakdown(in.h);
    REQUIRE(std::isfinite(star));
    // exp((theta/2) C) has a finite variance when E exp(theta C) is finite: theta well
    // below theta* / 2 keeps the estimator's variance finite and moderate.
    const double theta = 0.1 * star;
    Plan plan, mean_plan;
    LeqgTrace trace;
    REQUIRE(solver.solve(in.h, theta, plan, &trace));
    REQUIRE(solver.solve(in.h, 0.0, mean_plan));
    const int H = in.h.H;
    std::vector<StagePolicy> policy;
    std::vector<Vec6> step;
    for (int k = 0; k < H; ++k) {
      policy.push_back(leqg_policy(in.w, in.h, trace, k));
      step.push_back(trace.d[static_cast<std::size_t>(k)] + D * in.h.human.mu);
    }
    // The plan is this policy's first step (the solver computes it by another form, eq. L6).
    const Vec9 u0 = -(policy[0].gain * in.h.e0 + policy[0].offset);
    CHECK((plan.first() - u0).norm() <= 1e-9 * u0.norm());
    const Mat3 L = Eigen::LLT<Mat3>(in.h.human.sigma).matrixL();
    NormalSampler normal(derive_seed(in.seed, 8));
    std::vector<double> costs(kSamples);
    for (auto& cost : costs) {
      Vec6 e = in.h.e0;
      cost = e.dot(in.w.Q * e);
      for (int k = 0; k < H; ++k) {
        const auto& pk = policy[static_cast<std::size_t>(k)];
        const Vec9 u = -(pk.gain * e + pk.offset);
        const Vec3 n(normal(), normal(), normal());
        e += in.h.B * u + step[static_cast<std::size_t>(k)] - D * (in.h.human.mu + L * n);
        cost += u.dot(in.w.R * u) + e.dot(in.w.Q * e);
      }
    }
    // log-sum-exp: z = exp((theta/2)(C - C_max)) <= 1.
    const double cmax = *std::max_element(costs.begin(), costs.end());
    double mz = 0.0, m2 = 0.0;
    int s = 0;
    for (const double c : costs) {
      const double z = std::exp(0.5 * theta * (c - cmax));
      ++s;
      const double delta = z - mz;
      mz += delta / s;
      m2 += delta * (z - mz);
    }
    const double sd = std::sqrt(m2 / (kSamples - 1));
    const double estimate = cmax + 2.0 / theta * std::log(mz);
    const double se = 2.0 / theta * sd / (mz * std::sqrt(double(kSamples)));  // delta method
    INFO("theta = " << theta << ": predicted " << plan.cost << ", Monte Carlo " << estimate << " +- " << se
                    << "; the expected cost " << mean_plan.cost);
    CHECK(std::abs(plan.cost - estimate) <= 4.0 * se + 1e-12 * std::abs(plan.cost));
    CHECK(se > 0.0);
    // Power: the risk-neutral cost is rejected by the same samples where the risk term is
    // visible.
    rejected_mean += std::abs(mean_plan.cost - estimate) > 4.0 * se;
  }
  CHECK(rejected_mean >= 2);
}

TEST_CASE("leqg: a solve and a breakdown search do not allocate", "[leqg]") {
  const Instance in = leqg_instance(instance_seed(46, 0));
  const LeqgSolver solver(in.w);
  Plan plan;
  LeqgTrace trace;
  Horizon h = in.h;
  for (int H : {1, 5, kMaxHorizon}) {
    h.H = H;
    const double star = solver.breakdown(h);
    uampc::testing::AllocationCounter counter;
    const double again = solver.breakdown(h);
    const bool ok = solver.solve(h, 0.5 * star, plan) && solver.solve(h, 0.5 * star, plan, &trace) &&
                    solver.solve(h, 0.0, plan, &trace);
    const long allocations = counter.stop();
    INFO("H = " << H);
    CHECK(ok);
    CHECK(again == star);
    CHECK(allocations == 0);
  }
}

TEST_CASE("leqg kind: parameters are checked before a run, with the bound named", "[leqg][validation]") {
  const ControllerKind* kind = find_controller_kind("leqg");
  REQUIRE(kind != nullptr);
  ControllerContext c;
  c.weights.Q = 1e4 * Mat6::Identity();
  c.model.sigma = Vec3(0.014 * 0.014, 0.025 * 0.025, 0.010 * 0.010).asDiagonal();
  ControllerSpec spec = spec_with_defaults(*kind, "risky");
  auto set = [&](const std::string& key, double v) {
    for (auto& [k, value] : spec.params)
      if (k == key) value = v;
  };
  CHECK(make_controller(spec, c) != nullptr);  // theta = 0
  // Last stage: 1 / lambda_max(Sigma^1/2 Q_pos Sigma^1/2) = 1 / (1e4 * 0.025^2) = 0.16.
  set("theta", 0.2);
  const std::string past = usage_message([&] { make_controller(spec, c); });
  CHECK_THAT(past, Catch::Matchers::Contains("controllers.risky.theta: 0.2 is past the breakdown value 0.16 "));
  set("theta", 0.1);
  CHECK(make_controller(spec, c) != nullptr);
  {
    // The bound comes from the position block of Q, which the human's offset enters: light
    // orientation weights leave it where it is, heavy ones do not lower it.
    ControllerContext light = c, heavy = c;
    light.weights.Q.bottomRightCorner<3, 3>() = 10.0 * Mat3::Identity();
    heavy.weights.Q.bottomRightCorner<3, 3>() = 1e7 * Mat3::Identity();
    set("theta", 0.2);
    CHECK_THAT(usage_message([&] { make_controller(spec, light); }),
               Catch::Matchers::Contains("controllers.risky.theta: 0.2 is past the breakdown value 0.16 "));
    set("theta", 0.1);
    CHECK(make_controller(spec, heavy) != nullptr);
  }
  set("auto_fraction", 0.5);
  CHECK_THAT(usage_message([&] { make_controller(spec, c); }),
             Catch::Matchers::Contains("controllers.risky: give theta (0.1) or auto_fraction (0.5), not both"));
  set("theta", 0.0);
  CHECK(make_controller(spec, c) != nullptr);
  set("auto_fraction", 1.0);
  CHECK_THAT(usage_message([&] { make_controller(spec, c); }),
             Catch::Matchers::Contains("controllers.risky.auto_fraction must be less than 1"));
}
// ---- Pose selection by predicted cost (controllers/pose.hpp)

namespace {

// The Fetch at the default start with its arm joints moved by up to `spread` rad, a
// nominal window that runs away from the tip, and the paper's weights and human.
struct PoseCase {
  Robot robot = Robot::load([] {
    RobotSpec spec;
    spec.urdf = UAMPC_SOURCE_DIR "/data/fetch.urdf";
    return spec;
  }());
  RobotState x = default_initial_state();
  Vec6 s = Vec6::Zero();
  Mat6U J = Mat6U::Zero(6, 9);
  Trajectory nominal;
  std::vector<Vec3> history;
  Vec3 h = Vec3::Zero();
  Vec6 e = Vec6::Zero();
  Weights w;

  PoseCase(std::uint64_t seed, double spread) {
    Random r(seed);
    for (int j = 0; j < kArm; ++j) x.theta[1 + j] += spread * (2 * r.uniform() - 1);
    robot.pose_and_jacobian(x, s, J);
    const Vec6 drift = 0.01 * r.gaussian<6, 1>();
    for (int t = 0; t <= 10; ++t) nominal.poses.push_back(s + 0.02 * drift + t * drift);
    h = 0.01 * r.gaussian<3, 1>();
    history.push_back(h);
    Vec6 ref = nominal.at(0);
    ref.head<3>() += h;
    e = pose_difference(s, ref);
    w.Q = 10000.0 * Mat6::Identity();
  }
  Observation observation() const {
    return Observation{0, 0.1, x, s, J, h, std::span<const Vec3>(history), nominal, e, &robot};
  }
};

}  // namespace

TEST_CASE("a pose candidate's predicted cost is the ua-DARE's J* computed directly at its configuration",
          "[ua_dare][pose]") {
  for (int i = 0; i < std::min(instance_count(), 20); ++i) {
    const std::uint64_t seed = instance_seed(40, i);
    INFO("seed " << seed);
    const PoseCase pc(seed, 0.5);
    PoseSettings settings;
    settings.score = PoseScore::predicted_cost;
    settings.candidates = 16;
    settings.reach = 0.3;
    settings.transition = 0.5;
    settings.gain = 2.0;
    PoseSelector selector(settings, pc.w, 0.1);
    const Observation o = pc.observation();
    Horizon h;
    h.H = 5;
    fill_horizon(o, Preview::nominal, h);
    h.human.mu = Vec3(0.0052, 0.0047, 0.0021);
    h.human.sigma = Vec3(0.014 * 0.014, 0.025 * 0.025, 0.01 * 0.01).asDiagonal();
    const Horizon before = h;
    selector.step(o, h, std::numeric_limits<double>::quiet_NaN());
    CHECK(h.B == before.B);  // the controller's own horizon is left as it was
    const auto cands = selector.candidates();
    REQUIRE(cands.size() > 8);
    double best = std::numeric_limits<double>::infinity();
    int best_index = -1;
    for (const PoseCandidate& c : cands) {
      INFO("candidate " << c.index);
      Vec6 s;
      Mat6U J;
      pc.robot.pose_and_jacobian(c.state, s, J);
      Horizon direct = before;
      direct.B = 0.1 * J;
      Plan truth;
      solve_textbook(pc.w, direct, truth);
      const double effort = settings.gain * c.displacement.dot(pc.w.R * c.displacement) / (2 * 0.1);
      CHECK(c.score - settings.transition * effort == Approx(truth.cost).epsilon(1e-9));
      if (c.score < best) best = c.score, best_index = c.index;
    }
    CHECK(selector.chosen() == best_index);
    CHECK(selector.chosen_score() == best);
    // The controller's own J* for the current pose gives the same decision without a solve.
    PoseSelector reuse(settings, pc.w, 0.1);
    Plan own;
    UaDareSolver(pc.w).solve(h, own);
    reuse.step(o, h, own.cost);
    CHECK(reuse.chosen() == selector.chosen());
    CHECK(reuse.candidates()[0].score == Approx(cands[0].score).epsilon(1e-12));
  }
}

TEST_CASE("with mu = 0 and Sigma = 0 the predicted cost depends only on B: less authority costs more",
          "[ua_dare][pose]") {
  int strict = 0;
  const int n = instance_count();
  for (int i = 0; i < n; ++i) {
    InstanceOptions opt;
    opt.mu_scale = 0.0;
    Instance in = random_instance(instance_seed(41, i), opt);
    INFO(describe(in));
    in.h.human = HumanBelief{};
    Plan a, b;
    // B' = B with its smallest nonzero singular direction weakened ten times (toward a
    // singularity): B'R^-1B' <= BR^-1B' when R = I, so every input sequence of B' is
    // matched by B with no more effort, and J* can only rise.
    in.w.R = Mat9::Identity();
    const UaDareSolver unit(in.w);
    unit.solve(in.h, a);
    const Eigen::JacobiSVD<Mat69> svd(in.h.B, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Vec6 sv = svd.singularValues();
    int last = 5;
    while (last > 0 && sv[last] <= 1e-9 * sv[0]) --last;
    sv[last] *= 0.1;
    Eigen::Matrix<double, 6, 9> S = Eigen::Matrix<double, 6, 9>::Zero();
    S.leftCols<6>() = sv.asDiagonal();
    Horizon weak = in.h;
    weak.B = svd.matrixU() * S * svd.matrixV().transpose();
    unit.solve(weak, b);
    CHECK(b.cost >= a.cost * (1 - 1e-9) - 1e-12);
    strict += b.cost > a.cost * (1 + 1e-9);
  }
  CHECK(strict > n / 2);
  // The Fetch's own B at random arm poses, scored as the selector scores it: moving B
  // toward a singularity (its weakest direction shrunk) always raises the zero-belief score.
  for (int i = 0; i < 50; ++i) {
    const PoseCase pc(instance_seed(42, i), 0.8);
    INFO("seed " << instance_seed(42, i));
    Horizon h;
    h.H = 5;
    fill_horizon(pc.observation(), Preview::nominal, h);
    const Eigen::JacobiSVD<Mat69> svd(pc.J, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Vec6 sv = svd.singularValues();
    sv[5] *= 0.1;
    Eigen::Matrix<double, 6, 9> S = Eigen::Matrix<double, 6, 9>::Zero();
    S.leftCols<6>() = sv.asDiagonal();
    const Mat69 weak = svd.matrixU() * S * svd.matrixV().transpose();
    const UaDareSolver solver(pc.w);
    Plan scratch;
    const double full = predicted_cost(solver, h, pc.J, 0.1, scratch);
    const double near = predicted_cost(solver, h, weak, 0.1, scratch);
    CHECK(manipulability(weak) <= manipulability(pc.J) * (1 + 1e-12));
    CHECK(near > full);
  }
}

// ---- Pose selection: the choice, the parameters and the drive (controllers/pose.hpp)

namespace {

// A selector's decision at the PoseCase's observation, with the horizon it was scored on.
struct Decision {
  PoseSelector selector;
  Horizon h;
  Vec9 drive = Vec9::Zero();
  Decision(const PoseCase& pc, const PoseSettings& settings) : selector(settings, pc.w, 0.1) {
    const Observation o = pc.observation();
    h.H = 5;
    fill_horizon(o, Preview::nominal, h);
    h.human.mu = Vec3(0.0052, 0.0047, 0.0021);
    h.human.sigma = Vec3(0.014 * 0.014, 0.025 * 0.025, 0.01 * 0.01).asDiagonal();
    drive = selector.step(o, h, std::numeric_limits<double>::quiet_NaN());
  }
  // The candidate the choice in force came from.
  const PoseCandidate& chosen() const {
    for (const PoseCandidate& c : selector.candidates())
      if (c.index == selector.chosen()) return c;
    FAIL("the chosen index " << selector.chosen() << " is not among the candidates");
    return selector.candidates()[0];
  }
};

PoseSettings pose_settings(PoseScore score) {
  PoseSettings s;
  s.score = score;
  return s;
}

double arm_distance(const RobotState& x, const Vec7& target) { return (target - x.theta.tail<kArm>()).norm(); }

}  // namespace

TEST_CASE("the chosen pose is the best-scoring of all candidates, for either score", "[ua_dare][pose]") {
  // Not merely better than staying: over the seeds, the best candidate is often neither
  // the first nor the last one that beats candidate 0, and never the worst.
  int not_first = 0, not_last = 0, decisions = 0;
  for (int i = 0; i < 20; ++i) {
    const std::uint64_t seed = instance_seed(43, i);
    const PoseCase pc(seed, 0.6);
    for (const PoseScore score : {PoseScore::manipulability, PoseScore::predicted_cost}) {
      INFO("seed " << seed << ", score " << static_cast<int>(score));
      PoseSettings settings = pose_settings(score);
      settings.reach = 0.4;
      const Decision d(pc, settings);
      const auto cands = d.selector.candidates();
      REQUIRE(cands.size() > 8);
      const bool larger = score == PoseScore::manipulability;
      auto better = [&](double a, double b) { return larger ? a > b : a < b; };
      int best = 0, worst = 0, first = -1, last = -1;
      for (int k = 0; k < static_cast<int>(cands.size()); ++k) {
        const PoseCandidate& c = cands[static_cast<std::size_t>(k)];
        if (larger) CHECK(c.score == manipulability(c.jacobian));
        if (better(c.score, cands[static_cast<std::size_t>(best)].score)) best = k;
        if (better(cands[static_cast<std::size_t>(worst)].score, c.score)) worst = k;
        if (k > 0 && better(c.score, cands[0].score)) {
          if (first < 0) first = k;
          last = k;
        }
      }
      CHECK(d.selector.chosen() == cands[static_cast<std::size_t>(best)].index);
      CHECK(d.selector.chosen_score() == cands[static_cast<std::size_t>(best)].score);
      for (const PoseCandidate& c : cands) CHECK_FALSE(better(c.score, d.selector.chosen_score()));
      if (first >= 0) {
        ++decisions;
        not_first += best != first;
        not_last += best != last;
        CHECK(worst != best);
      }
    }
  }
  CHECK(decisions > 20);
  CHECK(not_first > 5);
  CHECK(not_last > 5);
}

TEST_CASE("the null-space drive moves the arm toward the chosen pose, at the rate gain sets", "[ua_dare][pose]") {
  // Manipulability chooses without the effort term, so every gain makes the same choice.
  // The drive alone is applied (no tracking input) for 20 steps of 0.1 s.
  const PoseCase pc(instance_seed(44, 0), 0.6);
  auto run = [&](double gain) {
    PoseSettings settings = pose_settings(PoseScore::manipulability);
    settings.every = 1000;  // one decision, at t = 0
    settings.reach = 0.4;
    settings.gain = gain;
    Decision d(pc, settings);
    REQUIRE(d.selector.chosen() > 0);
    const Vec7 target = d.chosen().state.theta.tail<kArm>();
    std::vector<double> distance = {arm_distance(pc.x, target)};
    RobotState x = pc.x;
    Vec9 u = d.drive;
    for (int t = 1; t <= 20; ++t) {
      x = pc.robot.step(x, u, 0.1);
      distance.push_back(arm_distance(x, target));
      Vec6 s;
      Mat6U J;
      pc.robot.pose_and_jacobian(x, s, J);
      const Observation o{t, 0.1, x, s, J, pc.h, std::span<const Vec3>(pc.history), pc.nominal, pc.e, &pc.robot};
      u = d.selector.step(o, d.h, std::numeric_limits<double>::quiet_NaN());
      CHECK(d.selector.candidates()[0].state.theta == pc.x.theta);  // no new decision
      // The arm rows point at the target: the drive descends |q_target - q|^2 / 2.
      CHECK(u.tail<kArm>().dot(target - x.theta.tail<kArm>()) >= 0.0);
    }
    return distance;
  };
  const std::vector<double> one = run(1.0), three = run(3.0), off = run(0.0);
  REQUIRE(one.front() > 1e-3);
  for (std::size_t t = 1; t < one.size(); ++t) {
    INFO("step " << t);
    CHECK(one[t] < one[t - 1]);
    CHECK(three[t] < three[t - 1]);
    CHECK(three[t] < one[t]);  // a larger gain gets there faster
    CHECK(off[t] == off[0]);   // gain 0: choose, never move
  }
  CHECK(one.back() < 0.5 * one.front());
  CHECK(three.back() < 0.1 * three.front());
  // The drive is linear in the gain for the same choice.
  PoseSettings a = pose_settings(PoseScore::manipulability), b = a;
  b.gain = 2.5;
  const Decision da(pc, a), db(pc, b);
  REQUIRE(da.selector.chosen() == db.selector.chosen());
  CHECK((db.drive - 2.5 * da.drive).norm() <= 1e-12 * db.drive.norm());
}

TEST_CASE("every, candidates, reach and transition each change what they name", "[ua_dare][pose]") {
  const PoseCase pc(instance_seed(45, 0), 0.5);
  SECTION("every: decisions at the multiples of N only") {
    PoseSettings settings = pose_settings(PoseScore::manipulability);
    settings.every = 3;
    settings.reach = 0.4;
    Decision d(pc, settings);
    RobotState x = pc.x;
    Vec9 u = d.drive;
    int decisions = 0;
    for (int t = 1; t <= 10; ++t) {
      INFO("t " << t);
      x = pc.robot.step(x, u + Vec9::Constant(0.02), 0.1);  // a state that moves each step
      Vec6 s;
      Mat6U J;
      pc.robot.pose_and_jacobian(x, s, J);
      const double before = d.selector.chosen_score();
      const Observation o{t, 0.1, x, s, J, pc.h, std::span<const Vec3>(pc.history), pc.nominal, pc.e, &pc.robot};
      u = d.selector.step(o, d.h, std::numeric_limits<double>::quiet_NaN());
      const bool decided = d.selector.candidates()[0].state.theta == x.theta;
      CHECK(decided == (t % 3 == 0));
      if (!decided) CHECK(d.selector.chosen_score() == before);
      decisions += decided;
    }
    CHECK(decisions == 3);
  }
  SECTION("candidates: K design points besides the current configuration, each with its index") {
    for (int K : {1, 5, 16, 64}) {
      INFO("K " << K);
      PoseSettings settings = pose_settings(PoseScore::manipulability);
      settings.candidates = K;
      settings.reach = 0.1;
      const Decision d(pc, settings);
      const auto cands = d.selector.candidates();
      CHECK(static_cast<int>(cands.size()) == K + 1);
      for (std::size_t k = 0; k < cands.size(); ++k) CHECK(cands[k].index == static_cast<int>(k));
    }
  }
  SECTION("reach: the largest displacement, to first order") {
    for (double reach : {0.02, 0.1, 0.3}) {
      INFO("reach " << reach);
      PoseSettings settings = pose_settings(PoseScore::manipulability);
      settings.reach = reach;
      const Decision d(pc, settings);
      double longest = 0.0;
      for (const PoseCandidate& c : d.selector.candidates()) longest = std::max(longest, c.displacement.norm());
      CHECK(longest <= reach * (1 + 2 * reach));
      CHECK(longest >= 0.7 * reach);
    }
    // The radii are uniform in volume (the cube root of the Weyl sequence): of 16 design
    // points 2 lie within half the reach (a radius uniform in length would put 9 there).
    PoseSettings settings = pose_settings(PoseScore::manipulability);
    settings.reach = 0.01;
    const Decision d(pc, settings);
    int inner = 0;
    for (const PoseCandidate& c : d.selector.candidates()) inner += c.index > 0 && c.displacement.norm() < 0.5 * 0.01;
    CHECK(d.selector.candidates().size() == 17);
    CHECK(inner == 2);
  }
  SECTION("transition: a dear move keeps the current pose, a free one takes the cheapest J*") {
    PoseSettings settings = pose_settings(PoseScore::predicted_cost);
    settings.reach = 0.4;
    settings.transition = 0.0;
    const Decision free_move(pc, settings);
    REQUIRE(free_move.selector.chosen() > 0);
    for (const PoseCandidate& c : free_move.selector.candidates())
      CHECK(c.score >= free_move.selector.chosen_score());
    settings.transition = 1e9;
    const Decision dear(pc, settings);
    CHECK(dear.selector.chosen() == 0);
  }
}

// The instantiation for m = 9 (the Fetch) and the bounded-dynamic fallback are two
// compilations of one template: on the same problems they give the same numbers to rounding
// (the fallback's products over m may sum in another order), in both forms of the recursion.
TEST_CASE("the bounded-dynamic fallback gives the fixed instantiation's numbers on the Fetch's shape to 1e-12",
          "[ua_dare][shapes]") {
  using Access = UaDareSolverTestAccess;
  int compared = 0;
  for (int i = 0; i < instance_count(); ++i) {
    const Instance in = random_instance(instance_seed(31, i));
    INFO(describe(in));
    const UaDareSolver fixed(in.w), fallback(in.w, true);
    REQUIRE(fixed.inputs() == 9);
    REQUIRE_FALSE(fixed.fallback());
    REQUIRE(fallback.fallback());
    for (FormChoice choice : {FormChoice::automatic, FormChoice::general, FormChoice::transformed}) {
      Plan a, b;
      CHECK(Access::forced(fixed, in.h, a, choice) == Access::forced(fallback, in.h, b, choice));
      const double scale = std::max({1.0, a.P0.cwiseAbs().maxCoeff(), std::abs(a.c0)});
      CHECK((a.P0 - b.P0).cwiseAbs().maxCoeff() <= 1e-12 * scale);
      CHECK((a.p0 - b.p0).cwiseAbs().maxCoeff() <= 1e-12 * std::max(1.0, a.p0.cwiseAbs().maxCoeff()));
      CHECK(std::abs(a.cost - b.cost) <= 1e-12 * std::max(1.0, std::abs(a.cost)));
      double u_scale = 1.0;
      for (int k = 0; k < in.h.H; ++k) u_scale = std::max(u_scale, a.u[static_cast<std::size_t>(k)].cwiseAbs().maxCoeff());
      for (int k = 0; k < in.h.H; ++k) {
        const auto K = static_cast<std::size_t>(k);
        REQUIRE(b.u[K].size() == 9);
        CHECK((a.u[K] - b.u[K]).cwiseAbs().maxCoeff() <= 1e-12 * u_scale);
      }
      ++compared;
    }
  }
  CHECK(compared == 3 * instance_count());
}

// A robot with fewer inputs than the task's 6 dimensions (a 5-joint fixed arm): B is rank
// deficient, the general form runs, and the plan has m = 5 inputs that reduce the cost
// against doing nothing; the fixed instantiations of 6 and 7 inputs match the fallback.
TEST_CASE("the solver sizes itself from R: 5, 6, 7, 10 and 13 inputs, each against the fallback", "[ua_dare][shapes]") {
  for (int m : {5, 6, 7, 10, 13}) {
    CAPTURE(m);
    Random r(instance_seed(37, m));
    Weights w;
    w.Q = 1e3 * Mat6::Identity();
    w.R = MatU::Identity(m, m);
    Horizon h;
    h.H = 5;
    h.B = Mat6U::Zero(6, m);
    for (int c = 0; c < m; ++c)
      for (int row = 0; row < 6; ++row) h.B(row, c) = 0.1 * (2 * r.uniform() - 1);
    for (int k = 0; k <= h.H; ++k) h.ref[static_cast<std::size_t>(k)] = 0.01 * k * Vec6::Ones();
    h.e0 = 0.05 * Vec6::Ones();
    const UaDareSolver fixed(w), fallback(w, true);
    Plan a, b, textbook;
    fixed.solve(h, a);
    fallback.solve(h, b);
    solve_textbook(w, h, textbook);
    REQUIRE(a.u[0].size() == m);
    CHECK((a.u[0] - b.u[0]).cwiseAbs().maxCoeff() <= 1e-12 * a.u[0].cwiseAbs().maxCoeff());
    CHECK(std::abs(a.cost - b.cost) <= 1e-12 * a.cost);
    CHECK(std::abs(a.cost - textbook.cost) <= 1e-9 * a.cost);
    CHECK((a.u[0] - textbook.u[0]).cwiseAbs().maxCoeff() <= 1e-9 * textbook.u[0].cwiseAbs().maxCoeff());
  }
}
