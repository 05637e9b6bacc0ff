// Choosing the arm's redundant pose (docs/pose.md). A robot with m > 6 inputs for a 6-D task
// (the Fetch has 9) has an (m - 6)-D family of configurations that hold the same
// end-effector pose, and each has its own
// B = tau J(theta) and with it its own predicted ua-DARE cost J* = e'P e + 2 e'p + c, whose
// constant c carries Tr(q Sigma D'P D). Every N steps a pose-choosing MPC generates
// candidates on that family, scores them and takes the best as a target for the
// redundancy; between decisions a null-space input drives the robot toward the target
// while the MPC tracks the end effector.
//
// A configuration is the whole RobotState (base x, y, heading psi and the n joints).
// Configurations are reached from the current one by displacements delta in input space
// (u-space, m-D: for the Fetch the two wheel travels in metres and the seven joint angles
// in rad), applied as Robot::step(x, delta, 1 s), so a candidate is always one the base can
// reach and J = ds/du is its exact first-order map. Pose choice needs a null space: a
// robot with m <= 6 inputs is refused (PoseSelector).
#pragma once

#include <array>
#include <limits>
#include <span>
#include <vector>

#include "controllers/controller.hpp"
#include "controllers/params.hpp"
#include "controllers/registry.hpp"
#include "robot/robot.hpp"
#include "solvers/horizon.hpp"
#include "solvers/ua_dare.hpp"
#include "types.hpp"

namespace uampc {

enum class PoseScore {
  none,            // today's controller, bit for bit
  predicted_cost,  // the ua-DARE's J* at the candidate with the controller's belief, plus the move's effort
  manipulability,  // Yoshikawa's sqrt(det(Jp Jp')) of the position rows (largest wins)
};

// Most candidates one decision generates (fixed storage: a decision never allocates).
inline constexpr int kMaxPoseCandidates = 64;

// The controllers' `pose: {...}` parameter.
struct PoseSettings {
  PoseScore score = PoseScore::none;
  int every = 5;             // N: steps between decisions
  int candidates = 16;       // K: generated candidates per decision (the current pose is one more)
  double reach = 0.2;        // d: largest null-space displacement, u-space norm
  double transition = 1.0;   // weight of the move's effort in the predicted-cost score
  double gain = 1.0;         // k, 1/s: rate of the null-space drive toward the target
};

// The keys of the `pose: {...}` group (the MPC kinds' pose.* parameters).
const ParamTable<PoseSettings>& pose_table();

// One configuration that holds the end-effector pose of the configuration it came from.
struct PoseCandidate {
  int index = 0;             // 0: the current configuration; 1..K: the design point it came from
  RobotState state;
  Vec6 pose = Vec6::Zero();  // s at `state` (within 1e-9 of the target pose)
  Mat6U jacobian;
  VecU displacement;  // total u-space displacement from the current configuration
  double score = std::numeric_limits<double>::quiet_NaN();
};

// Orthonormal basis of a 3-D subspace of J's null space (the whole of it when J has rank 6),
// the last three columns of Q in a Householder QR of J', each signed so that its largest
// entry is positive (deterministic for a given J).
using MatU3 = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, kMaxInput, 3>;
MatU3 null_space_basis(const Mat6U& J);
// N = I - J^+ J with J^+ = J'(J J')^-1: the projector onto J's null space (J N = 0).
MatU null_space_projector(const Mat6U& J);
// Yoshikawa's measure of the position rows: sqrt(det(Jp Jp')), Jp = J.topRows(3).
double manipulability(const Mat6U& J);

// Pulls `x` back onto `target` by Gauss-Newton steps delta = -J^+ (s(x) - target) on the
// exact forward kinematics; s and J receive the pose and Jacobian at the result, and
// `displacement` accumulates the steps. Returns true when the pose error (each of the six
// rows, orientation wrapped) is below 1e-9 within `iterations` steps.
bool project_to_pose(const Robot& robot, const Vec6& target, RobotState& x, Vec6& s, Mat6U& J,
                     VecU& displacement, int iterations = 12);

// The candidates of one decision at configuration x (pose s, Jacobian J): K displacements of
// length up to `reach` along J's null space from a fixed quasi-uniform design of the 3-D
// ball (deterministic: the same x gives the same candidates whatever the seed or trial),
// each projected back onto s. Candidates that do not converge, or that put a limited joint
// outside its range when the robot enforces its limits, are dropped. out[0] is always the
// current configuration; returns how many were written (<= out.size()).
int pose_candidates(const Robot& robot, const RobotState& x, const Vec6& s, const Mat6U& J, int K, double reach,
                    std::span<PoseCandidate> out);

// J* of the horizon `h` with B = tau J: the ua-DARE's predicted cost at a configuration
// whose Jacobian is J, with h's window, e0 and belief. `h` is left as given.
double predicted_cost(const UaDareSolver& solver, Horizon& h, const Mat6U& J, double tau, Plan& scratch);

// The effort sum_t u_ns' R u_ns of driving a displacement delta away at rate `gain` (the
// null-space drive's exponential approach, in steps of tau): gain delta'R delta / (2 tau)
// to first order in tau gain.
double transition_effort(const VecU& delta, const MatU& R, double gain, double tau);

// What a pose-choosing MPC adds to its controller: decisions every N steps and the
// null-space drive. Owned by the controller; allocation free after construction.
class PoseSelector {
 public:
  PoseSelector(const PoseSettings& settings, const Weights& weights, double tau);
  bool active() const { return settings_.score != PoseScore::none; }
  const PoseSettings& settings() const { return settings_; }
  void reset();

  // Called after the controller's own solve at step o.t with its horizon `h` (B at the
  // current configuration) and J* there (`current_cost`; NaN when the controller's cost is
  // not the ua-DARE's, then it is computed). Decides when o.t is a multiple of N and
  // returns the null-space input k N (q_target - q) (zero in the base rows of the
  // gradient; see docs/pose.md) to add to u*(0).
  VecU step(const Observation& o, Horizon& h, double current_cost);

  // The choice in force: the candidate's index (0: the configuration held at the
  // decision) and its score; -1 and NaN before the first decision.
  int chosen() const { return chosen_; }
  double chosen_score() const { return chosen_score_; }

  // The last decision's candidates (for tests and diagnostics).
  std::span<const PoseCandidate> candidates() const {
    return std::span<const PoseCandidate>(candidates_.data(), static_cast<std::size_t>(count_));
  }

 private:
  void decide(const Observation& o, Horizon& h, double current_cost);

  PoseSettings settings_;
  Weights weights_;
  double tau_;
  UaDareSolver solver_;
  Plan scratch_;
  std::array<PoseCandidate, kMaxPoseCandidates + 1> candidates_{};
  int count_ = 0;
  bool has_target_ = false;
  VecJ target_;  // joints of the chosen configuration
  int chosen_ = -1;
  double chosen_score_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace uampc
