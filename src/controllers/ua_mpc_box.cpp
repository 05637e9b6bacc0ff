// kind: ua_mpc_box. The uncertainty-aware MPC under the plant's limits: the ua-DARE's
// expected cost over the horizon, minimised subject to |u_i(k)| <= the input limits (joint
// velocities, wheel speeds) and, for every joint with a position range, theta(k) =
// theta(0) + tau sum u(0..k-1) within [lower + margin, upper - margin] for k = 1..H. The QP
// is solved exactly (solvers/box_qp.hpp); when no constraint is active the control is the
// ua-DARE's, bit for bit. As in the ua-DARE, Sigma changes only the predicted cost, never
// the control.
#include <algorithm>
#include <limits>
#include <memory>

#include "controllers/horizon_parts.hpp"
#include "controllers/registry.hpp"
#include "error.hpp"
#include "solvers/box_qp.hpp"

namespace uampc {

namespace {

struct BoxSettings : HorizonSettings {
  double margin = 0.02;  // rad kept clear of each limited joint's range over the horizon
};

class UaMpcBoxController final : public Controller {
 public:
  UaMpcBoxController(std::string name, const BoxSettings& s, const ControllerContext& c)
      : name_(std::move(name)), solver_(c.weights), parts_(s, c) {
    parts_.declare(diagnostics_);
    const double margin = s.margin;
    const int m = static_cast<int>(c.limits.max_input.size());
    joints_ = static_cast<int>(c.limits.lower.size());
    base_ = m - joints_;  // the joints' inputs follow the base's
    inputs_.lower = -c.limits.max_input;
    inputs_.upper = c.limits.max_input;
    positions_.position = positions_.lower = positions_.upper = VecU::Zero(m);
    lower_ = upper_ = VecJ::Zero(joints_);
    positions_.tau = c.tau;
    for (int j = 0; j < joints_; ++j) {
      const auto J = static_cast<std::size_t>(j);
      positions_.limited[J + static_cast<std::size_t>(base_)] = c.limits.limited[J];
      if (!c.limits.limited[J]) continue;
      lower_[j] = c.limits.lower[j] + margin;
      upper_[j] = c.limits.upper[j] - margin;
    }
  }
  const std::string& name() const override { return name_; }
  const DiagnosticList& diagnostics() const override { return diagnostics_; }
  void reset() override { parts_.reset(); }

  void plan(const Observation& o, Plan& out, std::span<double> diagnostics) override {
    const Horizon& h = parts_.prepare(o);
    const int b = base_;
    for (int j = 0; j < joints_; ++j) {
      if (!positions_.limited[static_cast<std::size_t>(j + b)]) continue;
      // A joint inside the margin (it started there, or the plant stopped it at its limit)
      // may stay where it is but not move further out: the QP stays feasible with u = 0.
      const double q = o.state.theta[1 + j];
      positions_.position[b + j] = q;
      positions_.lower[b + j] = std::min(lower_[j], q);
      positions_.upper[b + j] = std::max(upper_[j], q);
    }
    solver_.solve(h, inputs_, positions_, out);
    // The QP's cost is not the ua-DARE's J*, so the selector scores the current pose itself;
    // the null-space input goes through the same clip as the QP's.
    parts_.finish(o, HorizonParts::kNoCost, out, diagnostics);
    // The QP meets its bounds to 1e-12 of their scale; the input sent to the plant meets
    // them exactly, so that the plant never reports a clip of rounding size.
    out.u[0] = out.u[0].cwiseMax(inputs_.lower).cwiseMin(inputs_.upper);
  }

 private:
  std::string name_;
  BoxQpSolver solver_;
  HorizonParts parts_;
  InputLimits inputs_;
  PositionLimits positions_;
  int base_ = 2, joints_ = 7;
  VecJ lower_, upper_;
  DiagnosticList diagnostics_;
};

std::unique_ptr<Controller> make(const std::string& name, const BoxSettings& s, const ControllerContext& c) {
  const double margin = s.margin;
  for (int j = 0; j < c.limits.lower.size(); ++j) {
    if (!c.limits.limited[static_cast<std::size_t>(j)]) continue;
    if (c.limits.lower[j] + margin >= c.limits.upper[j] - margin)
      throw usage_error("controllers.{}.margin: {} leaves no range for arm joint {} (limits [{}, {}] rad); it must be "
                        "less than half the joint's range, {}",
                        name, margin, j + 1, c.limits.lower[j], c.limits.upper[j],
                        0.5 * (c.limits.upper[j] - c.limits.lower[j]));
  }
  for (int i = 0; i < c.limits.max_input.size(); ++i) {
    if (!(c.limits.max_input[i] > 0.0))
      throw usage_error("controllers.{}: input {} has a zero-width velocity range; the constrained MPC needs every "
                        "input limit > 0 (robot.max_wheel_speed, the URDF's joint velocities)",
                        name, i);
  }
  return std::make_unique<UaMpcBoxController>(name, s, c);
}

}  // namespace

ControllerKind ua_mpc_box_kind() {
  ParamTable<BoxSettings> t;
  horizon_head(t);
  t.real("margin", &BoxSettings::margin, 0.0, 3.2,
         "rad kept clear of each joint's position limits over the horizon, in [0, 3.2] and less than half of every "
         "limited joint's range");
  horizon_tail(t);
  return define_kind("ua_mpc_box",
                     "the uncertainty-aware MPC under the plant's input and joint-position limits, solved exactly",
                     std::move(t), &make);
}

}  // namespace uampc
