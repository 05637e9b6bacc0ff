// The keys an experiment file may hold, and the "did you mean" search over them.
// Private to src/config; kept apart so the key list is one table a reader can scan.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace uampc {
struct RunSettings;
struct Experiment;
}  // namespace uampc

namespace uampc::config {

class Reader;

// How a plain key is read and shown when its section needs nothing else of it: then its
// line in the table is the only place in the code that names it (sections/table.cpp reads
// and dumps every such key; the section's own code does the rest). A key of one run has
// the *_run pair, a key of the whole experiment the *_experiment pair.
struct Field {
  std::function<void(const Reader&, std::string_view path, RunSettings&)> read_run;
  std::function<std::string(const RunSettings&)> text_run;
  std::function<void(const Reader&, std::string_view path, Experiment&)> read_experiment;
  std::function<std::string(const Experiment&)> text_experiment;
  bool generic() const { return read_run || read_experiment; }
};

enum class KeyKind {
  section,  // a map of further keys from this table
  value,    // a scalar, list or matrix read by the typed parser
  names,    // a map whose keys are names the user chooses (joints, trajectories, axes)
};

struct KeyInfo {
  std::string_view path;
  KeyKind kind;
  bool sweepable;  // may be a sweep axis: it lands in the settings of one run
  bool is_path;    // a file or directory path, resolved relative to the config
  Field field;     // empty: the section's own code reads, shows and identifies the key
  // Part of the experiment's identity (config/identity.hpp), which decides whether shards
  // merge. Only a key that can change neither the numbers nor the files written is not.
  bool in_identity = true;
};

const std::vector<KeyInfo>& all_keys();
const KeyInfo* find_key(std::string_view path);

// The part of `path` before its last '.', or "" at the top level; and the last part.
std::string_view parent_of(std::string_view path);
std::string_view leaf_of(std::string_view path);
std::vector<std::string> split_path(std::string_view path);

// Key paths with a user-chosen last part: robot.locked.<joint>, robot.initial.joints.<joint>,
// trajectories.<name>, controllers.<name> (whose keys the controllers section checks). Returns the fixed prefix when `path` is one of them.
std::optional<std::string_view> named_entry_parent(std::string_view path);

// "controllers.<name>.<key>" or "controllers.<name>.<group>.<key>" (pose.every): the key, else nullopt.
std::optional<std::string_view> controller_parameter(std::string_view path);

// May `path` be a sweep axis? (A sweepable key from the table or a named joint entry.)
bool is_sweepable(std::string_view path);
// Does `path` name something an override may set? ("sweep.<axis>" included.)
bool is_settable(std::string_view path);

// " did you mean 'x'?" or " (valid keys of human: a, b, c)" for an unknown key at `path`.
std::string unknown_key_hint(std::string_view path);
// The same for a full key path given on the command line or as a sweep axis.
std::string unknown_path_hint(std::string_view path, bool sweep_axis);

}  // namespace uampc::config
