// kind: leqg. The risk-sensitive uncertainty-aware MPC: the ua-DARE's horizon (B = tau
// J(theta(t)), the controller's belief about the human), with the expected cost replaced
// by (2/theta) log E exp((theta/2) C) (solvers/leqg.hpp, docs/leqg.md). theta = 0 is the
// ua_dare kind, bit for bit. Unlike the ua-DARE, Sigma moves the control: a theta > 0
// weighs the directions the human jitters more.
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>

#include <Eigen/Eigenvalues>

#include "controllers/horizon_parts.hpp"
#include "controllers/registry.hpp"
#include "error.hpp"
#include "numbers.hpp"
#include "solvers/leqg.hpp"

namespace uampc {

namespace {

struct LeqgSettings : HorizonSettings {
  double theta = 0.0;          // risk sensitivity; 0 is the ua-DARE
  double auto_fraction = 0.0;  // > 0: theta is this share of each plan's breakdown value
};

class LeqgController final : public Controller {
 public:
  LeqgController(std::string name, const LeqgSettings& s, const ControllerContext& c)
      : name_(std::move(name)), solver_(c.weights), theta_(s.theta), fraction_(s.auto_fraction), parts_(s, c) {
    parts_.declare(diagnostics_);
    diagnostics_.push_back({"theta", "1/cost", "the risk sensitivity this step planned with"});
    if (fraction_ > 0.0)
      diagnostics_.push_back({"theta_breakdown", "1/cost",
                              "this step's breakdown value, of which theta is auto_fraction (inf: none)"});
  }
  const std::string& name() const override { return name_; }
  const DiagnosticList& diagnostics() const override { return diagnostics_; }
  void reset() override { parts_.reset(); }

  void plan(const Observation& o, Plan& out, std::span<double> diagnostics) override {
    const Horizon& horizon = parts_.prepare(o);
    double theta = theta_;
    const std::size_t own = parts_.diagnostic_count();
    if (fraction_ > 0.0) {
      // auto_fraction: a fixed share of this step's breakdown value (infinite when the
      // covariance never reaches the cost; the criterion is then the expected cost).
      const double b = solver_.breakdown(horizon);
      theta = std::isfinite(b) ? fraction_ * b : 0.0;
      diagnostics[own + 1] = b;
    }
    diagnostics[own] = theta;
    int stage = -1;
    if (solver_.solve(horizon, theta, out, nullptr, &stage)) {
      // Poses are scored by the ua-DARE's J* (the risk criterion is not what pose.md
      // scores), so the selector solves for the current configuration itself.
      parts_.finish(o, HorizonParts::kNoCost, out, diagnostics);
      return;
    }
    const double b = solver_.breakdown(horizon);
    if (fraction_ > 0.0) {
      throw run_error("controllers.{}: theta = {:.17g} ({} of the breakdown value {:.17g}) broke down at step {}, "
                      "stage {} of the horizon",
                      name_, theta, fraction_, b, o.t, stage);
    }
    throw usage_error("controllers.{}.theta: {} is past the breakdown of the risk-sensitive criterion at step {}: "
                      "I - theta P(k+1) D Sigma D' is not positive definite at stage k = {} of the horizon; theta "
                      "must be less than {} at this step (the largest admissible value there), or give "
                      "auto_fraction instead",
                      name_, theta_, o.t, stage, bound_text(b));
  }

 private:
  std::string name_;
  LeqgSolver solver_;
  double theta_;
  double fraction_;
  HorizonParts parts_;
  DiagnosticList diagnostics_;
};

std::unique_ptr<Controller> make(const std::string& name, const LeqgSettings& s, const ControllerContext& c) {
  const double theta = s.theta;
  const double fraction = s.auto_fraction;
  const BeliefSpec& belief_spec = s.belief;
  const BeliefTracker tracker(belief_spec, c);
  if (theta > 0.0 && fraction > 0.0) {
    throw usage_error("controllers.{}: give theta ({}) or auto_fraction ({}), not both: auto_fraction sets theta "
                      "at every step",
                      name, theta, fraction);
  }
  if (!(fraction < 1.0)) {
    throw usage_error("controllers.{}.auto_fraction must be less than 1 (1 is the breakdown value itself), got {}",
                      name, fraction);
  }
  if (theta > 0.0 && !tracker.online()) {
    // (An online belief's Sigma is known only while it runs: the check at every step below
    // names the step where theta breaks down.)
    const HumanBelief belief = resolve_belief(belief_spec, c.model);
    // The last stage of every horizon sees P(H) = Q whatever the pose: theta must be below
    // 1 / lambda_max(K'QK) at every step, so a larger theta fails before any job runs.
    const Mat63 K = noise_factor(belief.sigma);
    const Mat3 A = K.topRows<3>().transpose() * c.weights.Q.topLeftCorner<3, 3>() * K.topRows<3>();
    Eigen::SelfAdjointEigenSolver<Mat3> es;
    es.computeDirect(A, Eigen::EigenvaluesOnly);
    const double lambda = es.eigenvalues()(2);
    if (lambda > 0.0 && !(theta * lambda < 1.0)) {
      throw usage_error("controllers.{}.theta: {} is past the breakdown value {} of the last stage of every "
                        "horizon at this grid point (1 / the largest eigenvalue of Sigma^1/2 Q_pos Sigma^1/2, "
                        "with the controller's Sigma); theta must be less than that, and less still for the whole "
                        "horizon, or give auto_fraction instead",
                        name, theta, bound_text(1.0 / lambda));
    }
  }
  return std::make_unique<LeqgController>(name, s, c);
}

}  // namespace

ControllerKind leqg_kind() {
  ParamTable<LeqgSettings> t;
  horizon_head(t);
  t.real("theta", &LeqgSettings::theta, 0.0, std::numeric_limits<double>::infinity(),
         "risk sensitivity (1 per unit of cost), >= 0 and below the breakdown value; 0 is the ua-DARE");
  t.real("auto_fraction", &LeqgSettings::auto_fraction, 0.0, 1.0,
         "when > 0, theta is this fraction of the breakdown value computed at the start of each plan; in [0, 1), "
         "not with theta");
  horizon_tail(t);
  return define_kind("leqg",
                     "the risk-sensitive uncertainty-aware MPC: (2/theta) log E exp((theta/2) C) minimised over the "
                     "horizon",
                     std::move(t), &make);
}

}  // namespace uampc
