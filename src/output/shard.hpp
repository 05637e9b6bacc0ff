// Shard results: the part of a job list that one process ran, with every statistic in
// exact (hexadecimal) form, so that `uampc merge` folds them into the very table an
// unsharded run writes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "experiment/fingerprint.hpp"
#include "experiment/results.hpp"
#include "experiment/runner.hpp"
#include "output/provenance.hpp"

namespace uampc {

struct ShardResult {
  ExperimentIdentity identity;  // of the experiment (Experiment::identity)
  Shard shard;
  std::size_t total_jobs = 0;
  JobRange range;
  std::string config_file;
  std::string reference;  // published table named by the config, or empty
  std::string resolved;   // resolved experiment (for the manifest)
  std::vector<std::string> label_header;
  std::vector<std::vector<std::string>> labels;  // one per grid point
  std::vector<std::string> controllers;          // names in file order
  std::size_t baseline = 0;
  std::vector<std::string> measures;             // Table::measures
  std::vector<JobBlock> blocks;                  // per job, in job order
  std::string trial_rows;  // preformatted OUT/trials.csv rows of these jobs, or empty
  bool has_trials = false;
  bool per_step = false;   // output.per_step: the shard wrote per-step files into OUT/steps
  std::vector<InputFile> inputs;  // the files the shard's experiment read (Experiment::inputs)
  RunPlace place;                 // where and when the shard ran
  std::string file_sha256;        // parse_shard_file: the SHA-256 of the file's bytes
};

// The shard result of a run over part of the job list.
ShardResult make_shard_result(const Experiment& e, const Results& r, Shard shard, std::string trial_rows,
                              RunPlace place = {});

std::string format_shard(const ShardResult& s);
// Throws a usage Error naming the file on anything malformed, or written in another
// format (an older uampc's, its checksum FNV-1a: format 5 and before), saying to rerun it.
ShardResult parse_shard_file(const std::filesystem::path& file);
std::filesystem::path shard_file_name(const std::filesystem::path& dir, Shard s);

// Checks that the shards belong to one experiment (their identities agree; the message
// names the keys that differ) and together cover each part exactly once, then folds them
// in job order. Throws a usage Error naming what is wrong.
struct MergedShards {
  Table table;
  std::string trial_rows;
  bool has_trials = false;
  ShardResult first;  // metadata of the experiment
};
MergedShards merge_shards(std::vector<ShardResult> shards);

// A piece: one finished job of an unsharded run, kept beside its output directory so that
// an interrupted run can continue (output/resume.hpp). The same exact form as a shard's
// block, with the job's trial rows and a checksum (SHA-256).
struct JobPiece {
  std::uint64_t fingerprint = 0;  // of the experiment's identity
  std::size_t job = 0, total_jobs = 0;
  JobBlock block;
  bool has_trials = false;
  std::string trial_rows;  // preformatted OUT/trials.csv rows of the job, or empty
};
std::string format_piece(const JobPiece& p);
// What the pieces belong to: the experiment's identity, its job count and the uampc build
// that wrote them (a resumed run must be of the same three).
struct PiecesHeader {
  ExperimentIdentity identity;
  std::size_t total_jobs = 0;
  std::string build;  // version and git revision
};
std::string format_pieces_header(const PiecesHeader& h);
PiecesHeader parse_pieces_header(const std::filesystem::path& file);  // usage Error when damaged
// Throws a usage Error naming the file when it is damaged or inconsistent.
JobPiece parse_piece_file(const std::filesystem::path& file, std::size_t points, std::size_t controllers,
                          std::size_t baseline, std::size_t measures);

}  // namespace uampc
