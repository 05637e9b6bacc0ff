// Builds an experiment's identity (experiment/fingerprint.hpp) from its typed settings:
// per key, the exact text of its value at every grid point. sections/table.cpp walks the
// schema table and asks each key for its text: a plain key (a Field of the table) gives
// the text it is dumped with, which is exact (shortest round-trip numbers); every other
// key is written by its section's identify function, next to its reader and dumper. A
// key of the table that writes nothing stops the load with a logic error, so a new key
// cannot be left out of the identity by accident.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "experiment/experiment.hpp"

namespace uampc::config {

class Identity {
 public:
  // What follows belongs to `key` (added at the end on first use). Each call starts a new
  // value of the key: one per grid point.
  Identity& at(std::string_view key);

  Identity& text(std::string_view v);
  Identity& integer(long long v) { return text(std::to_string(v)); }
  Identity& real(double v) { return text(fmt::format("{:a}", v)); }  // exact
  template <typename M>
  Identity& matrix(const M& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) real(m.data()[i]);
    return text(fmt::format("{}x{}", m.rows(), m.cols()));
  }
  // A file by the digest of its bytes: where it lies decides nothing (each file read once).
  Identity& file(const std::filesystem::path& p);
  // A controller parameter, whatever its type.
  Identity& param(const ParamValue& v);

  // How many pieces of text `key` has received so far (0 when it has none).
  std::size_t pieces(std::string_view key) const;

  ExperimentIdentity finish() const;

 private:
  struct Entry {
    std::string key;
    std::uint64_t digest = kFingerprintStart;
    std::size_t pieces = 0;
  };
  std::vector<Entry> entries_;
  std::map<std::string, std::size_t, std::less<>> index_;
  std::size_t current_ = 0;
  std::map<std::string, std::uint64_t> files_;
};

// The identity of a loaded experiment (its grid, controllers, seed, trials, output
// settings), as load_experiment stores it in Experiment::identity.
ExperimentIdentity experiment_identity(const Experiment& e);

}  // namespace uampc::config
