#include "experiment/runner.hpp"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

#include "error.hpp"
#include "experiment/fingerprint.hpp"
#include "numbers.hpp"
#include "world/random.hpp"

namespace uampc {

std::vector<Job> expand_jobs(const Experiment& e) {
  std::vector<Job> jobs;
  for (const auto& gp : e.grid) {
    for (int first = 0; first < e.trials; first += kTrialsPerBlock) {
      jobs.push_back(Job{jobs.size(), gp.index, first, std::min(kTrialsPerBlock, e.trials - first)});
    }
  }
  return jobs;
}

Shard parse_shard(const std::string& text) {
  Shard s;
  const auto slash = text.find('/');
  auto parse = [&](std::string_view part, int& out) {
    const auto v = parse_integer<int>(part);
    if (v) out = *v;
    return v.has_value();
  };
  if (slash == std::string::npos || !parse(std::string_view(text).substr(0, slash), s.index) ||
      !parse(std::string_view(text).substr(slash + 1), s.count) || s.count < 1 || s.index < 1 ||
      s.index > s.count) {
    throw usage_error("--shard must be i/n with 1 <= i <= n (e.g. 2/3), got '{}'", text);
  }
  return s;
}

JobRange shard_range(std::size_t jobs, Shard s) {
  const auto i = static_cast<std::size_t>(s.index - 1), n = static_cast<std::size_t>(s.count);
  return {jobs * i / n, jobs * (i + 1) / n};
}

std::vector<PreparedPoint> prepare_points(const Experiment& e) {
  std::vector<PreparedPoint> points;
  points.reserve(e.grid.size());
  const std::vector<std::string>& measures = e.measures;
  for (const auto& gp : e.grid) {
    const RunSettings& rs = gp.settings;
    PreparedPoint p{&gp, Robot::load(rs.robot),
                    rs.trajectory_shape ? placed_trajectory(*rs.trajectory_shape, rs.trajectory, rs.simulation.steps,
                                                            rs.simulation.tau)
                                        : read_trajectory(rs.trajectory_file, rs.trajectory),
                    std::nullopt, LoopSettings{}, ControllerContext{}, {}};
    if (rs.human.replay) p.replay = read_human_path(*rs.human.replay);
    p.loop.steps = rs.simulation.steps;
    p.loop.tau = rs.simulation.tau;
    p.loop.score = rs.controller.weights;
    p.loop.unreachable_error = rs.simulation.unreachable_error;
    p.loop.unreachable_steps = rs.simulation.unreachable_steps;
    p.context.weights = rs.controller.weights;
    p.context.horizon = rs.controller.horizon;
    p.context.tau = rs.simulation.tau;
    p.context.model.mu = rs.human.mu;
    p.context.model.sigma = rs.human.sigma();
    p.context.process = rs.human.process;
    p.context.limits = p.robot.limits();
    for (const auto& m : plant_measures(rs.robot)) {
      const auto slot = std::find(measures.begin(), measures.end(), m.name);
      if (slot == measures.end())
        throw std::logic_error(fmt::format("prepare_points: the plant's measure '{}' is not among the experiment's "
                                           "(Experiment::measures: table_measures)",
                                           m.name));
      p.measure_slot.push_back(static_cast<std::size_t>(slot - measures.begin()));
    }
    points.push_back(std::move(p));
    // Every controller and the plant are built once here, so that a kind's own checks (a
    // margin wider than a joint's range, ...) fail before any job runs.
    // An error names the grid point, as a failure during the run does: the same key may be
    // fine at one point and past its bound at another.
    try {
      make_controllers(points.back());
      make_plant(points.back());
    } catch (const Error& ex) {
      if (e.grid.size() == 1) throw;
      std::string where;
      for (const auto& c : gp.coordinates) where += fmt::format(", {} = {}", c.key, c.value);
      throw Error(ex.kind(), fmt::format("grid point {}{}: {}", gp.index, where, ex.what()));
    }
  }
  return points;
}

// The stream of a point's draws: 0 (every point alike) for common draws, else a digest of
// every one of the point's labels, each by its typed value (trajectory, Q and q as the
// table writes them, every other axis by GridCoordinate::canonical), so that a one-point
// run with --set draws as its grid row does however the value is spelt.
std::uint64_t draw_stream(const Experiment& e, const GridPoint& gp) {
  if (e.draws == HumanDraws::common) return 0;
  // point_labels: trajectory, Q, q, then the written value of every other axis, in order.
  std::vector<std::string> labels = point_labels(gp);
  std::size_t at = 3;
  for (const auto& c : gp.coordinates) {
    if (is_named_axis(c.key)) continue;
    if (c.canonical.empty())
      throw std::logic_error(fmt::format("grid point {}: the axis {} has no canonical value", gp.index, c.key));
    labels[at++] = c.canonical;
  }
  std::uint64_t h = kFingerprintStart;
  for (const auto& label : labels) h = fingerprint("\x1f", fingerprint(label, h));
  return h;
}

HumanPath human_for_trial(const Experiment& e, const PreparedPoint& p, int trial) {
  if (p.replay) return *p.replay;
  const HumanSettings& hs = p.point->settings.human;
  return sample_human(hs.process, hs.schedule(), p.loop.steps,
                      derive_seed(e.seed, static_cast<std::uint64_t>(trial), draw_stream(e, *p.point)));
}

std::vector<std::unique_ptr<Controller>> make_controllers(const PreparedPoint& p) {
  std::vector<std::unique_ptr<Controller>> out;
  for (const auto& spec : p.point->settings.controllers) out.push_back(make_controller(spec, p.context));
  return out;
}

std::unique_ptr<Plant> make_plant(const PreparedPoint& p) { return make_plant(p.robot, p.point->settings.robot); }

namespace {

// Every figure a trial adds to the statistics is finite: one that is not (a force that
// overflowed, an unstable plant) is a failure of that run, named, not a statistic.
void require_finite_outcome(const Controller& controller, const Plant& plant, const TrialOutcome& o) {
  const std::pair<const char*, double> parts[] = {{"tracking cost", o.tracking},
                                                  {"effort cost", o.effort},
                                                  {"largest position error", o.max_position_error},
                                                  {"RMS position error", o.rms_position_error},
                                                  {"RMS orientation error", o.rms_orientation_error}};
  for (const auto& [what, value] : parts)
    if (!std::isfinite(value))
      throw run_error("controller '{}': the run's {} is not finite ({})", controller.name(), what, value);
  const DiagnosticList& declared = plant.measures();
  for (std::size_t k = 0; k < declared.size() && k < o.measures.size(); ++k) {
    if (!std::isfinite(o.measures[k]))
      throw run_error("controller '{}': the plant's per-trial measure '{}' is not finite ({}); the plant's "
                      "settings (robot.mujoco.*) may be past what it can simulate",
                      controller.name(), declared[k].name, o.measures[k]);
  }
}

}  // namespace

TrialCosts run_trial(const PreparedPoint& p, std::span<const std::unique_ptr<Controller>> controllers, Plant& plant,
                     int trial, const HumanPath& human, std::vector<Trace>* traces, const std::atomic<bool>* stop) {
  const RunSettings& rs = p.point->settings;
  LoopSettings loop = p.loop;
  loop.stop = stop;
  TrialCosts r;
  r.point = p.point->index;
  r.trial = trial;
  r.cost.resize(controllers.size());
  r.outcome.resize(controllers.size());
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    try {
      r.cost[i] = simulate(p.robot, plant, rs.initial, p.nominal, human, loop, *controllers[i],
                           traces ? &(*traces)[i] : nullptr, &r.outcome[i]);
      require_finite_outcome(*controllers[i], plant, r.outcome[i]);
      // The plant's measures, in the table's order.
      auto& m = r.outcome[i].measures;
      const auto own = m;
      m = TrialOutcome::nan_measures();
      for (std::size_t k = 0; k < p.measure_slot.size(); ++k) m[p.measure_slot[k]] = own[k];
    } catch (const Error& ex) {
      std::string where;
      for (const auto& c : p.point->coordinates) where += fmt::format(", {} = {}", c.key, c.value);
      throw Error(ex.kind(), fmt::format("grid point {}{}, trial {}: {}", r.point, where, trial, ex.what()));
    }
  }
  return r;
}

