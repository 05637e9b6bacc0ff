#include "controllers/pose.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include "error.hpp"
#include "solvers/kernels6.hpp"

namespace uampc {

namespace {

constexpr double kPoseTolerance = 1e-9;  // m and rad, each row of the pose error
constexpr double kGoldenAngle = 2.399963229728653;  // pi (3 - sqrt 5)

// J^+ v = J'(J J')^-1 v, the least-norm u with J u = v. The Gauss-Newton steps of every
// candidate and the null-space drive of every step go through here: fixed-size lazy
// products (a 6x9 by 9x6 product otherwise takes Eigen's blocked GEMM path) and the 6x6
// Cholesky kernel of the solvers, with Eigen's LDLT as the fallback for a (nearly)
// singular J.
VecU least_norm(const Mat6U& J, const Vec6& v) {
  Mat6 L;
  L.noalias() = J.lazyProduct(J.transpose());
  if (kernels6::cholesky6(L)) {
    Vec6 y = v;  // L L' y = v: forward, then backward substitution
    for (int j = 0; j < 6; ++j) {
      y(j) /= L(j, j);
      for (int i = j + 1; i < 6; ++i) y(i) -= L(i, j) * y(j);
    }
    for (int j = 5; j >= 0; --j) {
      double t = y(j);
      for (int i = j + 1; i < 6; ++i) t -= L(i, j) * y(i);
      y(j) = t / L(j, j);
    }
    VecU u(J.cols());
    u.noalias() = J.transpose().lazyProduct(y);
    return u;
  }
  const Mat6 JJt = J * J.transpose();
  return J.transpose() * JJt.ldlt().solve(v);
}

// Design point k of K in the unit ball: directions on a Fibonacci sphere, radii cbrt of a
// Weyl sequence (uniform in volume), the two decorrelated so that small and large steps
// are spread over all directions.
Vec3 ball_point(int k, int K) {
  const double z = 1.0 - 2.0 * (k + 0.5) / K;
  const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
  const double phi = kGoldenAngle * k;
  const double w = (k + 0.5) * 0.7071067811865476;  // Weyl sequence with step 1/sqrt 2
  const double radius = std::cbrt(w - std::floor(w));
  return radius * Vec3(rho * std::cos(phi), rho * std::sin(phi), z);
}

bool within_limits(const Robot& robot, const RobotState& x) {
  if (!robot.spec().enforce_limits) return true;
  const PlantLimits& l = robot.limits();
  for (int j = 0; j < robot.dims().joints; ++j) {
    if (!l.limited[static_cast<std::size_t>(j)]) continue;
    const double q = x.theta[1 + j];
    if (q < l.lower[j] || q > l.upper[j]) return false;
  }
  return true;
}

}  // namespace

const ParamTable<PoseSettings>& pose_table() {
  static const ParamTable<PoseSettings> table = [] {
    using S = PoseSettings;
    ParamTable<S> t;
    t.choice("score", &S::score,
             {{"none", PoseScore::none}, {"predicted_cost", PoseScore::predicted_cost},
              {"manipulability", PoseScore::manipulability}},
             "how the arm's redundant pose is chosen: none (never), predicted_cost (the ua-DARE's J* at each "
             "candidate plus the move's effort), manipulability (sqrt(det(Jp Jp')))");
    t.integer("every", &S::every, 1, 100000, "steps between pose decisions, >= 1");
    t.integer("candidates", &S::candidates, 1, kMaxPoseCandidates,
              "candidate configurations per decision besides the current one, 1 to 64");
    t.real("reach", &S::reach, 0.0, 2.0,
           "largest null-space displacement of a candidate, u-space norm (rad, m of wheel travel), 0 to 2");
    t.real("transition", &S::transition, 0.0, 1e9, "weight of the move's effort in the predicted-cost score, >= 0");
    t.real("gain", &S::gain, 0.0, 100.0,
           "rate (1/s) of the null-space drive toward the chosen pose, 0 to 100 (0: choose, never move)");
    return t;
  }();
  return table;
}

MatU3 null_space_basis(const Mat6U& J) {
  // J' = Q R with Q orthogonal m x m: the columns of Q past the 6th are orthogonal to the
  // range of J', that is, they span J's null space when J has rank 6. A Householder QR is
  // several times cheaper than an SVD here. The basis is the last three of them; with
  // 6 < m < 9 there are only m - 6, and the columns for the missing ones are zero.
  const Eigen::Index m = J.cols();
  const Eigen::HouseholderQR<MatU6> qr(J.transpose());
  MatU3 last = MatU3::Zero(m, 3);
  last.bottomRows<3>().setIdentity();
  MatU3 n = qr.householderQ() * last;
  for (int c = 0; c < 3; ++c) {
    if (m - 3 + c < kPose) n.col(c).setZero();
    Eigen::Index i = 0;
    n.col(c).cwiseAbs().maxCoeff(&i);
    if (n(i, c) < 0.0) n.col(c) = -n.col(c);
  }
  return n;
}

MatU null_space_projector(const Mat6U& J) {
  const Mat6 JJt = J * J.transpose();
  return MatU::Identity(J.cols(), J.cols()) - J.transpose() * JJt.ldlt().solve(J);
}

double manipulability(const Mat6U& J) {
  const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxInput> Jp = J.topRows<3>();
  return std::sqrt(std::max(0.0, (Jp * Jp.transpose()).determinant()));
}

bool project_to_pose(const Robot& robot, const Vec6& target, RobotState& x, Vec6& s, Mat6U& J, VecU& displacement,
                     int iterations) {
  robot.pose_and_jacobian(x, s, J);
  for (int i = 0;; ++i) {
    const Vec6 r = pose_difference(s, target);
    if (!r.allFinite()) return false;
    // s is the exact FK of the state returned, so the tolerance holds for the candidate itself.
    if (r.cwiseAbs().maxCoeff() < kPoseTolerance) return true;
    if (i == iterations) return false;
    const VecU delta = -least_norm(J, r);
    if (!delta.allFinite()) return false;
    x = robot.step(x, delta, 1.0);
    displacement += delta;
    robot.pose_and_jacobian(x, s, J);
  }
}

int pose_candidates(const Robot& robot, const RobotState& x, const Vec6& s, const Mat6U& J, int K, double reach,
                    std::span<PoseCandidate> out) {
  if (out.empty()) return 0;
  PoseCandidate& current = out[0];
  current = PoseCandidate{};
  current.state = x;
  current.pose = s;
  current.jacobian = J;
  int count = 1;
  const MatU3 basis = null_space_basis(J);
  for (int k = 0; k < K && static_cast<std::size_t>(count) < out.size(); ++k) {
    PoseCandidate& c = out[static_cast<std::size_t>(count)];
    c = PoseCandidate{};
    c.index = k + 1;
    c.displacement = reach * (basis * ball_point(k, K));
    c.state = robot.step(x, c.displacement, 1.0);
    if (!project_to_pose(robot, s, c.state, c.pose, c.jacobian, c.displacement)) continue;
    if (!within_limits(robot, c.state)) continue;
    ++count;
  }
  return count;
}

double predicted_cost(const UaDareSolver& solver, Horizon& h, const Mat6U& J, double tau, Plan& scratch) {
  const Mat6U B = h.B;
  h.B = tau * J;
  const double cost = solver.predicted_cost(h, scratch);  // the backward half only: J* needs no controls
  h.B = B;
  return cost;
}

double transition_effort(const VecU& delta, const MatU& R, double gain, double tau) {
  return gain * delta.dot(R * delta) / (2.0 * tau);
}

PoseSelector::PoseSelector(const PoseSettings& settings, const Weights& weights, double tau)
    : settings_(settings), weights_(weights), tau_(tau), solver_(weights) {
  if (active() && weights.R.rows() <= kPose) {
    throw usage_error(
        "pose.score: choosing the pose needs a null space, more inputs than the task's 6 dimensions; this robot has "
        "m = {} (its base inputs and joints), so pose.score must be none",
        weights.R.rows());
  }
}

void PoseSelector::reset() {
  count_ = 0;
  has_target_ = false;
  chosen_ = -1;
  chosen_score_ = std::numeric_limits<double>::quiet_NaN();
}

void PoseSelector::decide(const Observation& o, Horizon& h, double current_cost) {
  if (!o.robot) throw run_error("pose selection needs the robot model in the observation");
  const auto n = static_cast<std::size_t>(std::min(settings_.candidates, kMaxPoseCandidates) + 1);
  count_ = pose_candidates(*o.robot, o.state, o.pose, o.jacobian, settings_.candidates, settings_.reach,
                           std::span<PoseCandidate>(candidates_.data(), n));
  int best = 0;
  for (int i = 0; i < count_; ++i) {
    PoseCandidate& c = candidates_[static_cast<std::size_t>(i)];
    if (settings_.score == PoseScore::manipulability) {
      c.score = manipulability(c.jacobian);
      if (c.score > candidates_[static_cast<std::size_t>(best)].score) best = i;
    } else {
      const double cost = i == 0 && std::isfinite(current_cost) ? current_cost
                                                                : predicted_cost(solver_, h, c.jacobian, tau_, scratch_);
      c.score = cost + settings_.transition * transition_effort(c.displacement, weights_.R, settings_.gain, tau_);
      if (c.score < candidates_[static_cast<std::size_t>(best)].score) best = i;
    }
  }
  const PoseCandidate& b = candidates_[static_cast<std::size_t>(best)];
  target_ = b.state.theta.tail(b.state.theta.size() - 1);
  has_target_ = true;
  chosen_ = b.index;
  chosen_score_ = b.score;
}

VecU PoseSelector::step(const Observation& o, Horizon& h, double current_cost) {
  if (o.t % settings_.every == 0) decide(o, h, current_cost);
  const Eigen::Index m = o.jacobian.cols(), n = target_.size();
  if (!has_target_ || settings_.gain == 0.0) return VecU::Zero(m);
  // Gradient descent on V = |q_target - q|^2 / 2 within J's null space: u = -k N grad_u V,
  // and grad_u V is zero in the base rows, (q - q_target) in the joint rows.
  VecU g = VecU::Zero(m);
  g.tail(n) = target_ - o.state.theta.tail(n);
  return settings_.gain * (g - least_norm(o.jacobian, o.jacobian * g));
}

}  // namespace uampc
