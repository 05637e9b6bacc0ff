// Expand an experiment into jobs and simulate them: BHU and N-BHU on the same human
// realisation, trials grouped in fixed blocks, results handed on in job order so that
// every reduction is bitwise the same for any thread count or sharding.
#pragma once

#include <atomic>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "controllers/registry.hpp"
#include "experiment/experiment.hpp"
#include "experiment/simulate.hpp"
#include "experiment/stats.hpp"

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
};
std::vector<PreparedPoint> prepare_points(const Experiment& e);

struct TrialResult {
  int point = 0;
  int trial = 0;
  double bhu = 0.0;
  double nbhu = 0.0;
};

struct JobResult {
  std::size_t job = 0;
  int point = 0;
  PairedStats stats;
  std::vector<TrialResult> trials;  // only when RunOptions::keep_trials
};

// The human realisation of one trial. Its seed depends on (seed, trial) only, so every
// grid point sees the same draws for a given trial (common random numbers across Q, q
// and trajectories) and a one-point run from `--set` reproduces its row of the grid.
HumanPath human_for_trial(const Experiment& e, const PreparedPoint& p, int trial);

// Runs BHU and N-BHU on one trial's human; traces are filled when given.
TrialResult run_trial(const Experiment& e, const PreparedPoint& p, int trial, const HumanPath& human,
                      std::vector<StepRecord>* bhu_trace = nullptr,
                      std::vector<StepRecord>* nbhu_trace = nullptr);

struct RunOptions {
  int threads = 0;  // 0: all cores
  bool keep_trials = false;
  std::filesystem::path steps_dir;  // non-empty: write per-step CSVs there
  const std::atomic<bool>* stop = nullptr;
  std::function<void(std::size_t done, std::size_t total)> progress;
};

// Runs jobs[range] on a pool of threads and hands each result to `sink` in job order
// (sink is called from one thread at a time). Throws a run Error when stopped.
void run_jobs(const Experiment& e, const std::vector<PreparedPoint>& points,
              const std::vector<Job>& jobs, JobRange range, const RunOptions& options,
              const std::function<void(JobResult&&)>& sink);

}  // namespace uampc
