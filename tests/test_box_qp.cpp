// The constrained ua-MPC solver (box_qp) against independent truths: the ua-DARE where no
// constraint binds, the KKT conditions and a dense equality-constrained KKT solve on the
// found active set (both in long double, from a Hessian built term by term), and cvxopt's
// interior-point QP solver run on the raw problem data (tests/support/qp_reference.py).
// Instances are random (seeded) or built from the Fetch Jacobian; a failure prints the seed.
//
// UAMPC_TEST_SEED and UAMPC_TEST_INSTANCES override the base seed and the count.
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <catch2/catch.hpp>

#include "randomizer.hpp"
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "error.hpp"
#include "fetch_sizes.hpp"
#include "robot/robot.hpp"
#include "solvers/box_qp.hpp"
#include "solvers/ua_dare.hpp"
#include "world/random.hpp"

#include "alloc_counter.hpp"  // heap allocations counted (this executable's one copy)

namespace {

using namespace uampc;
using LD = long double;
using MatL = Eigen::Matrix<LD, Eigen::Dynamic, Eigen::Dynamic>;
using VecL = Eigen::Matrix<LD, Eigen::Dynamic, 1>;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;

using uampc::testing::env_or;
using uampc::testing::instance_count;
using uampc::testing::Random;
std::uint64_t base_seed() { return env_or("UAMPC_TEST_SEED", 20251216); }
std::uint64_t instance_seed(std::uint64_t test, int i) {
  return derive_seed(base_seed(), test, static_cast<std::uint64_t>(i));
}


// The test's own wrap to (-pi, pi], by another route than the solver's.
double wrap(double a) { return uampc::testing::independent_wrap(a); }
Vec6 independent_mean_step(const Horizon& h, int k) {
  const auto i = static_cast<std::size_t>(k);
  Vec6 d = h.ref[i] - h.ref[i + 1];
  for (int j = 3; j < 6; ++j) d(j) = wrap(d(j));
  d.head<3>() -= h.human.mu;
  return d;
}

struct Instance {
  std::uint64_t seed = 0;
  Weights w;
  Horizon h;
  InputLimits in;
  PositionLimits pos;
  std::string kind;
};
std::string describe(const Instance& in) {
  std::ostringstream s;
  s << "seed " << in.seed << " (" << in.kind << ", H = " << in.h.H << ")";
  return s.str();
}

const Robot& fetch() {
  static const Robot robot = [] {
    RobotSpec spec;
    spec.urdf = UAMPC_SOURCE_DIR "/data/fetch.urdf";
    return Robot::load(spec);
  }();
  return robot;
}

// Weights, B, reference, belief and e0; no limits yet. Fetch instances take B = tau J at a
// random configuration within the joint limits and the paper's weights.
Instance random_problem(std::uint64_t seed, bool use_fetch, int max_H = 8) {
  Random r(seed);
  Instance in;
  in.seed = seed;
  in.h.H = r.integer(1, max_H);
  if (use_fetch) {
    RobotState x;
    x.theta(0) = r.uniform(-kPi, kPi);
    for (int j = 0; j < kArm; ++j) {
      const JointInfo& ji = fetch().joints()[static_cast<std::size_t>(j)];
      x.theta(j + 1) = ji.continuous ? r.uniform(-kPi, kPi) : r.uniform(ji.lower, ji.upper);
    }
    Vec6 s;
    Mat6U J;
    fetch().pose_and_jacobian(x, s, J);
    in.h.B = 0.1 * J;
    in.w.Q = (r.uniform() < 0.5 ? 5000.0 : 10000.0) * Mat6::Identity();
    in.w.R = Mat9::Identity();
    in.pos.position.segment<7>(2) = x.theta.tail<7>();
    in.kind = "Fetch";
  } else {
    const Mat6 V = r.orthogonal<6>();
    Vec6 lam;
    for (int i = 0; i < 6; ++i) lam(i) = r.log_uniform(0, 4);
    in.w.Q = V * lam.asDiagonal() * V.transpose();
    in.w.Q = (0.5 * (in.w.Q + in.w.Q.transpose())).eval();
    Vec9 rho;
    for (int i = 0; i < 9; ++i) rho(i) = r.log_uniform(-1.5, 1.5);
    if (r.uniform() < 0.5) {
      in.w.R = rho.asDiagonal();
    } else {
      const Mat9 U = r.orthogonal<9>();
      in.w.R = U * rho.asDiagonal() * U.transpose();
      in.w.R = (0.5 * (in.w.R + in.w.R.transpose())).eval();
    }
    in.h.B = 0.1 * r.gaussian<6, 9>();
    for (int i = 0; i < 9; ++i) in.pos.position(i) = r.uniform(-1.0, 1.0);
    in.kind = "random";
  }
  in.h.ref[0] = 0.05 * r.gaussian<6, 1>();
  for (int k = 1; k <= in.h.H; ++k) {
    in.h.ref[static_cast<std::size_t>(k)] =
        in.h.ref[static_cast<std::size_t>(k - 1)] + 0.02 * r.gaussian<6, 1>();
  }
  in.h.human.mu = 0.005 * r.gaussian<3, 1>();
  const Mat3 S = 0.02 * r.gaussian<3, 3>();
  in.h.human.sigma = S * S.transpose();
  in.h.e0 = 0.05 * r.gaussian<6, 1>();
  return in;
}

// Limits that bind: per input, with some probability, velocity bounds at a fraction of the
// unconstrained plan's extremes, and position bounds a fraction of the way to where the
// unconstrained plan takes the joint. Zero stays strictly inside every range, so the
// problem is feasible.
void tight_limits(Instance& in, Random& r) {
  const UaDareSolver dare(in.w);
  Plan plan;
  dare.solve(in.h, plan);
  const int H = in.h.H;
  for (int i = 0; i < 9; ++i) {
    double umax = 0.0, umin = 0.0, smax = 0.0, smin = 0.0, s = 0.0;
    for (int k = 0; k < H; ++k) {
      const double u = plan.u[static_cast<std::size_t>(k)](i);
      umax = std::max(umax, u);
      umin = std::min(umin, u);
      s += in.pos.tau * u;
      smax = std::max(smax, s);
      smin = std::min(smin, s);
    }
    const double scale = std::max({umax, -umin, 1e-6});
    if (r.uniform() < 0.6) {
      in.in.upper(i) = std::max(r.uniform(0.2, 1.1) * umax, 0.05 * scale);
      in.in.lower(i) = std::min(r.uniform(0.2, 1.1) * umin, -0.05 * scale);
    }
    if (r.uniform() < 0.4) {
      const double p = in.pos.position(i);
      in.pos.limited[static_cast<std::size_t>(i)] = true;
      in.pos.upper(i) = p + std::max(r.uniform(0.1, 1.1) * smax, 0.01 * in.pos.tau * scale);
      in.pos.lower(i) = p + std::min(r.uniform(0.1, 1.1) * smin, -0.01 * in.pos.tau * scale);
    }
  }
}

// Loose limits: every bound present and well outside the unconstrained plan.
void loose_limits(Instance& in) {
  const UaDareSolver dare(in.w);
  Plan plan;
  dare.solve(in.h, plan);
  for (int i = 0; i < 9; ++i) {
    double umax = 0.0, s = 0.0, smax = 0.0;
    for (int k = 0; k < in.h.H; ++k) {
      const double u = plan.u[static_cast<std::size_t>(k)](i);
      umax = std::max(umax, std::abs(u));
      s += in.pos.tau * u;
      smax = std::max(smax, std::abs(s));
    }
    in.in.upper(i) = 2.0 * umax + 1e-3;
    in.in.lower(i) = -2.0 * umax - 1e-3;
    in.pos.limited[static_cast<std::size_t>(i)] = true;
    in.pos.upper(i) = in.pos.position(i) + 2.0 * smax + 1e-3;
    in.pos.lower(i) = in.pos.position(i) - 2.0 * smax - 1e-3;
  }
}

Instance constrained_instance(std::uint64_t seed, bool use_fetch) {
  Instance in = random_problem(seed, use_fetch);
  Random r(derive_seed(seed, 7));
  tight_limits(in, r);
  return in;
}

// The dense problem in long double: J(U) = U'G U + 2 g'U + c + sum_k k Tr(Sigma D'Q D),
// built term by term from e(k) = a(k) + Gamma_k U, and the constraints as rows n'U >= b.
struct Dense {
  int n = 0;
  MatL G;
  VecL g;
  LD c = 0;
  LD sigma_constant = 0;
  struct Row {
    QpConstraint::Kind kind;
    int input, step;
    VecL normal;
    LD b;
  };
  std::vector<Row> rows;
  LD cost(const VecL& U) const { return U.dot(G * U) + 2 * g.dot(U) + c + sigma_constant; }
};

Dense dense_problem(const Instance& in) {
  const int H = in.h.H;
  Dense d;
  d.n = 9 * H;
  d.G = MatL::Zero(d.n, d.n);
  d.g = VecL::Zero(d.n);
  const Eigen::Matrix<LD, 6, 9> B = in.h.B.cast<LD>();
  const Eigen::Matrix<LD, 6, 6> Q = in.w.Q.cast<LD>();
  Eigen::Matrix<LD, 6, 1> a = in.h.e0.cast<LD>();
  d.c = a.dot(Q * a);
  const LD trq = (in.h.human.sigma.cast<LD>().cwiseProduct(Q.topLeftCorner<3, 3>())).sum();
  for (int k = 1; k <= H; ++k) {
    a += independent_mean_step(in.h, k - 1).cast<LD>();
    MatL Gam = MatL::Zero(6, d.n);
    for (int j = 0; j < k; ++j) Gam.block(0, 9 * j, 6, 9) = B;
    d.G += Gam.transpose() * Q * Gam;
    d.g += Gam.transpose() * (Q * a);
    d.c += a.dot(Q * a);
    d.sigma_constant += k * trq;
  }
  for (int k = 0; k < H; ++k) d.G.block(9 * k, 9 * k, 9, 9) += in.w.R.cast<LD>();
  using K = QpConstraint::Kind;
  for (int i = 0; i < 9; ++i) {
    for (int k = 0; k < H; ++k) {
      VecL e = VecL::Zero(d.n);
      e(9 * k + i) = 1;
      if (in.in.lower(i) > -kInf) d.rows.push_back({K::input_lower, i, k, e, in.in.lower(i)});
      if (in.in.upper(i) < kInf)
        d.rows.push_back({K::input_upper, i, k, -e, -static_cast<LD>(in.in.upper(i))});
    }
    if (!in.pos.limited[static_cast<std::size_t>(i)]) continue;
    for (int k = 1; k <= H; ++k) {
      VecL s = VecL::Zero(d.n);
      for (int m = 0; m < k; ++m) s(9 * m + i) = in.pos.tau;
      const LD p = in.pos.position(i);
      d.rows.push_back({K::position_lower, i, k, s, in.pos.lower(i) - p});
      d.rows.push_back({K::position_upper, i, k, -s, p - in.pos.upper(i)});
    }
  }
  return d;
}

VecL stacked(const Plan& plan) {
  VecL U(9 * plan.H);
  for (int k = 0; k < plan.H; ++k)
    U.segment<9>(9 * k) = plan.u[static_cast<std::size_t>(k)].cast<LD>();
  return U;
}

double max_abs(const VecL& v) {
  return v.size() ? static_cast<double>(v.cwiseAbs().maxCoeff()) : 0.0;
}

// Worst figures over a test, printed at the end so the stated tolerances can be judged.
struct Worst {
  double stationarity = 0, feasibility = 0, complementarity = 0, dense_u = 0, dense_cost = 0,
         multiplier = 0;
};

// KKT conditions in long double and the dense equality-constrained solve on the active set.
void check_kkt_and_dense(const Instance& in, const Plan& plan, const QpStats& stats,
                         std::span<const QpConstraint> active, Worst& worst) {
  INFO(describe(in) << ", " << stats.active << " active, " << stats.iterations << " steps");
  const Dense d = dense_problem(in);
  const VecL U = stacked(plan);
  // Stationarity: grad J = 2 (G U + g) = sum_j mu_j n_j
  VecL grad = 2 * (d.G * U + d.g);
  const LD scale =
      2 * ((d.G.cwiseAbs() * U.cwiseAbs()).cwiseMax(d.g.cwiseAbs())).maxCoeff() + 1e-300L;
  MatL NA(d.n, static_cast<Eigen::Index>(active.size()));
  VecL bA(static_cast<Eigen::Index>(active.size())), muA(NA.cols());
  for (std::size_t j = 0; j < active.size(); ++j) {
    const auto& c = active[j];
    bool found = false;
    for (const auto& row : d.rows) {
      if (row.kind == c.kind && row.input == c.input && row.step == c.step) {
        NA.col(static_cast<Eigen::Index>(j)) = row.normal;
        bA(static_cast<Eigen::Index>(j)) = row.b;
        found = true;
      }
    }
    REQUIRE(found);
    muA(static_cast<Eigen::Index>(j)) = c.multiplier;
    CHECK(c.multiplier >= 0.0);  // dual feasibility
  }
  const double stat = max_abs(grad - NA * muA) / static_cast<double>(scale);
  worst.stationarity = std::max(worst.stationarity, stat);
  CHECK(stat < 1e-10);
  // Primal feasibility and complementarity, each slack relative to |b| + |n|_1 max|U|.
  double feas = 0.0, comp = 0.0;
  const LD umax = U.cwiseAbs().maxCoeff();
  for (const auto& row : d.rows) {
    const LD s = row.normal.dot(U) - row.b;
    const LD sc = std::abs(row.b) + row.normal.cwiseAbs().sum() * umax + 1e-300L;
    feas = std::max(feas, static_cast<double>(-s / sc));
    for (const auto& c : active) {
      if (row.kind == c.kind && row.input == c.input && row.step == c.step) {
        comp = std::max(comp, static_cast<double>(std::abs(s) / sc));
      }
    }
  }
  worst.feasibility = std::max(worst.feasibility, feas);
  worst.complementarity = std::max(worst.complementarity, comp);
  CHECK(feas < 2e-12);
  CHECK(comp < 1e-10);
  // Dense KKT on the active set: [G N; N' 0] [U; -lambda] = [-g; b], lambda = mu / 2.
  const Eigen::Index m = NA.cols();
  MatL K = MatL::Zero(d.n + m, d.n + m);
  K.topLeftCorner(d.n, d.n) = d.G;
  K.topRightCorner(d.n, m) = NA;
  K.bottomLeftCorner(m, d.n) = NA.transpose();
  VecL rhs(d.n + m);
  rhs.head(d.n) = -d.g;
  rhs.tail(m) = bA;
  const VecL sol = K.fullPivLu().solve(rhs);
  const VecL Ud = sol.head(d.n);
  const double du = max_abs(U - Ud) / std::max(1e-12, max_abs(Ud));
  const LD cd = d.cost(Ud);
  const double dc = static_cast<double>(std::abs(cd - static_cast<LD>(plan.cost)) / std::abs(cd));
  const double dm = m ? max_abs(-2 * sol.tail(m) - muA) / std::max(1e-12, max_abs(muA)) : 0.0;
  worst.dense_u = std::max(worst.dense_u, du);
  worst.dense_cost = std::max(worst.dense_cost, dc);
  worst.multiplier = std::max(worst.multiplier, dm);
  CHECK(du < 1e-6);
  CHECK(dc < 1e-8);
  CHECK(dm < 1e-6);
}

void print_worst(const char* what, const Worst& w) {
  std::printf(
      "%s: worst stationarity %.2e, infeasibility %.2e, complementarity %.2e, dense u %.2e, "
      "dense cost %.2e, multipliers %.2e\n",
      what, w.stationarity, w.feasibility, w.complementarity, w.dense_u, w.dense_cost,
      w.multiplier);
}

bool same_bits(const Plan& a, const Plan& b) {
  if (a.H != b.H) return false;
  for (int k = 0; k < a.H; ++k) {
    const auto K = static_cast<std::size_t>(k);
    for (int i = 0; i < 9; ++i) {
      if (std::memcmp(&a.u[K](i), &b.u[K](i), sizeof(double)) != 0) return false;
    }
  }
  return true;
}

TEST_CASE("no constraint binding: the ua-DARE's plan, bit for bit", "[box_qp]") {
  const int count = instance_count();
  int loose_checked = 0;
  for (int i = 0; i < count; ++i) {
    const bool use_fetch = i % 2 == 1;
    Instance in = random_problem(instance_seed(1, i), use_fetch);
    INFO(describe(in));
    const UaDareSolver dare(in.w);
    BoxQpSolver qp(in.w);
    Plan ref, plan;
    dare.solve(in.h, ref);
    // No limits at all.
    const QpStats s0 = qp.solve(in.h, InputLimits{}, PositionLimits{}, plan);
    CHECK_FALSE(s0.constrained);
    CHECK(s0.active == 0);
    CHECK(same_bits(plan, ref));
    // Every limit present but loose.
    loose_limits(in);
    validate_limits(in.in, in.pos, in.h.H);
    const QpStats s1 = qp.solve(in.h, in.in, in.pos, plan);
    CHECK_FALSE(s1.constrained);
    CHECK(same_bits(plan, ref));
    double num = 0.0, den = 0.0;
    for (int k = 0; k < in.h.H; ++k) {
      num +=
          (plan.u[static_cast<std::size_t>(k)] - ref.u[static_cast<std::size_t>(k)]).squaredNorm();
      den += ref.u[static_cast<std::size_t>(k)].squaredNorm();
    }
    CHECK(std::sqrt(num) <= 1e-10 * std::sqrt(den));
    ++loose_checked;
  }
  CHECK(loose_checked == count);
}

TEST_CASE(
    "the cost is the open-loop expected cost: the ua-DARE's J* with the open-loop Sigma constant",
    "[box_qp]") {
  for (int i = 0; i < 200; ++i) {
    const Instance in = random_problem(instance_seed(2, i), i % 2 == 1);
    INFO(describe(in));
    const UaDareSolver dare(in.w);
    BoxQpSolver qp(in.w);
    Plan ref, plan;
    RiccatiTrace trace;
    dare.solve(in.h, ref, &trace);
    const QpStats s = qp.solve(in.h, InputLimits{}, PositionLimits{}, plan);
    // J*(e0) = mean cost + sum_k Tr(Sigma D'P(k+1) D) (feedback); the plan's open-loop
    // expected cost replaces that constant by sum_k k Tr(Sigma D'Q D).
    double feedback = 0.0;
    for (int k = 0; k < in.h.H; ++k) {
      feedback += in.h.human.sigma
                      .cwiseProduct(trace.P[static_cast<std::size_t>(k + 1)].topLeftCorner<3, 3>())
                      .sum();
    }
    const double open_loop = 0.5 * in.h.H * (in.h.H + 1) *
                             in.h.human.sigma.cwiseProduct(in.w.Q.topLeftCorner<3, 3>()).sum();
    CHECK(s.sigma_constant == Approx(open_loop).epsilon(1e-14));
    CHECK(open_loop >= feedback * (1 - 1e-12));
    CHECK(plan.cost == Approx(ref.cost - feedback + open_loop).epsilon(1e-9));
    const Dense d = dense_problem(in);
    CHECK(static_cast<double>(d.cost(stacked(plan))) == Approx(plan.cost).epsilon(1e-10));
  }
}

TEST_CASE("active constraints: KKT in long double and the dense solve on the active set",
          "[box_qp][kkt]") {
  const int count = instance_count();
  Worst worst;
  int with_active = 0, with_drops = 0, max_active = 0;
  for (int i = 0; i < count; ++i) {
    const Instance in = constrained_instance(instance_seed(3, i), i % 4 == 3);
    validate_limits(in.in, in.pos, in.h.H);
    BoxQpSolver qp(in.w);
    Plan plan;
    const QpStats s = qp.solve(in.h, in.in, in.pos, plan);
    if (s.active > 0) ++with_active;
    if (s.dropped > 0) ++with_drops;
    max_active = std::max(max_active, s.active);
    check_kkt_and_dense(in, plan, s, qp.active_constraints(), worst);
    CHECK(s.kkt_residual < 1e-10);
  }
  print_worst("active constraints", worst);
  std::printf("  %d of %d instances with active constraints, at most %d active, %d with drops\n",
              with_active, count, max_active, with_drops);
  CHECK(with_active >= count * 3 / 4);
  CHECK(with_drops > 0);  // the partial step is exercised
}

TEST_CASE(
    "Fetch limits: the URDF's joint ranges and speeds, wheels at +-1 m/s, joints near their limits",
    "[box_qp][kkt]") {
  const int count = std::max(100, instance_count() / 4);
  Worst worst;
  int with_active = 0;
  for (int i = 0; i < count; ++i) {
    Instance in = random_problem(instance_seed(8, i), true);
    Random r(derive_seed(in.seed, 9));
    // The reference runs away fast, so that the speed limits (scaled down) and the ranges bind.
    for (int k = 1; k <= in.h.H; ++k) {
      in.h.ref[static_cast<std::size_t>(k)] = in.h.ref[0] + 0.05 * k * Vec6::Unit(r.integer(0, 2));
    }
    const double speed_scale = r.uniform(0.05, 1.0);
    in.in.lower.head<2>().setConstant(-1.0 * speed_scale);
    in.in.upper.head<2>().setConstant(1.0 * speed_scale);
    for (int j = 0; j < kArm; ++j) {
      const JointInfo& ji = fetch().joints()[static_cast<std::size_t>(j)];
      in.in.lower(2 + j) = -ji.max_velocity * speed_scale;
      in.in.upper(2 + j) = ji.max_velocity * speed_scale;
      if (ji.continuous) continue;
      in.pos.limited[static_cast<std::size_t>(2 + j)] = true;
      in.pos.lower(2 + j) = ji.lower;
      in.pos.upper(2 + j) = ji.upper;
      // within a few steps of a limit, on either side of the range
      const double reach = in.pos.tau * ji.max_velocity * speed_scale * r.uniform(0.0, 3.0);
      in.pos.position(2 + j) = r.uniform() < 0.5 ? ji.lower + reach : ji.upper - reach;
    }
    INFO(describe(in));
    validate_limits(in.in, in.pos, in.h.H);
    BoxQpSolver qp(in.w);
    Plan plan;
    const QpStats s = qp.solve(in.h, in.in, in.pos, plan);
    if (s.active > 0) ++with_active;
    check_kkt_and_dense(in, plan, s, qp.active_constraints(), worst);
  }
  print_worst("Fetch limits", worst);
  CHECK(with_active >= count / 2);
}

TEST_CASE("degenerate active sets: a position limit met exactly by the velocity bounds",
          "[box_qp][kkt]") {
  // With u_i(k) <= upper for every k and lo <= p + tau sum u_i <= p + tau H upper = hi, the
  // normal of the last position bound is a combination of the velocity bounds' normals: the
  // dual step has to handle a dependent constraint.
  Worst worst;
  int dependent = 0, dependent_steps = 0;
  for (int i = 0; i < 200; ++i) {
    Instance in = random_problem(instance_seed(9, i), i % 2 == 1);
    Random r(derive_seed(in.seed, 3));
    const UaDareSolver dare(in.w);
    Plan ref;
    dare.solve(in.h, ref);
    const int input = r.integer(0, 8);
    double umax = -kInf;
    for (int k = 0; k < in.h.H; ++k)
      umax = std::max(umax, ref.u[static_cast<std::size_t>(k)](input));
    if (!(umax > 1e-6)) continue;
    const double upper = 0.5 * umax;
    in.in.upper(input) = upper;
    in.in.lower(input) = -10.0 * umax;
    in.pos.limited[static_cast<std::size_t>(input)] = true;
    in.pos.upper(input) = in.pos.position(input) + in.pos.tau * in.h.H * upper;
    in.pos.lower(input) = in.pos.position(input) - 1.0;
    INFO(describe(in));
    BoxQpSolver qp(in.w);
    Plan plan;
    const QpStats s = qp.solve(in.h, in.in, in.pos, plan);
    bool all_upper = true;
    for (int k = 0; k < in.h.H; ++k)
      all_upper = all_upper && plan.u[static_cast<std::size_t>(k)](input) >= upper * (1 - 1e-9);
    if (all_upper) ++dependent;
    dependent_steps += s.dependent;
    check_kkt_and_dense(in, plan, s, qp.active_constraints(), worst);
  }
  print_worst("degenerate", worst);
  std::printf(
      "  %d instances with every velocity bound of the input at its upper limit, %d dependent "
      "steps\n",
      dependent, dependent_steps);
  CHECK(dependent > 0);

  // H = 2, both inputs above 3 U: the position bound tau (u0 + u1) <= 2.5 tau U is the most
  // violated and enters first, then u(0) <= U; u(1) <= U is then a combination of those
  // two, and the dual step must drop the position bound (the optimum is u0 = u1 = U).
  int forced = 0;
  for (int i = 0; i < 400 && forced < 20; ++i) {
    Instance in = random_problem(instance_seed(11, i), i % 2 == 1);
    in.h.H = 2;
    const UaDareSolver dare(in.w);
    Plan ref;
    dare.solve(in.h, ref);
    int input = -1;
    for (int j = 0; j < 9 && input < 0; ++j) {
      const double a = ref.u[0](j), b = ref.u[1](j);
      if (a > 0 && b > 0 && std::max(a, b) < 1.3 * std::min(a, b)) input = j;
    }
    if (input < 0) continue;
    const double U = std::min(ref.u[0](input), ref.u[1](input)) / 3.0;
    in.in.upper(input) = U;
    in.pos.limited[static_cast<std::size_t>(input)] = true;
    in.pos.upper(input) = in.pos.position(input) + 2.5 * in.pos.tau * U;
    in.pos.lower(input) = in.pos.position(input) - 1.0;
    INFO(describe(in) << ", input " << input);
    BoxQpSolver qp(in.w);
    Plan plan;
    const QpStats s = qp.solve(in.h, in.in, in.pos, plan);
    if (s.dependent > 0) ++forced;
    check_kkt_and_dense(in, plan, s, qp.active_constraints(), worst);
  }
  print_worst("dependent steps", worst);
  std::printf("  %d instances took a dependent step\n", forced);
  CHECK(forced > 0);
}

TEST_CASE("long horizons up to kMaxHorizon: KKT in long double", "[box_qp][kkt]") {
  Worst worst;
  for (int H : {12, 24, kMaxHorizon}) {
    for (int i = 0; i < 3; ++i) {
      Instance in = random_problem(instance_seed(10, 10 * H + i), i == 2);
      in.h.H = H;
      Random r(derive_seed(in.seed, 4));
      for (int k = 1; k <= H; ++k) {
        in.h.ref[static_cast<std::size_t>(k)] =
            in.h.ref[static_cast<std::size_t>(k - 1)] + 0.02 * r.gaussian<6, 1>();
      }
      tight_limits(in, r);
      BoxQpSolver qp(in.w);
      Plan plan;
      const QpStats s = qp.solve(in.h, in.in, in.pos, plan);
      CHECK(s.active > 0);
      check_kkt_and_dense(in, plan, s, qp.active_constraints(), worst);
    }
  }
  print_worst("long horizons", worst);
}

TEST_CASE("agrees with cvxopt on the raw problem data", "[box_qp][cvxopt]") {
  const char* python = "/usr/bin/python3";
  const std::string script = UAMPC_SOURCE_DIR "/tests/support/qp_reference.py";
  if (std::system("/usr/bin/python3 -c 'import cvxopt' >/dev/null 2>&1") != 0) {
    FAIL(
        "python3-cvxopt is not importable by /usr/bin/python3: install it (scripts/setup.sh lists "
        "it)");
  }
  const int count = std::max(200, instance_count() / 4);
  std::vector<Instance> inst;
  for (int i = 0; i < count; ++i)
    inst.push_back(constrained_instance(instance_seed(4, i), i % 3 == 2));
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::filesystem::path file = dir / ("uampc_box_qp_" + std::to_string(::getpid()) + ".txt");
  const std::filesystem::path result =
      dir / ("uampc_box_qp_" + std::to_string(::getpid()) + ".out");
  {
    std::ofstream f(file);
    f.precision(17);
    f << inst.size() << "\n";
    auto put = [&](double v) {
      if (std::isinf(v))
        f << (v > 0 ? "inf" : "-inf") << ' ';
      else
        f << v << ' ';
    };
    for (const auto& in : inst) {
      f << in.h.H << ' ';
      put(in.pos.tau);
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < 9; ++c) put(in.h.B(r, c));
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < 6; ++c) put(in.w.Q(r, c));
      for (int r = 0; r < 9; ++r)
        for (int c = 0; c < 9; ++c) put(in.w.R(r, c));
      for (int r = 0; r < 6; ++r) put(in.h.e0(r));
      for (int k = 0; k < in.h.H; ++k) {
        const Vec6 d = independent_mean_step(in.h, k);
        for (int r = 0; r < 6; ++r) put(d(r));
      }
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) put(in.h.human.sigma(r, c));
      for (int i = 0; i < 9; ++i) put(in.in.lower(i));
      for (int i = 0; i < 9; ++i) put(in.in.upper(i));
      for (int i = 0; i < 9; ++i) put(in.pos.limited[static_cast<std::size_t>(i)] ? 1.0 : 0.0);
      for (int i = 0; i < 9; ++i) put(in.pos.position(i));
      for (int i = 0; i < 9; ++i) put(in.pos.lower(i));
      for (int i = 0; i < 9; ++i) put(in.pos.upper(i));
      f << "\n";
    }
  }
  const std::string cmd =
      std::string(python) + " " + script + " " + file.string() + " > " + result.string();
  const int rc = std::system(cmd.c_str());
  std::filesystem::remove(file);
  REQUIRE(rc == 0);
  std::ifstream r(result);
  double worst_u = 0.0, worst_raw = 0.0, worst_cost = 0.0;
  int optimal = 0, polished = 0;
  for (const auto& in : inst) {
    INFO(describe(in));
    std::string status;
    REQUIRE(static_cast<bool>(r >> status));
    VecL Uraw(9 * in.h.H), Uc(9 * in.h.H);
    for (VecL* v : {&Uraw, &Uc}) {
      for (Eigen::Index j = 0; j < v->size(); ++j) {
        double x;
        r >> x;
        (*v)(j) = x;
      }
    }
    double cost_c;
    REQUIRE(static_cast<bool>(r >> cost_c));
    if (status.starts_with("optimal")) ++optimal;
    if (status == "optimal+polished") ++polished;
    BoxQpSolver qp(in.w);
    Plan plan;
    qp.solve(in.h, in.in, in.pos, plan);
    const VecL U = stacked(plan);
    const double du = max_abs(U - Uc) / std::max(1e-12, max_abs(Uc));
    const double draw = max_abs(U - Uraw) / std::max(1e-12, max_abs(Uraw));
    const double dc = std::abs(plan.cost - cost_c) / std::abs(cost_c);
    worst_u = std::max(worst_u, du);
    worst_raw = std::max(worst_raw, draw);
    worst_cost = std::max(worst_cost, dc);
    INFO("cvxopt status " << status);
    CHECK(du < 1e-6);
    CHECK(dc < 1e-8);
    // The interior point itself, before polishing, stops at its tolerance.
    CHECK(draw < 1e-4);
  }
  std::filesystem::remove(result);
  std::printf(
      "cvxopt: %zu instances (%d optimal, %d polished on cvxopt's active set), worst u %.2e (raw "
      "interior "
      "point %.2e), worst cost %.2e\n",
      inst.size(), optimal, polished, worst_u, worst_raw, worst_cost);
  CHECK(optimal >= static_cast<int>(inst.size()) * 9 / 10);
  CHECK(polished >= static_cast<int>(inst.size()) * 9 / 10);
}

