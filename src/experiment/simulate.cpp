#include "experiment/simulate.hpp"

#include <cmath>

#include "error.hpp"

namespace uampc {

namespace {

Vec6 held_reference(const Trajectory& nominal, const Vec3& h, int t) {
  Vec6 r = nominal.at(t);
  r.head<3>() += h;  // r(t) + D h(t)
  return r;
}

}  // namespace

double simulate(const Robot& robot, const RobotState& initial, const Trajectory& nominal,
                const HumanPath& human, const LoopSettings& loop, Controller& controller,
                std::vector<StepRecord>* trace) {
  const int T = loop.steps;
  if (static_cast<int>(human.h.size()) < T + 1) {
    throw run_error("the human path holds {} offsets, the run needs {}", human.h.size(), T + 1);
  }
  if (trace) {
    trace->clear();
    trace->reserve(static_cast<std::size_t>(T));
  }
  controller.reset();

  const Mat6& Q = loop.score.Q;
  const Mat9& R = loop.score.R;
  RobotState x = initial;
  Horizon horizon;
  horizon.H = loop.horizon;
  Plan plan;
  Vec6 s;
  Mat69 jac;
  robot.pose_and_jacobian(x, s, jac);
  double total = 0.0;

  for (int t = 0; t < T; ++t) {
    // 1. observe s(t) and h(t); 2. B = tau J(theta(t)), plan over H steps.
    const Vec3& h = human.h[static_cast<std::size_t>(t)];
    horizon.B = loop.tau * jac;
    for (int k = 0; k <= horizon.H; ++k) horizon.ref[static_cast<std::size_t>(k)] = nominal.at(t + k);
    horizon.e0 = pose_difference(s, held_reference(nominal, h, t));
    controller.plan(horizon, plan);
    const Vec9 u = plan.first();

    // 3. plant: zero-order hold, exact integration, exact FK.
    x = robot.step(x, u, loop.tau);
    robot.pose_and_jacobian(x, s, jac);

    // 4. the human has moved to h(t+1); 5. score.
    const Vec3& h_next = human.h[static_cast<std::size_t>(t + 1)];
    const Vec6 ref_next = held_reference(nominal, h_next, t + 1);
    const Vec6 e = pose_difference(s, ref_next);
    const double stage = e.dot(Q * e) + u.dot(R * u);
    total += stage;
    if (trace) {
      trace->push_back(StepRecord{t + 1, s, nominal.at(t + 1), ref_next, e, u, stage, total});
    }
  }
  if (!std::isfinite(total)) {
    throw run_error("controller '{}' diverged: the total cost is not finite", controller.name());
  }
  return total;
}

}  // namespace uampc
