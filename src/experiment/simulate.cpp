#include "experiment/simulate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "error.hpp"

namespace uampc {

namespace {

// A plant's failure, named by the run it happened in (out of line: off the step's path).
[[noreturn, gnu::cold, gnu::noinline]] void plant_failed(const Error& ex, const Controller& controller, int t) {
  throw Error(ex.kind(), fmt::format("controller '{}' at step {}: {}", controller.name(), t, ex.what()));
}

Vec6 held_reference(const Trajectory& nominal, const Vec3& h, int t) {
  Vec6 r = nominal.at(t);
  r.head<3>() += h;  // r(t) + D h(t)
  return r;
}

}  // namespace

namespace {

// The loop for M = m inputs (types.hpp, input_shape): u and R at their fixed size, so that
// the Fetch's scores are the arithmetic of a 9-input loop.
template <int M>
double simulate_m(const Robot& robot, Plant& plant, const RobotState& initial, const Trajectory& nominal,
                  const HumanPath& human, const LoopSettings& loop, Controller& controller, Trace* trace,
                  TrialOutcome* outcome) {
  const int T = loop.steps;
  const int m = robot.inputs();
  if (loop.score.R.rows() != m || loop.score.R.cols() != m) {
    throw run_error("the score's R is {} x {}; the robot has {} inputs", loop.score.R.rows(), loop.score.R.cols(), m);
  }
  robot.check_state(initial);
  if (static_cast<int>(human.h.size()) < T + 1) {
    throw run_error("the human path holds {} offsets, the run needs {}", human.h.size(), T + 1);
  }
  // The trace's diagnostics: the controller's declared ones, then the plant's, in one row
  // per step. A value left unset shows as NaN rather than as the last step's.
  const DiagnosticList& declared = controller.diagnostics();
  const DiagnosticList& measured = plant.diagnostics();
  const std::size_t nd = declared.size(), np = measured.size();
  if (nd > kMaxDiagnostics) {
    throw run_error("controller '{}' declares {} per-step diagnostics, more than the {} a run records",
                    controller.name(), nd, kMaxDiagnostics);
  }
  if (np > kMaxDiagnostics) {
    throw run_error("the plant declares {} per-step diagnostics, more than the {} a run records", np,
                    kMaxDiagnostics);
  }
  std::array<double, 2 * kMaxDiagnostics> values;
  const std::span<double> row(values.data(), nd + np);
  const std::span<double> diag = row.first(nd), plant_diagnostics = row.subspan(nd);
  if (trace) {
    trace->inputs = m;
    trace->steps.clear();
    trace->steps.reserve(static_cast<std::size_t>(T));
    trace->columns = declared;
    for (const auto& d : measured) {
      if (trace->column(d.name) >= 0)
        throw run_error("controller '{}' and the plant both declare a diagnostic '{}'", controller.name(), d.name);
      trace->columns.push_back(d);
    }
    trace->values.clear();
    trace->values.reserve(static_cast<std::size_t>(T) * (nd + np));
  }
  controller.reset();
  plant.reset(initial);

  const Mat6& Q = loop.score.Q;
  const auto& R = sized<M, M>(loop.score.R);
  const std::span<const Vec3> offsets(human.h);
  const RobotState& x = plant.state();  // what the plant measures; follows every step
  Plan plan;
  plan.u[0] = VecU::Zero(m);  // sized for the robot: a controller may fill u*(0) in place
  Vec6 s;
  Mat6U jac;
  robot.pose_and_jacobian(x, s, jac);
  Vec6 ref = held_reference(nominal, human.h[0], 0);  // r(t) + D h(t), where the human holds the board
  Vec6 e = pose_difference(s, ref);                    // e(0)
  double total = 0.0;
  TrialOutcome o;
  double position_sq = 0.0, orientation_sq = 0.0;
  int far_run = 0;  // consecutive steps with the position error above the threshold

  const std::atomic<bool>* const stop = loop.stop;  // read once per step
  for (int t = 0; t < T; ++t) {
    throw_if_stopped(stop);
    // 1. observe s(t), h(t) and e(t); 2. plan.
    const auto ti = static_cast<std::size_t>(t);
    const Observation obs{t, loop.tau, x, s, jac, human.h[ti], offsets.first(ti + 1), nominal, e, &robot};
    std::fill(row.begin(), row.end(), std::numeric_limits<double>::quiet_NaN());
    controller.plan(obs, plan, diag);
    VecU u = plan.first();
    if (u.size() != m) [[unlikely]]
      throw run_error("controller '{}' returned {} inputs; the robot has {}", controller.name(), u.size(), m);

    // 3. plant: u held over tau; the cost scores what it executed; exact FK of what it measures.
    // A plant that couples the human to the robot sees where the human's hand goes meanwhile.
    const Vec6 ref_next = held_reference(nominal, human.h[ti + 1], t + 1);
    plant.human_moves(ref, ref_next);
    VecU executed;
    try {
      o.limited_steps += plant.step(u, loop.tau, executed, plant_diagnostics);
    } catch (const Error& ex) {  // the plant failed (MuJoCo's error, an instability): in whose run, when
      plant_failed(ex, controller, t);
    }
    u = executed;
    robot.pose_and_jacobian(x, s, jac);

    // 4. the human has moved to h(t+1); 5. score e(t+1), which the next step observes.
    e = pose_difference(s, ref_next);
    ref = ref_next;
    const auto& us = sized<M, 1>(u);
    const double tracking = e.dot(Q * e), effort = us.dot(R * us);
    const double stage = tracking + effort;
    total += stage;
    o.tracking += tracking;
    o.effort += effort;
    const double position = e.head<3>().squaredNorm();
    o.max_position_error = std::max(o.max_position_error, position);
    position_sq += position;
    orientation_sq += e.tail<3>().squaredNorm();
    far_run = position > loop.unreachable_error * loop.unreachable_error ? far_run + 1 : 0;
    o.unreachable = o.unreachable || far_run > loop.unreachable_steps;
    if (trace) {
      trace->steps.push_back(StepRecord{t + 1, s, nominal.at(t + 1), ref_next, e, u, stage, total, tracking, effort});
      trace->values.insert(trace->values.end(), row.begin(), row.end());
    }
  }
  if (!std::isfinite(total)) {
    throw run_error("controller '{}' diverged: the total cost is not finite", controller.name());
  }
  if (outcome) {
    o.cost = total;
    o.max_position_error = std::sqrt(o.max_position_error);
    o.rms_position_error = std::sqrt(position_sq / T);
    o.rms_orientation_error = std::sqrt(orientation_sq / T);
    const std::size_t nm = std::min(plant.measures().size(), kMaxMeasures);
    plant.trial_measures(std::span<double>(o.measures).first(nm));
    *outcome = o;
  }
  return total;
}

}  // namespace

double simulate(const Robot& robot, Plant& plant, const RobotState& initial, const Trajectory& nominal,
                const HumanPath& human, const LoopSettings& loop, Controller& controller, Trace* trace,
                TrialOutcome* outcome) {
  return input_shape(robot.inputs(), false, [&](auto shape) {
    return simulate_m<decltype(shape)::value>(robot, plant, initial, nominal, human, loop, controller, trace, outcome);
  });
}

}  // namespace uampc