TEST_CASE("the control does not depend on Sigma, only the cost does", "[box_qp]") {
  for (int i = 0; i < 300; ++i) {
    Instance in = constrained_instance(instance_seed(5, i), i % 2 == 1);
    INFO(describe(in));
    BoxQpSolver qp(in.w);
    Plan with, without;
    const QpStats s1 = qp.solve(in.h, in.in, in.pos, with);
    const Mat3 sigma = in.h.human.sigma;
    in.h.human.sigma.setZero();
    const QpStats s0 = qp.solve(in.h, in.in, in.pos, without);
    CHECK(same_bits(with, without));
    CHECK(s0.sigma_constant == 0.0);
    const double constant =
        0.5 * in.h.H * (in.h.H + 1) * sigma.cwiseProduct(in.w.Q.topLeftCorner<3, 3>()).sum();
    CHECK(with.cost - without.cost == Approx(constant).epsilon(1e-9));
    CHECK(s1.sigma_constant == Approx(constant).epsilon(1e-14));
  }
}

TEST_CASE("a constrained solve does not allocate once the horizon has been seen", "[box_qp]") {
  Instance in = constrained_instance(instance_seed(6, 0), false);
  in.h.H = 8;
  Random r(5);
  tight_limits(in, r);
  BoxQpSolver qp(in.w);
  Plan plan;
  const QpStats first = qp.solve(in.h, in.in, in.pos, plan);
  REQUIRE(first.active > 0);
  uampc::testing::AllocationCounter counter;
  for (int i = 0; i < 20; ++i) qp.solve(in.h, in.in, in.pos, plan);
  CHECK(counter.stop() == 0);
}

