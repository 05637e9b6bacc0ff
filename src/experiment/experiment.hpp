// Typed, validated settings of one experiment: what `uampc validate` prints and what
// the runner consumes. Produced only by config.cpp; nothing here knows about YAML.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "controllers/spec.hpp"
#include "experiment/fingerprint.hpp"
#include "robot/robot.hpp"
#include "solvers/horizon.hpp"
#include "world/human.hpp"
#include "world/trajectory_shapes.hpp"

namespace uampc {

struct SimulationSettings {
  int steps = 400;   // T: control steps of one run; a trajectory holds r(0..T)
  double tau = 0.1;  // seconds per step
  // A run is flagged unreachable when its position error stays above unreachable_error
  // (m) for more than unreachable_steps consecutive steps.
  double unreachable_error = 0.10;
  int unreachable_steps = 20;
};

// The `controller:` section: what every controller of the experiment shares. Q and R
// are also the weights of the realised cost that scores each run.
struct ControllerSettings {
  int horizon = 5;  // H
  Weights weights;  // Q (6x6), R (9x9)
};

struct HumanSettings {
  HumanProcess process = HumanProcess::random_walk;
  Vec3 mu = Vec3::Zero();             // mean of one step, metres
  Mat3 covariance = Mat3::Zero();     // covariance of one step before scaling, m^2
  double scale = 1.0;                 // q: the process and BHU use scale * covariance
  std::optional<std::filesystem::path> replay;  // recorded h(0..T) replacing the generator
  // human.segments: later stretches with their own mu and covariance (before scaling),
  // from_step >= 1 strictly increasing; mu and covariance above hold before the first.
  std::vector<HumanSegment> segments;
  Mat3 sigma() const { return scale * covariance; }
  // The whole run: mu, q Sigma from step 0, then each segment's mu and q covariance.
  std::vector<HumanSegment> schedule() const {
    std::vector<HumanSegment> out{HumanSegment{0, mu, sigma()}};
    for (const auto& s : segments) out.push_back(HumanSegment{s.from_step, s.mu, scale * s.sigma});
    return out;
  }
};

// Where the robot settings of a run came from (config/sections/robot.cpp), for the
// resolved dump: the preset applied ("none" for none) and, per robot.* key the config did
// not give, "preset NAME" or "from the URDF" (a key absent here took the built-in default).
struct RobotOrigins {
  std::string preset = "none";
  std::map<std::string, std::string> of;
};

// One fully resolved run configuration: one grid point of the sweep.
struct RunSettings {
  RobotSpec robot;
  RobotState initial;                    // theta(0) and base(0)
  RobotOrigins robot_origins;
  SimulationSettings simulation;
  ControllerSettings controller;
  // The `controllers:` section at this grid point, in file order (their keys may be swept;
  // names, order and kinds are the same at every point).
  std::vector<ControllerSpec> controllers;
  HumanSettings human;
  std::string trajectory;                // name, a key of `trajectories`
  std::filesystem::path trajectory_file; // resolved path of that trajectory ("" for a shape)
  // Set when that trajectory is a shipped shape placed at the robot's start (trajectories.
  // NAME: {shape: ...}); the run makes it with simulation.steps and tau.
  std::optional<ShapePlacement> trajectory_shape;
};

struct OutputSettings {
  std::filesystem::path directory;  // resolved
  bool per_step = false;            // OUT/steps/<point>_<controller>.csv
  bool trials = false;              // OUT/trials.csv, one row per trial
  std::optional<std::filesystem::path> reference;  // published table to compare with
};

// One value of one sweep axis, kept as the text the user wrote (for the table).
struct GridCoordinate {
  std::string key;    // e.g. "controller.Q"
  std::string value;  // e.g. "10000"
  // The value by its typed value, whatever its spelling (10000, 1e4, 10000.0): the digest
  // the config layer makes of it (config/identity.hpp), which the point's independent
  // draws depend on.
  std::string canonical;
};

struct GridPoint {
  int index = 0;
  std::vector<GridCoordinate> coordinates;  // one per axis, in axis order
  RunSettings settings;
};

struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
};

// human.draws: whether trial k draws the same standard normals at every grid point (common
// random numbers) or its own at each point (from the point's labels as well as k).
enum class HumanDraws { common, independent };

struct Experiment {
  std::filesystem::path config_file;
  std::uint64_t seed = 1;
  int trials = 1;
  HumanDraws draws = HumanDraws::common;
  std::vector<SweepAxis> axes;   // the grid is their product, first axis outermost
  std::vector<GridPoint> grid;
  std::vector<std::string> controller_names;  // in file order, as in every grid point
  std::size_t baseline = 0;                   // index into controller_names (`baseline:`)
  // The per-trial measures of the grid's plants (table_measures in experiment/results.hpp,
  // set once by the config layer): the measure columns of trials.csv and table.csv.
  std::vector<std::string> measures;
  OutputSettings output;
  std::string resolved;          // the resolved config as YAML, defaults marked
  // What decides the numbers and the files, key by key; set by the config layer from the
  // settings above (config/identity.hpp), compared by `uampc merge`.
  ExperimentIdentity identity;
  // Every file the experiment read, each once, in the order first read: the config file,
  // then the files its keys name (config/identity.hpp), by the SHA-256 of their bytes.
  std::vector<InputFile> inputs;
};

}  // namespace uampc

namespace uampc {

// Default initial configuration: the arm reaching forward and down, tip 0.96 m ahead at
// 0.41 m height with roll = pitch = yaw = 0 (lift + elbow + wrist flex sum to zero, rolls
// and pan at zero), elbow and wrist bent well away from the aligned-roll singularities.
// Low on purpose: the paper's human drifts 400 mu_z = 0.84 m upwards in a run, and with
// the gripper level (pitch 0) and the torso down the tip cannot rise above about 1.46 m.
inline RobotState default_initial_state() {
  RobotState x;
  x.theta << 0.0, 0.0, 0.3, 0.0, 0.7, 0.0, -1.0, 0.0;
  x.base.setZero();
  return x;
}

}  // namespace uampc
