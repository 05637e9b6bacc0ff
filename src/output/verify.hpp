// `uampc verify OUT`: the files of a run's output directory against the SHA-256 digests its
// manifest recorded when it was published (docs/outputs.md#verifying-outputs).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace uampc {

struct Verification {
  std::size_t listed = 0;            // files the manifest's `outputs` lists
  std::vector<std::string> changed;  // listed, present, other bytes
  std::vector<std::string> missing;  // listed, not there (or not a regular file)
  std::vector<std::string> extra;    // there, not listed
  // What no digest covers, by design: the manifest itself, shards/, logs/, the figures.
  std::vector<std::string> not_covered;
  std::string manifest_sha256;       // of manifest.yaml as it is now
  bool ok() const { return changed.empty() && missing.empty() && extra.empty(); }
};

// Compares the files of `dir` (every regular file at its top and under its subdirectories
// but shards/ and logs/) with its manifest's `outputs`, hashing on up to `threads` threads
// (0: all cores). Throws a usage Error when `dir` is not a uampc output directory, when its
// manifest records no digests (written by a uampc before manifest format 2: it says so) or
// holds malformed ones, naming the file and key.
Verification verify_outputs(const std::filesystem::path& dir, int threads = 0);

// The report: one line per changed, missing and extra file, then the verdict.
std::string format_verification(const std::filesystem::path& dir, const Verification& v);

}  // namespace uampc
