// uampc run CONFIG: the whole pipeline, read top to bottom.
//   YAML --load_experiment--> Experiment --expand_jobs--> Jobs --run_jobs--> JobResults
//        --fold in job order--> Table --publish--> OUT/*.csv, manifest (atomically)
#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include <fmt/format.h>

#include "commands.hpp"
#include "config/config.hpp"
#include "error.hpp"
#include "output/output.hpp"
#include "progress.hpp"
#include "output/publish.hpp"
#include "output/report.hpp"
#include "experiment/runner.hpp"
#include "output/shard.hpp"

namespace uampc::app {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

struct RunArgs {
  std::string config;
  std::vector<std::string> sets;
  int trials = 0;
  bool trials_given = false;
  int threads = 0;
  std::string shard;
  std::string out;
  bool quiet = false;
};

int run(const RunArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<Override> overrides;
  for (const auto& s : a.sets) overrides.push_back(parse_override(s));
  if (a.trials_given) {
    if (a.trials < 1) throw usage_error("--trials must be an integer >= 1, got {}", a.trials);
    overrides.push_back(Override{"trials", std::to_string(a.trials)});
  }
  if (a.threads < 0) throw usage_error("--threads must be >= 1 (or 0 for all cores), got {}", a.threads);
  const Shard shard = a.shard.empty() ? Shard{} : parse_shard(a.shard);

  const Experiment e = load_experiment(a.config, overrides);
  const std::filesystem::path out_dir = a.out.empty() ? e.output.directory : std::filesystem::path(a.out);
  const std::vector<PreparedPoint> points = prepare_points(e);
  const std::vector<Job> jobs = expand_jobs(e);
  const JobRange range = a.shard.empty() ? JobRange{0, jobs.size()} : shard_range(jobs.size(), shard);

  // Ctrl-C or SIGTERM: stop handing out jobs; nothing half-written stays behind.
  g_stop = false;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  Table table = make_table(e);
  const bool keep_trials = e.output.trials;
  std::optional<AtomicFile> trials_file;
  std::string trial_rows;  // for a shard result
  std::vector<std::pair<int, PairedStats>> blocks;
  if (keep_trials && a.shard.empty()) {
    trials_file.emplace(out_dir / "trials.csv");
    trials_file->stream() << trials_csv_header(table);
  }

  RunOptions opts;
  opts.threads = a.threads;
  opts.keep_trials = keep_trials;
  opts.stop = &g_stop;
  if (e.output.per_step) opts.steps_dir = out_dir / "steps";
  Progress progress(!a.quiet);
  opts.progress = [&progress](std::size_t done, std::size_t total) { progress.update(done, total); };

  run_jobs(e, points, jobs, range, opts, [&](JobResult&& r) {
    std::string rows;
    for (const auto& t : r.trials) rows += format_trial_row(table, t.point, t.trial, t.bhu, t.nbhu);
    if (a.shard.empty()) {
      table.rows[static_cast<std::size_t>(r.point)].stats.merge(r.stats);
      if (trials_file) trials_file->stream() << rows;
    } else {
      blocks.emplace_back(r.point, r.stats);
      trial_rows += rows;
    }
  });
  const int threads = opts.threads > 0 ? opts.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const std::string reference = e.output.reference ? e.output.reference->string() : std::string();
  if (!a.shard.empty()) {
    ShardResult s;
    s.fingerprint = experiment_fingerprint(e.resolved);
    s.shard = shard;
    s.total_jobs = jobs.size();
    s.range = range;
    s.config_file = e.config_file.string();
    s.reference = reference;
    s.resolved = e.resolved;
    s.label_header = table.label_header;
    for (const auto& row : table.rows) s.labels.push_back(row.labels);
    s.blocks = std::move(blocks);
    s.has_trials = keep_trials;
    s.trial_rows = std::move(trial_rows);
    const auto file = shard_file_name(out_dir, shard);
    write_file_atomic(file, format_shard(s));
    std::cout << fmt::format("wrote {} (jobs {}..{} of {}) in {:.2f} s\n", file.string(), range.begin,
                             range.end, jobs.size(), wall);
    return 0;
  }
  if (trials_file) trials_file->commit();
  RunInfo info{"run", e.config_file.string(), e.resolved, reference, e.seed, wall, threads, ""};
  publish(out_dir, table, info, std::cout);
  return 0;
}

}  // namespace

Command add_run(CLI::App& root) {
  auto args = std::make_shared<RunArgs>();
  auto* sub = root.add_subcommand("run", "Run an experiment: BHU and N-BHU closed loops over its grid");
  sub->add_option("config", args->config, "Experiment YAML file")->required();
  sub->add_option("--set", args->sets, "Override a config key: key.path=value (repeatable)");
  auto* trials = sub->add_option("--trials", args->trials, "Monte Carlo trials per grid point (overrides `trials`)");
  sub->add_option("--threads", args->threads, "Worker threads (default: all cores)");
  sub->add_option("--shard", args->shard, "Run only part i of n of the job list: i/n, 1 <= i <= n");
  sub->add_option("--out", args->out, "Output directory (overrides output.directory)");
  sub->add_flag("--quiet,-q", args->quiet, "No progress line on stderr");
  return {sub, [args, trials] {
            args->trials_given = trials->count() > 0;
            return run(*args);
          }};
}

}  // namespace uampc::app
