#include "experiment/runner.hpp"

#include <algorithm>
#include <charconv>
#include <condition_variable>
#include <exception>
#include <map>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "error.hpp"
#include "numbers.hpp"
#include "output/output.hpp"
#include "world/random.hpp"
#include "output/report.hpp"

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
  for (const auto& gp : e.grid) {
    const RunSettings& rs = gp.settings;
    PreparedPoint p{&gp, Robot::load(rs.robot), read_trajectory(rs.trajectory_file, rs.trajectory),
                    std::nullopt, LoopSettings{}, HumanBelief{}};
    if (rs.human.replay) p.replay = read_human_path(*rs.human.replay);
    p.loop.steps = rs.simulation.steps;
    p.loop.tau = rs.simulation.tau;
    p.loop.horizon = rs.controller.horizon;
    p.loop.score = rs.controller.weights;
    p.belief.mu = rs.human.mu;
    p.belief.sigma = rs.human.sigma();
    points.push_back(std::move(p));
  }
  return points;
}

HumanPath human_for_trial(const Experiment& e, const PreparedPoint& p, int trial) {
  if (p.replay) return *p.replay;
  const HumanSettings& hs = p.point->settings.human;
  return sample_human(hs.process, hs.mu, hs.sigma(), p.loop.steps,
                      derive_seed(e.seed, static_cast<std::uint64_t>(trial)));
}

TrialResult run_trial(const Experiment&, const PreparedPoint& p, int trial, const HumanPath& human,
                      std::vector<StepRecord>* bhu_trace, std::vector<StepRecord>* nbhu_trace) {
  const RunSettings& rs = p.point->settings;
  UaMpcController bhu("bhu", rs.controller.weights, p.belief);
  UaMpcController nbhu("nbhu", rs.controller.weights, HumanBelief{});
  TrialResult r;
  r.point = p.point->index;
  r.trial = trial;
  r.bhu = simulate(p.robot, rs.initial, p.nominal, human, p.loop, bhu, bhu_trace);
  r.nbhu = simulate(p.robot, rs.initial, p.nominal, human, p.loop, nbhu, nbhu_trace);
  return r;
}

namespace {

JobResult run_job(const Experiment& e, const std::vector<PreparedPoint>& points, const Job& job,
                  const RunOptions& options) {
  const PreparedPoint& p = points[static_cast<std::size_t>(job.point)];
  JobResult out;
  out.job = job.index;
  out.point = job.point;
  std::vector<StepRecord> bhu_trace, nbhu_trace;
  const bool steps = !options.steps_dir.empty();
  for (int trial = job.first_trial; trial < job.first_trial + job.trials; ++trial) {
    const HumanPath human = human_for_trial(e, p, trial);
    const TrialResult r = run_trial(e, p, trial, human, steps ? &bhu_trace : nullptr,
                                    steps ? &nbhu_trace : nullptr);
    out.stats.add(r.bhu, r.nbhu);
    if (options.keep_trials) out.trials.push_back(r);
    if (steps) {
      // The human of the run too, in the replay format, so that it can be replayed.
      const auto stem = fmt::format("point{:03}_trial{:05}", job.point, trial);
      write_file_atomic(options.steps_dir / (stem + "_bhu.csv"), format_steps_csv(bhu_trace));
      write_file_atomic(options.steps_dir / (stem + "_nbhu.csv"), format_steps_csv(nbhu_trace));
      write_file_atomic(options.steps_dir / (stem + "_human.csv"), format_human_path(human));
    }
  }
  return out;
}

}  // namespace

void run_jobs(const Experiment& e, const std::vector<PreparedPoint>& points,
              const std::vector<Job>& jobs, JobRange range, const RunOptions& options,
              const std::function<void(JobResult&&)>& sink) {
  const std::size_t total = range.end - range.begin;
  int threads = options.threads > 0 ? options.threads
                                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads), std::max<std::size_t>(total, 1)));
  // Workers may run at most `window` jobs ahead of the oldest unfinished one, so the
  // reorder buffer (and memory) stays bounded whatever the trial count.
  const std::size_t window = 4 * static_cast<std::size_t>(threads);

  std::mutex mutex;
  std::condition_variable cv;
  std::size_t next = range.begin;     // next job to hand out
  std::size_t emitted = range.begin;  // next job to pass to the sink
  std::map<std::size_t, JobResult> pending;
  std::exception_ptr failure;
  bool stopped = false;

  auto should_stop = [&] { return failure || (options.stop && options.stop->load()); };

  auto worker = [&] {
    for (;;) {
      std::size_t j;
      {
        std::unique_lock lock(mutex);
        cv.wait(lock, [&] { return next >= range.end || next < emitted + window || should_stop(); });
        if (next >= range.end || should_stop()) return;
        j = next++;
      }
      try {
        JobResult r = run_job(e, points, jobs[j], options);
        std::unique_lock lock(mutex);
        pending.emplace(j, std::move(r));
        while (!pending.empty() && pending.begin()->first == emitted && !failure) {
          sink(std::move(pending.begin()->second));
          pending.erase(pending.begin());
          ++emitted;
          if (options.progress) options.progress(emitted - range.begin, total);
        }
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
  stopped = emitted < range.end;
  if (stopped) throw run_error("interrupted after {} of {} jobs; nothing was written", emitted - range.begin, total);
}

}  // namespace uampc
