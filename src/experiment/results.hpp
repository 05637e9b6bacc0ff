// What a run produces, before anything is formatted or written: per grid point the
// statistics of every controller's total cost and of each paired difference with the
// baseline, and the sink through which per-trial rows and per-step traces leave the
// runner. The output layer formats these; nothing here writes a file.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "experiment/experiment.hpp"
#include "experiment/quantiles.hpp"
#include "experiment/simulate.hpp"
#include "experiment/stats.hpp"
#include "world/human.hpp"

namespace uampc {

// The parts of a trial's outcome that the tables break the total cost into: tracking and
// effort (which add up to the cost), and the error sizes in metres and radians.
enum class Part : std::size_t { tracking, effort, rms_position_error, max_position_error, rms_orientation_error };
inline constexpr std::size_t kPartCount = 5;
inline constexpr std::array<const char*, kPartCount> kPartNames = {
    "tracking", "effort", "rms_position_error", "max_position_error", "rms_orientation_error"};
double part_value(const TrialOutcome& o, Part p);

struct PartStats {
  RunningStats stats;
  QuantileSketch quantiles;
};

// The statistics of one grid point (or of one block of its trials). Controllers are
// indexed in file order; the paired vectors are indexed by the non-baseline controllers
// in file order (see `others`). All controllers run on the same human draws, so every
// difference is paired.
struct PointStats {
  std::size_t baseline = 0;
  std::vector<std::size_t> others;      // indices of the non-baseline controllers
  std::vector<RunningStats> cost;       // per controller: C_total
  std::vector<QuantileSketch> cost_q;   // per controller
  std::vector<RunningStats> diff;       // per other controller: baseline - controller
  std::vector<QuantileSketch> diff_q;   // per other controller
  std::vector<std::int64_t> wins;       // per other controller: trials with controller < baseline
  std::vector<RunningStats> limited;    // per controller: steps in which a plant limit acted
  std::vector<std::int64_t> unreachable;  // per controller: trials flagged unreachable
  // From the trials' outcomes, indexed by Part: per controller (file order) each part's
  // statistics and quantiles, and per other controller the paired baseline - controller.
  // Trials added without outcomes leave them out (so they stay empty when no trial has one).
  std::vector<std::array<PartStats, kPartCount>> parts;
  std::vector<std::array<RunningStats, kPartCount>> part_diff;
  // The plant's per-trial measures, indexed by Table::measures: per controller each
  // measure's statistics and quantiles, and per other controller the paired baseline -
  // controller and the trials in which the controller's value is below the baseline's.
  // A measure the point's plant does not declare (NaN in the outcomes) stays empty.
  std::vector<std::vector<PartStats>> measure;
  std::vector<std::vector<RunningStats>> measure_diff;
  std::vector<std::vector<std::int64_t>> measure_lower;

  PointStats() = default;
  PointStats(std::size_t controllers, std::size_t baseline_index, std::size_t measures = 0);
  // One trial: a cost per controller, and (when given) each controller's run outcome, one
  // per controller (another count: std::invalid_argument).
  void add(std::span<const double> costs, std::span<const TrialOutcome> outcomes = {});
  void merge(const PointStats& other);      // other's trials after this one's
  std::int64_t trials() const { return cost.empty() ? 0 : cost.front().n; }
  double win_fraction(std::size_t other) const;  // NaN without trials
  double unreachable_fraction(std::size_t controller) const;  // NaN without trials
  // The fraction of the measure's paired trials in which controller `other` is below the
  // baseline; NaN without any.
  double measure_lower_fraction(std::size_t other, std::size_t measure) const;
};

struct TableRow {
  std::vector<std::string> labels;  // trajectory, Q, q, then any other sweep axes
  PointStats stats;
};

// The experiment's table: one row per grid point, in grid order.
struct Table {
  std::vector<std::string> label_header;
  std::vector<std::string> controllers;  // names in file order
  std::size_t baseline = 0;
  // The plants' per-trial measures: the names any grid point's plant declares
  // (plant_measures), in the order the grid first meets them.
  std::vector<std::string> measures;
  std::vector<TableRow> rows;
};

// A statistic that is not finite (costs beyond double precision: the variance of costs of
// 1e300 overflows) is a failed run, not a blank cell: throws a run Error naming the grid
// point and the controller. Blank cells mean only "undefined for one trial".
void require_finite_statistics(const Table& t);

// The rows of an experiment's table with labels filled in and empty statistics.
Table make_table(const Experiment& e);
// The same without rows: the label header, the controllers, the baseline and the measures,
// which are what the outputs' names are built from (output/names.hpp).
Table make_layout(const Experiment& e);
// The names any grid point's plant declares as per-trial measures (plant_measures), in the
// order the grid first meets them: what the config layer sets as Experiment::measures.
std::vector<std::string> table_measures(const Experiment& e);
// A grid point's labels: trajectory, Q, q, then the value of every other sweep axis.
std::vector<std::string> point_labels(const GridPoint& gp);
// The axes that have their own column whether swept or not: trajectory, controller.Q and
// human.scale (their labels are written from the typed settings).
bool is_named_axis(const std::string& key);
// Q as the scalar when it is a multiple of the identity, else its diagonal or full matrix.
std::string format_weight(const Mat6& Q);

// One trial's costs, one per controller in file order, and what each run did.
struct TrialCosts {
  int point = 0;
  int trial = 0;
  std::vector<double> cost;
  std::vector<TrialOutcome> outcome;  // empty, or one per controller
};

// One controller's per-step trace of one trial.
struct ControllerTrace {
  const std::string* name = nullptr;
  const Trace* steps = nullptr;
};

// Where rows and traces go while a run proceeds (the publish stage implements it).
class RunSink {
 public:
  virtual ~RunSink() = default;
  // In job order, one call at a time: the trials of one finished job (RunOptions::trials).
  virtual void trials(std::span<const TrialCosts> rows) { (void)rows; }
  // In job order, one call at a time, after its trials(): job `job`, a block of trials of
  // grid point `point`, finished with these statistics.
  virtual void finished(std::size_t job, int point, const PointStats& stats) { (void)job, (void)point, (void)stats; }
  // From the worker threads, concurrently (so implementations must be thread safe): the
  // human and every controller's trace of one trial (RunOptions::traces).
  virtual void traces(int point, int trial, const HumanPath& human, std::span<const ControllerTrace> traces) {
    (void)point, (void)trial, (void)human, (void)traces;
  }
};

// The statistics of one job (a block of trials of one point), for shard results.
struct JobBlock {
  int point = 0;
  PointStats stats;
};

struct Results {
  Table table;                  // the blocks of the run's range folded in job order
  std::vector<JobBlock> blocks;  // every job of the range, in job order (RunOptions::keep_blocks)
  std::size_t total_jobs = 0;    // of the whole experiment
  std::size_t first_job = 0, end_job = 0;  // the range that ran
  int threads = 0;               // worker threads used
};

}  // namespace uampc
