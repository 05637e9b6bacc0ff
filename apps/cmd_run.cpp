// uampc run CONFIG: the whole pipeline, read top to bottom.
//   YAML --load_experiment--> Experiment --run_experiment--> Results (jobs folded in job
//        order; rows and traces through the sink) --publish--> OUT/*.csv, manifest
#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <optional>

#include <fmt/format.h>

#include "commands.hpp"
#include "config/config.hpp"
#include "error.hpp"
#include "experiment/runner.hpp"
#include "output/compare.hpp"
#include "output/output.hpp"
#include "output/provenance.hpp"
#include "output/publish.hpp"
#include "output/resume.hpp"
#include "output/shard.hpp"
#include "progress.hpp"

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
  bool out_given = false;
  bool quiet = false;
  bool force = false;
  bool resume = false;
};

int run(const RunArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  const std::string started = utc_now();
  std::vector<Override> overrides;
  for (const auto& s : a.sets) overrides.push_back(parse_override(s));
  if (a.trials_given) {
    if (a.trials < 1) throw usage_error("--trials must be an integer >= 1, got {}", a.trials);
    overrides.push_back(Override{"trials", std::to_string(a.trials)});
  }
  if (a.threads < 0) throw usage_error("--threads must be >= 1 (or 0 for all cores), got {}", a.threads);
  const bool sharded = !a.shard.empty();
  const Shard shard = sharded ? parse_shard(a.shard) : Shard{};

  if (a.out_given && a.out.empty()) throw usage_error("--out must name a directory, got ''");
  if (sharded && a.resume)
    throw usage_error("--resume continues an unsharded run; a sharded run continues by running its missing "
                      "shards again (uampc merge names them)");

  const Experiment e = load_experiment(a.config, overrides);
  const std::filesystem::path out_dir = a.out_given ? std::filesystem::path(a.out) : e.output.directory;
  // What the outputs need is checked before computing: the published table to compare
  // with, the size of the work and of the outputs, and a directory that can be written
  // and that no other run is writing.
  if (e.output.reference) {
    check_comparable(make_table(e));
    if (!sharded) read_reference_table(*e.output.reference);
  }
  std::optional<JobRange> range;
  if (sharded) range = shard_range(expand_jobs(e).size(), shard);
  if (!a.force) check_output_limits(estimate_outputs(e, range, sharded));
  // Unsharded: every file goes into a staging directory, published at the end as a whole.
  // Sharded: parallel shards share OUT and each adds its own files there.
  OutputDirectory unit(out_dir, sharded ? OutputDirectory::Mode::shared : OutputDirectory::Mode::replace);

  // Ctrl-C, SIGTERM, SIGHUP or SIGQUIT: stop the jobs within a step (the unfinished ones
  // are dropped, the finished ones kept); nothing half-written stays.
  g_stop = false;
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) std::signal(sig, on_signal);

  RunOptions opts;
  opts.threads = a.threads;
  opts.trials = e.output.trials;
  opts.traces = e.output.per_step;
  opts.keep_blocks = sharded;
  opts.stop = &g_stop;
  opts.range = range;
  Progress progress(!a.quiet);
  opts.progress = [&progress](std::size_t done, std::size_t total) { progress.update(done, total); };

  const Table layout = make_table(e);
  if (sharded) {
    ShardSink sink(out_dir, layout, e.output.per_step);
    Results r;
    try {
      r = run_experiment(e, opts, &sink);
    } catch (const Error& err) {
      // The per-step files of the jobs that ran are already in OUT/steps.
      if (!e.output.per_step) throw;
      throw Error(err.kind(), fmt::format("{} (no shard result was written; the per-step files of the jobs "
                                          "that ran stay in {})",
                                          err.what(), (out_dir / "steps").string()));
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const auto file = shard_file_name(out_dir, shard);
    write_file_atomic(file, format_shard(make_shard_result(e, r, shard, sink.take_rows(),
                                                           RunPlace{host_name(), os_description(), started, utc_now()})));
    std::cout << fmt::format("wrote {} (jobs {}..{} of {}) in {:.2f} s\n", file.string(), r.first_job, r.end_job,
                             r.total_jobs, wall);
    return 0;
  }
  // Every finished job is kept as a piece beside OUT, so that an interrupted run can be
  // continued with --resume; the outputs are assembled from the pieces in job order.
  JobPieces pieces(unit.beside("pieces"), e, a.resume, std::cerr);
  opts.skip = &pieces.done();
  Results r;
  try {
    PieceSink sink(pieces, layout, e.output.per_step);
    r = run_experiment(e, opts, &sink);
  } catch (const Error& err) {
    const std::string as_was = err.states_nothing_written()
                                   ? std::string(err.what())
                                   : fmt::format("{} (nothing was written; {} is as it was)", err.what(), out_dir.string());
    if (!g_stop || pieces.count() == 0) {
      pieces.remove();
      throw Error(err.kind(), as_was);
    }
    throw Error(err.kind(), fmt::format("{}; the {} finished jobs are kept: run the same command with --resume to "
                                        "continue from them",
                                        as_was, pieces.count()));
  } catch (...) {
    // Not a uampc Error (an internal failure): the pieces go as for any failed run.
    if (!g_stop || pieces.count() == 0) pieces.remove();
    throw;
  }
  // Every job is finished and kept: a failure from here on (a file added to OUT while the
  // run computed, a full disk) leaves the pieces, their per-step files with them, for --resume.
  const auto kept = [&pieces](const Error& err) {
    return Error(err.kind(), fmt::format("{}; the {} finished jobs are kept: once that is resolved, run the same "
                                         "command with --resume to publish them",
                                         err.what(), pieces.count()));
  };
  Table table;
  try {
    table = pieces.assemble(unit.dir());
  } catch (const Error& err) {
    throw kept(err);  // a piece that cannot be read back is dropped by --resume and its job run again
  }
  try {
    require_finite_statistics(table);
  } catch (const Error&) {
    pieces.remove();  // resuming would fail the same way
    throw;
  }
  try {
    // The per-step files join the outputs when they are published, and stay with the
    // pieces when publishing fails.
    if (e.output.per_step) unit.bring(pieces.steps_dir(), "steps");
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::string reference = e.output.reference ? e.output.reference->string() : std::string();
    RunInfo info{"run", e.config_file.string(), e.resolved, reference, e.seed, wall, r.threads, "",
                 command_line(), out_dir.string(), ""};
    info.inputs = e.inputs;
    info.started = started;
    if (pieces.resumed() > 0)
      info.resumed = fmt::format("{} of {} jobs from an interrupted run", pieces.resumed(), pieces.done().size());
    publish(unit, table, info, std::cout);
  } catch (const Error& err) {
    throw kept(err);
  }
  pieces.remove();
  return 0;
}

}  // namespace

