// The last stage of the pipeline: write a reduced table and its companions into the
// output directory (each file atomically) and tell the user what was written.
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "experiment/results.hpp"
#include "experiment/runner.hpp"
#include "output/output.hpp"
#include "output/provenance.hpp"
#include "output/report.hpp"

namespace uampc {

struct RunInfo {
  std::string command;      // "run" or "merge"
  std::string config_file;
  std::string resolved;     // resolved experiment YAML
  std::string reference;    // published table to compare with, or empty
  std::uint64_t seed = 0;
  double wall_seconds = 0.0;
  int threads = 0;
  std::string shards;       // e.g. "3 shards merged", or empty
  std::vector<std::string> argv;  // the full command line, or empty
  std::string output_directory;   // where the outputs were published, or empty
  std::string resumed;            // e.g. "120 of 288 jobs from an interrupted run", or empty
  // Provenance (docs/outputs.md): the files read (a merge: the experiment's, as its first
  // shard read them, then the shard results), when this process started (utc_time) and
  // finished (publish() takes the time when empty), and for a merge where and when each
  // shard ran ("i/n" and its place).
  // (Initialised here, so that the callers' shorter initialiser lists stay complete.)
  std::vector<InputFile> inputs{};
  std::string started{}, finished{};
  std::vector<std::pair<std::string, RunPlace>> shard_runs{};
};

// What a run (or the part `range` of its job list) will compute and write, estimated
// before computing. A controller's per-step file is counted at kStepFileBytesPerStep bytes
// per step (625 measured for Table I's controllers; a pose-choosing one writes two more
// columns) plus kColumnBytes per column of the plant's diagnostics (plant_step_columns; 16
// measured for the MuJoCo plant's), the human's at kHumanStepFileBytesPerStep (61
// measured); a trial row of trials.csv at 40 bytes per cost field, plus kColumnBytes per
// plant measure and controller.
struct OutputEstimate {
  double closed_loop_steps = 0;  // grid points x trials x controllers x steps
  double physics_steps = 0;      // the same x the plant's physics steps per step (MuJoCo's)
  double trials = 0;             // trials run, over all grid points
  double files = 0;              // files written
  double bytes = 0;              // their size
};
inline constexpr double kStepFileBytesPerStep = 640;
inline constexpr double kHumanStepFileBytesPerStep = 64;
inline constexpr double kColumnBytes = 17;
inline constexpr double kMaxOutputFiles = 100'000;
inline constexpr double kMaxOutputBytes = 10e9;
inline constexpr double kMaxClosedLoopSteps = 1e9;
inline constexpr double kMaxPhysicsSteps = 1e10;
OutputEstimate estimate_outputs(const Experiment& e, std::optional<JobRange> range, bool sharded);
// Throws a usage Error with the estimate when it exceeds a limit above.
void check_output_limits(const OutputEstimate& est);

// The end of `run` and of `merge`, one path for both: writes table.csv, when a reference
// is named comparison.csv, comparison.md and comparison_figures.csv, and trials.csv from
// `trials_csv` when given (merge; a run streams its own through FileSink) into the unit's
// staging directory, then manifest.yaml with the SHA-256 of every file the unit will
// publish (OutputDirectory::files_to_publish, on info.threads threads), publishes the
// unit, then prints a summary (or the comparison) to `console`, naming the published
// table. Throws a run Error when a file cannot be written or the unit cannot be published
// (the target then stays as it was).
void publish(OutputDirectory& unit, const Table& table, const RunInfo& info, std::ostream& console,
             const std::optional<std::string>& trials_csv = std::nullopt);

// The manifest: the run's settings and provenance, then the resolved experiment, then
// `outputs`, the digests of the files it wrote (manifest.yaml itself is not among them).
std::string format_manifest(const Table& table, const RunInfo& info, const std::vector<FileDigest>& outputs = {});

// The files a run writes while it proceeds: OUT/trials.csv (streamed, renamed into place
// by commit()) and, per trial, OUT/steps/<stem>_<controller>.csv with <stem>_human.csv
// (each file atomically). Without commit() no trials.csv appears.
class FileSink final : public RunSink {
 public:
  FileSink(const std::filesystem::path& dir, const Table& table, bool trials, bool steps);
  void trials(std::span<const TrialCosts> rows) override;
  void traces(int point, int trial, const HumanPath& human, std::span<const ControllerTrace> traces) override;
  void commit();

 private:
  const Table& table_;
  std::optional<AtomicFile> trials_file_;
  std::filesystem::path steps_dir_;
};

// A shard run keeps its trial rows as text for the shard result; traces go to files.
class ShardSink final : public RunSink {
 public:
  ShardSink(const std::filesystem::path& dir, const Table& table, bool steps) : files_(dir, table, false, steps), table_(table) {}
  void trials(std::span<const TrialCosts> rows) override;
  void traces(int point, int trial, const HumanPath& human, std::span<const ControllerTrace> traces) override {
    files_.traces(point, trial, human, traces);
  }
  std::string take_rows() { return std::move(rows_); }

 private:
  FileSink files_;
  const Table& table_;
  std::string rows_;
};

}  // namespace uampc
