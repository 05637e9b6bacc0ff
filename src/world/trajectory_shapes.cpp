#include "world/trajectory_shapes.hpp"

#include <cmath>

#include "error.hpp"

namespace uampc {

std::vector<std::string> shipped_trajectory_names() { return {"A", "B", "C"}; }

double minimum_jerk(double t, double t0, double t1) {
  if (t <= t0) return 0.0;
  if (t >= t1) return 1.0;
  const double u = (t - t0) / (t1 - t0);
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

namespace {

// Displacement from the start at time t (seconds) of a run lasting `duration`.
// Every leg is a minimum-jerk move, so each shape is C2 and begins and ends at rest.
Vec3 displacement(const std::string& name, double t, double duration) {
  const double d = duration;
  if (name == "A") {
    // Straight transport: 3.5 m forward over the whole run.
    return {3.5 * minimum_jerk(t, 0.0, d), 0.0, 0.0};
  }
  if (name == "B") {
    // A turn to the left: 3 m forward, then 2 m to the side, the two legs overlapping
    // in the middle of the run so that the heading of the path sweeps smoothly
    // through 90 degrees.
    return {3.0 * minimum_jerk(t, 0.0, 0.7 * d), 2.0 * minimum_jerk(t, 0.3 * d, d), 0.0};
  }
  if (name == "C") {
    // Transport with a change of height: 3 m forward while the board is lowered by
    // 0.25 m in the middle half of the run (lowered rather than raised: the human's
    // mean upward drift of 0.84 m per run already takes the tip near the top of the
    // level-gripper workspace).
    return {3.0 * minimum_jerk(t, 0.0, d), 0.0, -0.25 * minimum_jerk(t, 0.25 * d, 0.75 * d)};
  }
  throw usage_error("unknown shipped trajectory '{}' (expected A, B or C)", name);
}

}  // namespace

Trajectory placed_trajectory(const ShapePlacement& p, const std::string& name, int steps, double tau) {
  if (steps < 1) throw usage_error("a trajectory needs at least 1 step, got {}", steps);
  if (!(tau > 0.0)) throw usage_error("the time step must be > 0, got {}", tau);
  if (!(p.scale > 0.0) || !std::isfinite(p.scale)) throw usage_error("a shape's scale must be > 0, got {}", p.scale);
  Trajectory traj;
  traj.name = name;
  traj.poses.resize(static_cast<std::size_t>(steps) + 1);
  const double duration = steps * tau;
  const double c = std::cos(p.heading), s = std::sin(p.heading);
  for (int k = 0; k <= steps; ++k) {
    Vec3 d = displacement(p.shape, k * tau, duration);
    if (p.scale != 1.0) d *= p.scale;
    if (p.heading != 0.0) d.head<2>() = Vec2(c * d(0) - s * d(1), s * d(0) + c * d(1)).eval();
    Vec6 r = Vec6::Zero();  // level: roll = pitch = yaw = 0
    if (p.hold_orientation) r.tail<3>() = p.start.tail<3>();
    r.head<3>() = p.start.head<3>() + d;
    traj.poses[static_cast<std::size_t>(k)] = r;
  }
  return traj;
}

Trajectory shipped_trajectory(const std::string& name, const Vec6& start, int steps, double tau) {
  ShapePlacement p;
  p.shape = name;
  p.hold_orientation = false;
  p.start = start;
  return placed_trajectory(p, name, steps, tau);
}

}  // namespace uampc