Command add_run(CLI::App& root) {
  auto args = std::make_shared<RunArgs>();
  auto* sub = root.add_subcommand("run", "Run an experiment: its controllers' closed loops over its grid");
  sub->add_option("config", args->config, "Experiment YAML file")->required();
  sub->add_option("--set", args->sets, "Override a config key: key.path=value (repeatable)");
  auto* trials = sub->add_option("--trials", args->trials, "Monte Carlo trials per grid point (overrides `trials`)");
  sub->add_option("--threads", args->threads, "Worker threads (default: all cores)");
  sub->add_option("--shard", args->shard, "Run only part i of n of the job list: i/n, 1 <= i <= n");
  sub->add_option("--out", args->out, "Output directory (overrides output.directory)");
  sub->add_flag("--quiet,-q", args->quiet, "No progress line on stderr");
  sub->add_flag("--resume", args->resume,
                "Continue an interrupted run of the same experiment into the same output directory from the "
                "jobs it finished");
  sub->add_flag("--force", args->force, "Run even when the work or the outputs exceed the limits (docs/outputs.md)");
  return {sub, [args, trials, out = sub->get_option("--out")] {
            args->trials_given = trials->count() > 0;
            args->out_given = out->count() > 0;
            return run(*args);
          }};
}

}  // namespace uampc::app