namespace {

struct JobOutput {
  std::size_t job = 0;
  int point = 0;
  PointStats stats;
  std::vector<TrialCosts> trials;  // only when RunOptions::trials
};

JobOutput run_job(const Experiment& e, const std::vector<PreparedPoint>& points, const Job& job,
                  const RunOptions& options, RunSink* sink) {
  const PreparedPoint& p = points[static_cast<std::size_t>(job.point)];
  const auto controllers = make_controllers(p);
  const auto plant = make_plant(p);
  plant->watch_stop(options.stop);
  JobOutput out;
  out.job = job.index;
  out.point = job.point;
  out.stats = PointStats(controllers.size(), e.baseline, e.measures.size());
  const bool traces = options.traces && sink;
  std::vector<Trace> steps(traces ? controllers.size() : 0);
  std::vector<ControllerTrace> views;
  for (int trial = job.first_trial; trial < job.first_trial + job.trials; ++trial) {
    const HumanPath human = human_for_trial(e, p, trial);
    TrialCosts r = run_trial(p, controllers, *plant, trial, human, traces ? &steps : nullptr, options.stop);
    out.stats.add(r.cost, r.outcome);
    if (traces) {
      views.clear();
      for (std::size_t i = 0; i < controllers.size(); ++i) views.push_back({&controllers[i]->name(), &steps[i]});
      sink->traces(job.point, trial, human, views);
    }
    if (options.trials) out.trials.push_back(std::move(r));
  }
  return out;
}

int thread_count(int requested, std::size_t jobs) {
  int threads = requested > 0 ? requested : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads), std::max<std::size_t>(jobs, 1)));
}

}  // namespace

