// One closed-loop run (paper Algorithm 1; model.md "One closed-loop run"): observe,
// linearise, plan, apply the first input to the plant, let the human move, score.
// Knows nothing about files, YAML or threads.
#pragma once

#include <array>
#include <atomic>
#include <limits>
#include <span>
#include <string_view>
#include <vector>

#include "controllers/controller.hpp"
#include "diagnostics.hpp"
#include "plants/plant.hpp"
#include "robot/robot.hpp"
#include "solvers/horizon.hpp"
#include "world/human.hpp"
#include "world/trajectory.hpp"

namespace uampc {

// Row t = 1..T of a per-step trace: the state after step t-1 and the input that led there.
struct StepRecord {
  int t = 0;
  Vec6 pose;       // s(t)
  Vec6 nominal;    // r(t)
  Vec6 reference;  // r(t) + D h(t): where the human holds the board
  Vec6 error;      // e(t) = s(t) - reference, orientation wrapped
  VecU u;          // u(t-1), m inputs
  double stage_cost = 0.0;       // stage_tracking + stage_effort
  double cumulative_cost = 0.0;
  double stage_tracking = 0.0;   // e(t)' Q e(t)
  double stage_effort = 0.0;     // u(t-1)' R u(t-1)
};

// The per-step trace of one run: T records, and the diagnostics the controller declared
// (Controller::diagnostics), one row of columns.size() values per record, as it filled
// them when it planned u(t-1). The loop copies them without knowing what they mean.
struct Trace {
  int inputs = 9;  // m, the robot's inputs: each record's u holds m values
  std::vector<StepRecord> steps;
  DiagnosticList columns;
  std::vector<double> values;  // steps.size() x columns.size(), row by row
  std::span<const double> row(std::size_t i) const {
    return std::span<const double>(values).subspan(i * columns.size(), columns.size());
  }
  // The index of the diagnostic called `name`, or -1 when the controller declared none.
  int column(std::string_view name) const {
    for (std::size_t j = 0; j < columns.size(); ++j)
      if (columns[j].name == name) return static_cast<int>(j);
    return -1;
  }
  // Step i's value of diagnostic `name` (declared: column(name) >= 0).
  double value(std::size_t i, std::string_view name) const {
    return values.at(i * columns.size() + static_cast<std::size_t>(column(name)));
  }
};

struct LoopSettings {
  int steps = 400;   // T
  double tau = 0.1;  // s
  Weights score;     // Q, R of the realised cost C_total
  double unreachable_error = 0.10; // m: a position error above this ...
  int unreachable_steps = 20;      // ... for more consecutive steps than this flags the run
  // A stop request, read once per step: when set the run throws StopRequested
  // (plants/plant.hpp). None by default.
  const std::atomic<bool>* stop = nullptr;
};

// What one closed-loop run did, besides its total cost.
struct TrialOutcome {
  double cost = 0.0;                   // C_total = tracking + effort
  double tracking = 0.0;               // sum_{t=1..T} e(t)' Q e(t)
  double effort = 0.0;                 // sum_{t=1..T} u(t-1)' R u(t-1), u as executed
  double max_position_error = 0.0;     // m, max_t |e_xyz(t)|
  double rms_position_error = 0.0;     // m
  double rms_orientation_error = 0.0;  // rad, RMS of |e_rpy(t)|
  int limited_steps = 0;               // steps in which some limit acted on the input
  // The held reference out of reach: the position error stayed above
  // LoopSettings::unreachable_error for more than unreachable_steps consecutive steps.
  bool unreachable = false;
  // The plant's per-trial measures (Plant::measures), in its order; NaN past them. The
  // runner puts them in the experiment's order (Experiment::measures, Table::measures).
  std::array<double, kMaxMeasures> measures = nan_measures();
  static std::array<double, kMaxMeasures> nan_measures() {
    std::array<double, kMaxMeasures> a;
    a.fill(std::numeric_limits<double>::quiet_NaN());
    return a;
  }
};

// Runs T steps and returns C_total = sum_{t=1..T} e(t)'Q e(t) + u(t-1)'R u(t-1), where
// u is the input the plant executed (the controller's, clipped when the plant enforces
// limits). `plant` is reset to `initial` first; `robot` is the kinematics that turn its
// measured state into the pose the controller observes. `human.h` must hold T+1 offsets.
// When `trace` is given it receives T records and their diagnostics (the controller's,
// then the plant's); when `outcome` is given it receives the run's breakdown and the
// plant's per-trial measures.
double simulate(const Robot& robot, Plant& plant, const RobotState& initial, const Trajectory& nominal,
                const HumanPath& human, const LoopSettings& loop, Controller& controller,
                Trace* trace = nullptr, TrialOutcome* outcome = nullptr);

}  // namespace uampc
