// Resumable runs. While an unsharded run proceeds, every finished job is kept as a
// verified piece (output/shard.hpp: its exact statistics, its trial rows, a checksum) in
// `<parent>/.<name>.pieces/` beside the output directory, its per-step files in that
// directory's steps/. The outputs are then assembled from the pieces in job order, which
// is the order an uninterrupted run folds its jobs in, so that a run continued with
// `--resume` publishes the very bytes an uninterrupted one would. The pieces live under the
// output directory's lock and are removed once the outputs are published.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "experiment/experiment.hpp"
#include "experiment/results.hpp"
#include "experiment/runner.hpp"
#include "output/publish.hpp"

namespace uampc {

class JobPieces {
 public:
  // `dir` is where the pieces of the output directory live (OutputDirectory::beside
  // ("pieces")); the caller holds that directory's lock. With `resume`, the pieces an
  // earlier run of the same experiment left there are kept: pieces that fail their
  // checks (a damaged file, a per-step file missing) are dropped with a note to `notes`
  // and their jobs run again; pieces of another experiment, or of another uampc build,
  // are a usage Error naming what differs, and nothing is touched. Without `resume`, what
  // an earlier run left there is removed (with a note). Then the record of what the
  // pieces belong to is written.
  JobPieces(std::filesystem::path dir, const Experiment& e, bool resume, std::ostream& notes);

  const std::filesystem::path& dir() const { return dir_; }
  // Per job: finished (a piece is kept).
  const std::vector<bool>& done() const { return done_; }
  std::size_t count() const;  // pieces kept so far
  std::size_t resumed() const { return resumed_; }  // of them, kept from the earlier run

  // Writes the piece of a finished job (atomically) and marks it done.
  void keep(std::size_t job, const JobBlock& block, const std::string& trial_rows);

  // Once every job is done: folds the pieces in job order into the experiment's table and,
  // into `into`, writes trials.csv from their rows (output.trials). Throws a run Error when
  // a piece cannot be read back; the caller checks that the statistics are finite
  // (require_finite_statistics). The per-step files stay in steps_dir(), for the output
  // directory to bring in when it publishes (OutputDirectory::bring), so that they stay
  // with the pieces when publishing fails.
  Table assemble(const std::filesystem::path& into) const;
  std::filesystem::path steps_dir() const { return dir_ / "steps"; }

  // Removes the pieces (after the outputs are published, or when the run failed).
  void remove();

 private:
  std::filesystem::path piece_file(std::size_t job) const;
  // Whether the piece of `job` is there and passes its checks; else removes it and says why.
  bool load(std::size_t job, std::string& problem);
  std::filesystem::path dir_;
  const Experiment& e_;
  Table layout_;  // make_layout(e_)
  std::vector<Job> jobs_;
  std::vector<bool> done_;
  std::size_t resumed_ = 0;
};

// The sink of an unsharded run: each finished job's statistics and trial rows become its
// piece, per-step files go into the pieces' steps/ as they are written.
class PieceSink final : public RunSink {
 public:
  PieceSink(JobPieces& pieces, const Table& table, bool per_step)
      : pieces_(pieces), table_(table), files_(pieces.dir(), table, false, per_step) {}
  void trials(std::span<const TrialCosts> rows) override;
  void traces(int point, int trial, const HumanPath& human, std::span<const ControllerTrace> traces) override {
    files_.traces(point, trial, human, traces);
  }
  void finished(std::size_t job, int point, const PointStats& stats) override;

 private:
  JobPieces& pieces_;
  const Table& table_;
  FileSink files_;
  std::string rows_;  // of the job being folded
};

}  // namespace uampc
