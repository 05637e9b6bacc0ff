// YAML experiment files -> a typed Experiment. Strict: unknown keys, wrong types and
// out-of-range values are usage Errors naming file, line, column and key.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "experiment/experiment.hpp"

namespace uampc {

// One `--set key.path=value` override; value is parsed as YAML (scalar or flow list).
struct Override {
  std::string key;
  std::string value;
};
// Parses "key.path=value"; throws a usage Error on a missing '=' or empty key.
Override parse_override(const std::string& text);

// Reads, overrides, expands the sweep, validates every grid point (including loading
// the robot, checking joint names and the trajectory files). Throws a usage Error.
Experiment load_experiment(const std::filesystem::path& file,
                           const std::vector<Override>& overrides = {});

// Human-readable dump of the resolved experiment and its grid (`uampc validate`).
std::string describe_experiment(const Experiment& e);

}  // namespace uampc
