// The last stage of the pipeline: write a reduced table and its companions into the
// output directory (each file atomically) and tell the user what was written.
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>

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

}  // namespace uampc
