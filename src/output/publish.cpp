#include "output/publish.hpp"

#include <ostream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "output/compare.hpp"
#include "output/output.hpp"
#include "uampc/version.hpp"

namespace uampc {

std::string format_manifest(const Table& table, const RunInfo& info) {
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "uampc" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "version" << YAML::Value << kVersion;
  y << YAML::Key << "git_revision" << YAML::Value << kGitRevision;
  y << YAML::EndMap;
  y << YAML::Key << "command" << YAML::Value << info.command;
  y << YAML::Key << "config" << YAML::Value << info.config_file;
  y << YAML::Key << "seed" << YAML::Value << info.seed;
  y << YAML::Key << "seed_rule" << YAML::Value
    << "trial k draws its human from derive_seed(seed, k), the same for every grid point";
  y << YAML::Key << "grid_points" << YAML::Value << table.rows.size();
  y << YAML::Key << "controllers" << YAML::Value << YAML::Flow << table.controllers;
  y << YAML::Key << "baseline" << YAML::Value << table.controllers[table.baseline];
  if (info.threads > 0) y << YAML::Key << "threads" << YAML::Value << info.threads;
  if (!info.shards.empty()) y << YAML::Key << "shards" << YAML::Value << info.shards;
  y << YAML::Key << "wall_seconds" << YAML::Value << fmt::format("{:.3f}", info.wall_seconds);
  if (!info.reference.empty()) y << YAML::Key << "reference" << YAML::Value << info.reference;
  y << YAML::Key << "resolved_config" << YAML::Value << YAML::Literal << info.resolved;
  y << YAML::EndMap;
  return std::string(y.c_str()) + "\n";
}

void publish(const std::filesystem::path& dir, const Table& table, const RunInfo& info,
             std::ostream& console) {
  // Build every text first, then write: a failure in one never leaves the others stale.
  const std::string table_csv = format_table_csv(table);
  const std::string manifest = format_manifest(table, info);
  std::optional<Comparison> comparison;
  if (!info.reference.empty()) comparison = compare_with_reference(table, read_reference_table(info.reference));

  write_file_atomic(dir / "table.csv", table_csv);
  if (comparison) {
    write_file_atomic(dir / "comparison.csv", format_comparison_csv(*comparison));
    write_file_atomic(dir / "comparison.md", format_comparison_md(*comparison));
  }
  write_file_atomic(dir / "manifest.yaml", manifest);

  if (comparison) {
    console << format_comparison_md(*comparison);
  } else {
    console << format_summary(table);
  }
  console << fmt::format("\nwrote {} ({} grid points) in {:.2f} s\n", (dir / "table.csv").string(),
                         table.rows.size(), info.wall_seconds);
}

FileSink::FileSink(const std::filesystem::path& dir, const Table& table, bool trials, bool steps) : table_(table) {
  if (trials) {
    trials_file_.emplace(dir / "trials.csv");
    trials_file_->stream() << trials_csv_header(table);
  }
  if (steps) steps_dir_ = dir / "steps";
}

void FileSink::trials(std::span<const TrialCosts> rows) {
  if (!trials_file_) return;
  for (const auto& r : rows) trials_file_->stream() << format_trial_row(table_, r);
}

void FileSink::traces(int point, int trial, const HumanPath& human, std::span<const ControllerTrace> traces) {
  if (steps_dir_.empty()) return;
  // The human of the run too, in the replay format, so that it can be replayed.
  const std::string stem = steps_file_stem(point, trial);
  for (const auto& t : traces)
    write_file_atomic(steps_dir_ / fmt::format("{}_{}.csv", stem, *t.name), format_steps_csv(*t.steps));
  write_file_atomic(steps_dir_ / (stem + "_human.csv"), format_human_path(human));
}

void FileSink::commit() {
  if (trials_file_) trials_file_->commit();
}

void ShardSink::trials(std::span<const TrialCosts> rows) {
  for (const auto& r : rows) rows_ += format_trial_row(table_, r);
}

}  // namespace uampc
