// uampc merge DIR...: fold shard results into the table an unsharded run writes.
#include <chrono>
#include <iostream>

#include "commands.hpp"
#include "error.hpp"
#include "output/output.hpp"
#include "output/publish.hpp"
#include "output/shard.hpp"

namespace uampc::app {

namespace {

struct MergeArgs {
  std::vector<std::string> inputs;
  std::string out;
};

int merge(const MergeArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<ShardResult> shards;
  for (const auto& in : a.inputs) {
    std::filesystem::path p(in);
    if (std::filesystem::is_directory(p / "shards")) p /= "shards";
    if (std::filesystem::is_directory(p)) {
      std::vector<std::filesystem::path> files;
      for (const auto& entry : std::filesystem::directory_iterator(p))
        if (entry.path().extension() == ".txt" && entry.path().filename().string().rfind("shard-", 0) == 0)
          files.push_back(entry.path());
      if (files.empty()) throw usage_error("merge: {} holds no shard results (shard-*.txt)", p.string());
      std::sort(files.begin(), files.end());
      for (const auto& f : files) shards.push_back(parse_shard_file(f));
    } else {
      shards.push_back(parse_shard_file(p));
    }
  }
  MergedShards m = merge_shards(std::move(shards));
  std::filesystem::path out = a.out.empty() ? std::filesystem::path(a.inputs.front()) : std::filesystem::path(a.out);
  if (out.filename() == "shards") out = out.parent_path();
  if (m.has_trials) write_file_atomic(out / "trials.csv", trials_csv_header(m.table) + m.trial_rows);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  RunInfo info{"merge", m.first.config_file, m.first.resolved, m.first.reference, 0, wall, 0,
               fmt::format("{} shards merged", m.first.shard.count)};
  publish(out, m.table, info, std::cout);
  return 0;
}

}  // namespace

Command add_merge(CLI::App& root) {
  auto args = std::make_shared<MergeArgs>();
  auto* sub = root.add_subcommand("merge", "Combine shard results (from run --shard i/n) into one table");
  sub->add_option("inputs", args->inputs, "Output directories or shard files")->required();
  sub->add_option("--out", args->out, "Where to write the table (default: the first input)");
  return {sub, [args] { return merge(*args); }};
}

}  // namespace uampc::app
