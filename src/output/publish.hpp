// The last stage of the pipeline: write a reduced table and its companions into the
// output directory (each file atomically) and tell the user what was written.
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <mutex>
#include <optional>
#include <string>

#include "experiment/results.hpp"
#include "output/output.hpp"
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
};

// Writes OUT/table.csv, OUT/manifest.yaml and, when a reference is named,
// OUT/comparison.csv and OUT/comparison.md; prints a summary (and the comparison) to
// `console`. Throws a run Error when a file cannot be written.
void publish(const std::filesystem::path& dir, const Table& table, const RunInfo& info,
             std::ostream& console);

std::string format_manifest(const Table& table, const RunInfo& info);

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
