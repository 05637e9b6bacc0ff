// Expand an experiment into jobs and simulate them: every controller on the same human
// realisation, trials grouped in fixed blocks, results handed on in job order so that
// every reduction is bitwise the same for any thread count or sharding.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "controllers/registry.hpp"
#include "experiment/experiment.hpp"
#include "experiment/results.hpp"
#include "experiment/simulate.hpp"
#include "plants/plant.hpp"

namespace uampc {

// Trials per job. Fixed (not derived from the thread count) so that the order in which
// statistics are merged never depends on how the work was scheduled.
inline constexpr int kTrialsPerBlock = 64;

struct Job {
  std::size_t index = 0;
  int point = 0;
  int first_trial = 0;
  int trials = 0;
};
// Point-major: all blocks of grid point 0, then point 1, ...
std::vector<Job> expand_jobs(const Experiment& e);

// --shard i/n, 1 <= i <= n: the i-th of n contiguous, disjoint parts of the job list.
struct Shard {
  int index = 1;
  int count = 1;
};
Shard parse_shard(const std::string& text);  // throws a usage Error
struct JobRange {
  std::size_t begin = 0, end = 0;
};
JobRange shard_range(std::size_t jobs, Shard s);

// Everything a worker needs for one grid point, loaded and checked once.
struct PreparedPoint {
  const GridPoint* point = nullptr;
  Robot robot;
  Trajectory nominal;
  std::optional<HumanPath> replay;
  LoopSettings loop;
  ControllerContext context;  // what the controllers' factories see at this point
  // The plant's per-trial measure k is the experiment's measure measure_slot[k]
  // (Experiment::measures, the union over the grid's plants).
  std::vector<std::size_t> measure_slot;
};
std::vector<PreparedPoint> prepare_points(const Experiment& e);

// The human realisation of one trial. With human.draws: common its seed depends on (seed,
// trial) only, so every grid point sees the same draws for a given trial (common random
// numbers across Q, q and trajectories); with independent, on the point's labels too. A
// one-point run from `--set` reproduces its row of the grid either way.
HumanPath human_for_trial(const Experiment& e, const PreparedPoint& p, int trial);
// The stream of a point's draws (derive_seed's third argument): 0 under common draws;
// under independent ones a digest of every label of the point, each axis by its typed value
// (GridCoordinate::canonical), not by how it was spelt.
std::uint64_t draw_stream(const Experiment& e, const GridPoint& gp);

// The controllers of one point, built from their specs, in file order.
std::vector<std::unique_ptr<Controller>> make_controllers(const PreparedPoint& p);

// The point's plant (robot.plant), on the point's kinematics: one per worker, as the
// controllers; it keeps a reference to p.robot.
std::unique_ptr<Plant> make_plant(const PreparedPoint& p);

// Runs every controller on one trial's human, each on `plant` (reset per run): costs[i]
// for controller i. traces[i] is filled when `traces` is given (sized to the controllers).
// A figure that is not finite (a cost part, a plant measure) is a run Error naming the
// point, the trial and the controller; a stop request (`stop`, read once per step) throws
// StopRequested.
TrialCosts run_trial(const PreparedPoint& p, std::span<const std::unique_ptr<Controller>> controllers, Plant& plant,
                     int trial, const HumanPath& human, std::vector<Trace>* traces = nullptr,
                     const std::atomic<bool>* stop = nullptr);

struct RunOptions {
  int threads = 0;           // 0: all cores
  std::optional<JobRange> range;  // default: every job
  bool trials = false;       // hand every trial's costs to the sink
  bool traces = false;       // hand every trial's per-step traces to the sink
  bool keep_blocks = false;  // keep each job's statistics in Results::blocks (shards)
  // Jobs finished by an earlier run (--resume), indexed by job: not run and not folded
  // (Results::table holds only the jobs this run ran); the progress counts them as done.
  const std::vector<bool>* skip = nullptr;
  const std::atomic<bool>* stop = nullptr;
  std::function<void(std::size_t done, std::size_t total)> progress;
};

// What `uampc run` does apart from reading the command line and publishing: runs the
// jobs of options.range on a pool of threads and folds them in job order. Rows and traces
// go to `sink` when asked for. Throws a run Error when stopped or when a run fails.
Results run_experiment(const Experiment& e, const RunOptions& options, RunSink* sink = nullptr);

}  // namespace uampc
