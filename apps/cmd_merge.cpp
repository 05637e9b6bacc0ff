// uampc merge DIR|FILE...: fold shard results into the table an unsharded run writes.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <optional>

#include "commands.hpp"
#include "error.hpp"
#include "output/output.hpp"
#include "output/provenance.hpp"
#include "output/publish.hpp"
#include "output/shard.hpp"

namespace uampc::app {

namespace {

struct MergeArgs {
  std::vector<std::string> inputs;
  std::string out;
};

// Where the table goes by default: the first input directory (OUT or OUT/shards), or
// OUT for a shard file OUT/shards/shard-*.txt.
std::filesystem::path default_out(const std::string& first) {
  std::filesystem::path p = std::filesystem::path(first).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  if (!std::filesystem::is_directory(p)) {
    p = p.parent_path();
    if (p.filename() != "shards")
      throw usage_error("merge: {} is a shard file outside a shards/ directory; name where the table goes "
                        "with --out DIR",
                        first);
  }
  if (p.filename() == "shards") p = p.parent_path();
  return p.empty() ? std::filesystem::path(".") : p;
}

int merge(const MergeArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  const std::string started = utc_now();
  for (const auto& in : a.inputs)
    if (!std::filesystem::exists(in))
      throw usage_error("merge: {} does not exist (give output directories or shard-*.txt files)", in);
  const std::filesystem::path out = a.out.empty() ? default_out(a.inputs.front()) : std::filesystem::path(a.out);
  // The merged outputs replace OUT as one unit (its shards/ stay), under OUT's lock.
  OutputDirectory unit(out, OutputDirectory::Mode::replace);
  std::vector<ShardResult> shards;
  std::vector<InputFile> shard_files;  // what the merge read, beside what its shards read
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
      for (std::size_t k = 0; k < files.size(); ++k)
        shard_files.push_back(InputFile{"shard", files[k], shards[shards.size() - files.size() + k].file_sha256});
    } else {
      shards.push_back(parse_shard_file(p));
      shard_files.push_back(InputFile{"shard", p, shards.back().file_sha256});
    }
  }
  std::vector<std::pair<std::string, RunPlace>> places;
  for (const auto& s : shards) places.emplace_back(fmt::format("{}/{}", s.shard.index, s.shard.count), s.place);
  std::sort(places.begin(), places.end(), [](const auto& x, const auto& y) {
    return std::stoi(x.first) < std::stoi(y.first);
  });
  MergedShards m = merge_shards(std::move(shards));
  // The per-step files the shards wrote into OUT/steps/ (output.per_step; it is part of the
  // identity every shard shares) stay with the merged table.
  if (m.first.per_step) unit.carry("steps");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  RunInfo info{"merge", m.first.config_file, m.first.resolved, m.first.reference, 0, wall, 0,
               fmt::format("{} shards merged", m.first.shard.count), command_line(), out.string(), ""};
  // The experiment's files as the first shard read them (every shard read the same bytes:
  // their identities, which hold each file's digest, agree), then the shard results.
  info.inputs = m.first.inputs;
  info.inputs.insert(info.inputs.end(), shard_files.begin(), shard_files.end());
  info.started = started;
  info.shard_runs = std::move(places);
  publish(unit, m.table, info, std::cout,
          m.has_trials ? std::optional(trials_csv_header(m.table) + m.trial_rows) : std::nullopt);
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
