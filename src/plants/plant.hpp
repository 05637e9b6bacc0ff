// The plant: what the controller's input acts on. The closed loop resets it per trial,
// holds each input over tau with step(), and observes state(); it scores the input the
// plant reports as executed. A kind may keep internal state (a physics plant's velocities
// and contact forces) and declare per-step diagnostics, which the loop copies without
// knowing what they mean.
//
// Adding a kind is one file in plants/ that defines `PlantKind <kind>_plant_kind()` and
// one line in registry.cpp (docs/extending.md).
#pragma once

#include <atomic>
#include <exception>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "diagnostics.hpp"
#include "robot/robot.hpp"
#include "types.hpp"

namespace uampc {

// Thrown inside a job when a stop was requested (Ctrl-C, SIGTERM, KeyboardInterrupt): the
// closed loop checks the flag once per control step, a plant with substeps every so many
// of them, so that a stop ends a run within a step. The runner takes it as "interrupted",
// not as a failure: the job is dropped unfinished, the finished ones are kept.
class StopRequested : public std::exception {
 public:
  const char* what() const noexcept override { return "stopped on request"; }
};

// Throws StopRequested when `stop` is given and set (a relaxed load: cheap enough per step;
// the throw kept out of line, off the step's path).
[[noreturn, gnu::cold, gnu::noinline]] inline void throw_stopped() { throw StopRequested{}; }
inline void throw_if_stopped(const std::atomic<bool>* stop) {
  if (stop && stop->load(std::memory_order_relaxed)) [[unlikely]]
    throw_stopped();
}

class Plant {
 public:
  virtual ~Plant() = default;
  // Starts a trial at `initial`, every internal state (velocities, forces) at rest.
  virtual void reset(const RobotState& initial) = 0;
  // Holds u (m inputs, the robot's) over tau. `executed` receives the input actually executed (the mean rate over
  // the step: u itself, or u clipped and stopped by the limits), which the cost scores;
  // `diagnostics` holds diagnostics().size() values and receives this step's. Returns
  // true when a limit acted on the input.
  virtual bool step(const VecU& u, double tau, VecU& executed, std::span<double> diagnostics) = 0;
  // Where the human holds their side of the task at the start and the end of the next
  // step (r(t) + D h(t) and r(t+1) + D h(t+1)), given before every step. A plant that
  // couples the human to the robot (robot.mujoco.coupling) reads it; others ignore it.
  virtual void human_moves(const Vec6& /*now*/, const Vec6& /*next*/) {}
  // The measured state the controller observes: after reset, the initial state; after a
  // step, where the step left the robot. The reference is to the plant's own state: it
  // stays valid as long as the plant and always shows the current state.
  virtual const RobotState& state() const = 0;
  // What step() fills, in order; at most kMaxDiagnostics. None by default.
  virtual const DiagnosticList& diagnostics() const {
    static const DiagnosticList none;
    return none;
  }
  // Per-trial measures (the RMS and peak force the human feels, the servos' work, ...):
  // what trial_measures() fills, in order, at most kMaxMeasures; the same list as the
  // kind's PlantKind::measures gives for the plant's settings. None by default.
  virtual const DiagnosticList& measures() const {
    static const DiagnosticList none;
    return none;
  }
  // The measures of the trial since the last reset(), after its last step: `out` holds
  // measures().size() values.
  virtual void trial_measures(std::span<double> out) const { (void)out; }
  // The run's stop flag (or none), which a plant that takes many substeps per step reads
  // between them (throw_if_stopped); the runner hands it over before the first trial. A
  // plant whose step is one computation ignores it (the loop reads it once per step).
  virtual void watch_stop(const std::atomic<bool>* stop) { (void)stop; }
};

// A kind builds its plant from the kinematics (the controller's model of the robot, and
// the kinematic plant's own) and the robot section of the config (robot.plant,
// robot.limits, ...). The plant may keep a reference to `kinematics`.
using PlantFactory = std::unique_ptr<Plant> (*)(const Robot& kinematics, const RobotSpec& settings);
// The per-trial measures a plant of these settings declares, known before any plant is
// built: the columns of trials.csv and table.csv are laid out from them.
using PlantMeasures = DiagnosticList (*)(const RobotSpec& settings);
// How many per-step diagnostics a plant of these settings declares, known before any plant
// is built: the output-size estimate counts their columns.
using PlantColumns = std::size_t (*)(const RobotSpec& settings);
// How many physics steps a plant of these settings takes per control step of tau seconds
// (the MuJoCo plant's tau / timestep), for the work estimate; 0 for a plant without them.
using PlantPhysicsSteps = double (*)(const RobotSpec& settings, double tau);

struct PlantKind {
  std::string kind;     // the value of robot.plant
  std::string summary;  // one line
  PlantFactory make = nullptr;
  PlantMeasures measures = nullptr;  // none declared when null
  PlantColumns step_columns = nullptr;  // none declared when null
  PlantPhysicsSteps physics_steps = nullptr;  // none when null
};

// Every kind, in registration order; the first is the default.
const std::vector<PlantKind>& plant_kinds();
const PlantKind* find_plant_kind(std::string_view kind);
// The kinds' names in registration order (the accepted values of robot.plant).
std::vector<std::string> plant_kind_names();

// The plant settings.plant names; throws a usage Error for an unknown kind.
std::unique_ptr<Plant> make_plant(const Robot& kinematics, const RobotSpec& settings);
// The per-trial measures the plant of `settings` declares (PlantKind::measures), none for an
// unknown kind.
DiagnosticList plant_measures(const RobotSpec& settings);
// The number of per-step diagnostics it declares (PlantKind::step_columns), 0 for an
// unknown kind.
std::size_t plant_step_columns(const RobotSpec& settings);
// The physics steps per control step of tau it takes (PlantKind::physics_steps), 0 for an
// unknown kind or one without.
double plant_physics_steps(const RobotSpec& settings, double tau);

}  // namespace uampc