std::string usage_message(const InputLimits& in, const PositionLimits& pos, int H = 1) {
  try {
    validate_limits(in, pos, H);
  } catch (const Error& e) {
    CHECK(e.kind() == Error::Kind::usage);
    return e.what();
  }
  return "(no error)";
}

TEST_CASE("infeasible or ill-posed limits throw with a message naming the input",
          "[box_qp][validation]") {
  InputLimits in;
  PositionLimits pos;
  CHECK(usage_message(in, pos) == "(no error)");
  {
    InputLimits a = in;
    a.lower(3) = 0.5;
    a.upper(3) = 0.2;
    CHECK(usage_message(a, pos) == "input 3: velocity lower bound 0.5 exceeds the upper bound 0.2");
  }
  {
    InputLimits a = in;
    a.lower(4) = 0.25;
    a.upper(4) = 0.25;
    CHECK(usage_message(a, pos) ==
          "input 4: velocity range [0.25, 0.25] has zero width; lower must be < upper");
  }
  {
    InputLimits a = in;
    a.lower(0) = std::nan("");
    CHECK(usage_message(a, pos) ==
          "input 0: velocity bounds must be numbers or +-infinity, got [nan, inf]");
  }
  {
    InputLimits a = in;
    a.lower(1) = kInf;
    CHECK(usage_message(a, pos).starts_with("input 1: velocity range [inf, inf] is empty"));
  }
  {
    PositionLimits p = pos;
    p.tau = 0.0;
    CHECK(usage_message(in, p) == "limits: tau must be a finite number > 0, got 0");
  }
  {
    PositionLimits p = pos;
    p.limited[5] = true;
    p.lower(5) = 1.0;
    p.upper(5) = -1.0;
    CHECK(usage_message(in, p) == "input 5: position lower limit 1 exceeds the upper limit -1");
    p.upper(5) = 1.0;
    CHECK(usage_message(in, p) ==
          "input 5: position range [1, 1] has zero width; lower must be < upper");
  }
  {
    InputLimits a = in;
    a.lower(6) = -1.0;
    a.upper(6) = 1.0;
    PositionLimits p = pos;
    p.limited[6] = true;
    p.lower(6) = -0.5;
    p.upper(6) = 0.5;
    p.position(6) = 0.75;  // one step of 0.1 s at -1 rad/s reaches 0.65 > 0.5
    CHECK(usage_message(a, p) ==
          "input 6: position 0.75 is above its range [-0.5, 0.5] and cannot be brought back in one "
          "step "
          "(position + tau * lower = 0.65)");
    p.position(6) = -0.62;
    CHECK(usage_message(a, p) ==
          "input 6: position -0.62 is below its range [-0.5, 0.5] and cannot be brought back in "
          "one step "
          "(position + tau * upper = -0.52)");
    p.position(6) = 0.58;  // back in range in one step: feasible
    CHECK(usage_message(a, p) == "(no error)");
    // A lower velocity bound > 0 pushes the joint out of range after a few steps.
    a.lower(6) = 0.5;
    p.position(6) = 0.3;
    CHECK(usage_message(a, p, 2) == "(no error)");
    CHECK(usage_message(a, p, 5) ==
          "input 6: velocity bounds [0.5, 1] force the position out of its range [-0.5, 0.5] by "
          "step 5 of 5");
    p.position(6) = std::nan("");
    CHECK(usage_message(a, p).starts_with(
        "input 6: position nan and its range [-0.5, 0.5] must be finite"));
  }
}

TEST_CASE("an infeasible horizon that skipped validation throws a run error",
          "[box_qp][validation]") {
  Instance in = random_problem(instance_seed(7, 0), false);
  in.in.lower(2) = 0.5;
  in.in.upper(2) = 1.0;
  in.pos.limited[2] = true;
  in.pos.position(2) = 0.0;
  in.pos.lower(2) = -0.1;
  in.pos.upper(2) = 0.1;
  in.h.H = 5;  // 0.05 rad per step at least: out of range at step 3
  BoxQpSolver qp(in.w);
  Plan plan;
  try {
    qp.solve(in.h, in.in, in.pos, plan);
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == Error::Kind::run);
    CHECK(std::string(e.what()).starts_with("box_qp: the constraints are infeasible"));
  }
}

}  // namespace
