// The identity of an experiment: what decides its numbers and the files it writes, key by
// key, so that shards of different experiments never merge. The config layer derives it
// from the typed experiment and the schema (config/identity.hpp) when it loads the
// experiment; the shards carry it and `uampc merge` compares it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace uampc {

// FNV-1a, 64 bits; `h` continues a digest over several pieces of text.
inline constexpr std::uint64_t kFingerprintStart = 0xcbf29ce484222325ULL;
std::uint64_t fingerprint(std::string_view text, std::uint64_t h = kFingerprintStart);

struct ExperimentIdentity {
  // Per key of the schema (and per parameter of each controller, controllers.NAME.KEY), in
  // schema order: the digest of its exact text at every grid point (doubles in
  // hexadecimal, files by the digest of their bytes). "uampc" holds the version.
  std::vector<std::pair<std::string, std::uint64_t>> keys;
  std::uint64_t fingerprint = 0;  // of all of them

  // The keys whose digests differ from `other`'s, or that only one of the two holds.
  std::vector<std::string> differences(const ExperimentIdentity& other) const;
};

// A file the experiment read, by the SHA-256 of its bytes: what the manifest's `inputs`
// lists (docs/outputs.md).
struct InputFile {
  std::string role;             // the key that names it: config, robot.urdf, trajectories, ...
  std::filesystem::path path;   // as the experiment names it
  std::string sha256;           // 64 hexadecimal digits
};

}  // namespace uampc
