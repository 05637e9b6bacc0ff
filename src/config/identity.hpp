// Builds an experiment's identity (experiment/fingerprint.hpp) from its typed settings:
// per key, the exact text of its value at every grid point. sections/table.cpp walks the
// schema table and asks each key for its text: a plain key (a Field of the table) gives
// the text it is dumped with, which is exact (shortest round-trip numbers); every other
// key is written by its section's identify function, next to its reader and dumper. A
// key of the table that writes nothing stops the load with a logic error, so a new key
// cannot be left out of the identity by accident.
//
// A key's digest does not depend on the grid's shape beyond what its values do: the digest
// of its one value when it has the same value at every grid point; when its value is a
// function of one axis's value (the axis itself, or what follows from it, e.g. the file of
// the swept trajectory), the digest of its values along that axis; else of its values at
// every point in grid order. So when an axis changes length, only the keys whose values
// differ are named (that axis, `sweep`), not every key, nor the other axes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "experiment/experiment.hpp"
#include "plants/mujoco_files.hpp"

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
  // A file by the digest of its bytes: where it lies decides nothing (each file read once,
  // in blocks). The file joins inputs() under the current key with its SHA-256.
  Identity& file(const std::filesystem::path& p);
  // An MJCF model: its own bytes and the names of the files it includes or names
  // (plants/mujoco_files.hpp); each of those by its bytes under a key of its own,
  // KEY[NAME] (the current key, the file as the model names it), so that a refusal names
  // the file that changed.
  Identity& mujoco_model(const std::filesystem::path& p);
  // A controller parameter, whatever its type.
  Identity& param(const ParamValue& v);

  // How many pieces of text `key` has received so far (0 when it has none).
  std::size_t pieces(std::string_view key) const;

  // The sweep's axes by their lengths (the grid is their product, the last axis fastest),
  // before the first point.
  void axes(std::vector<std::size_t> lengths) { lengths_ = std::move(lengths); }
  // Starts the keys of the next grid point (see value), at these digits of the axes.
  void next_point(std::vector<std::size_t> digits);
  // The digest of the value `key` was given at the current grid point; nullopt when it has
  // none there.
  std::optional<std::uint64_t> value(std::string_view key) const;
  // The keys written so far, in order of first use: key(0) ... key(size() - 1).
  std::size_t size() const { return entries_.size(); }
  const std::string& key(std::size_t i) const { return entries_.at(i).key; }

  ExperimentIdentity finish() const;
  // The files file() read, each once (by its path as given), in the order first read.
  const std::vector<InputFile>& inputs() const { return inputs_; }

 private:
  // Whether a key's value is a function of one axis: its value at each of the axis's
  // values, while every point agrees.
  struct AxisTrack {
    std::vector<std::uint64_t> value;
    std::vector<char> seen;
    bool function = true;
  };
  struct Entry {
    std::string key;
    std::uint64_t value = kFingerprintStart;     // of the value being written
    std::uint64_t first = 0;                     // of the first value
    std::uint64_t sequence = kFingerprintStart;  // of every value, in order
    std::size_t values = 0;                      // values closed so far
    bool open = false, same = true;
    std::size_t pieces = 0;
    std::size_t point = 0;  // the grid point of the last value
    std::vector<AxisTrack> tracks;  // per axis (none for an axis too long to track)
  };
  void close(Entry& e) const;
  std::uint64_t digest(Entry e) const;
  std::vector<Entry> entries_;
  std::map<std::string, std::size_t, std::less<>> index_;
  std::size_t current_ = 0, point_ = 0;
  std::vector<std::size_t> lengths_, digits_;
  std::map<std::string, std::uint64_t> files_;
  std::vector<InputFile> inputs_;
  std::map<std::string, std::vector<MujocoModelFile>> models_;
};

// The identity of a loaded experiment (its grid, controllers, seed, trials, output
// settings), as load_experiment stores it in Experiment::identity. With `canonical`, also
// each grid point's coordinates by their typed values: (*canonical)[point][axis] is the
// digest, as text, of the values that the keys at or under the axis (or the key it lies
// under) have at that point, however the value was spelt (0.2, 0.20, 2e-1): what the
// independent draws of a point depend on (GridCoordinate::canonical).
// With `inputs`, the files the identity read are appended to it (Identity::inputs), those
// already in it by their path left out.
ExperimentIdentity experiment_identity(const Experiment& e, std::vector<std::vector<std::string>>* canonical = nullptr,
                                       std::vector<InputFile>* inputs = nullptr);

}  // namespace uampc::config