Results run_experiment(const Experiment& e, const RunOptions& options, RunSink* sink) {
  const std::vector<PreparedPoint> points = prepare_points(e);
  const std::vector<Job> jobs = expand_jobs(e);
  const JobRange range = options.range ? *options.range : JobRange{0, jobs.size()};
  if (options.skip && options.skip->size() != jobs.size())
    throw std::invalid_argument("run_experiment: the skip set does not have one entry per job");
  // The jobs this run computes, in job order: the range without those finished before.
  std::vector<std::size_t> todo;
  for (std::size_t j = range.begin; j < range.end; ++j)
    if (!options.skip || !(*options.skip)[j]) todo.push_back(j);
  const std::size_t total = range.end - range.begin;
  const std::size_t skipped = total - todo.size();
  const int threads = thread_count(options.threads, todo.size());
  // Workers may run at most `window` jobs ahead of the oldest unfinished one, so the
  // reorder buffer (and memory) stays bounded whatever the trial count.
  const std::size_t window = 4 * static_cast<std::size_t>(threads);

  Results results;
  results.table = make_table(e);
  results.total_jobs = jobs.size();
  results.first_job = range.begin;
  results.end_job = range.end;
  results.threads = threads;

  // Positions in `todo`, not job indices.
  std::mutex mutex;
  std::condition_variable cv;
  std::size_t next = 0;     // next job to hand out
  std::size_t emitted = 0;  // next job to fold
  std::map<std::size_t, JobOutput> pending;
  std::exception_ptr failure;

  auto should_stop = [&] { return failure || (options.stop && options.stop->load()); };
  // Called with the mutex held, in job order.
  auto fold = [&](JobOutput&& r) {
    if (sink && options.trials) sink->trials(r.trials);
    if (sink) sink->finished(r.job, r.point, r.stats);
    results.table.rows[static_cast<std::size_t>(r.point)].stats.merge(r.stats);
    if (options.keep_blocks) results.blocks.push_back(JobBlock{r.point, std::move(r.stats)});
  };
  if (options.progress && skipped > 0) options.progress(skipped, total);

  auto worker = [&] {
    for (;;) {
      std::size_t k;
      {
        std::unique_lock lock(mutex);
        cv.wait(lock, [&] { return next >= todo.size() || next < emitted + window || should_stop(); });
        if (next >= todo.size() || should_stop()) return;
        k = next++;
      }
      try {
        JobOutput r = run_job(e, points, jobs[todo[k]], options, sink);
        std::unique_lock lock(mutex);
        pending.emplace(k, std::move(r));
        while (!pending.empty() && pending.begin()->first == emitted && !failure) {
          fold(std::move(pending.begin()->second));
          pending.erase(pending.begin());
          ++emitted;
          if (options.progress) options.progress(skipped + emitted, total);
        }
      } catch (const StopRequested&) {
        // Stopped within the job: it stays unfinished, as the jobs not started do.
        cv.notify_all();
        return;
      } catch (...) {
        std::unique_lock lock(mutex);
        if (!failure) failure = std::current_exception();
      }
      cv.notify_all();
    }
  };

  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  if (emitted < todo.size())
    throw run_error("interrupted after {} of {} jobs; nothing was written", skipped + emitted, total)
        .stating_nothing_written();
  require_finite_statistics(results.table);
  return results;
}

}  // namespace uampc
